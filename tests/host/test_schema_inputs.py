"""Inputs the schema-1 host accepted and the firmware then refused (issue 11's list), and
the silent-acceptance and unit traps of issue 13 (items 4, 5): each is refused when the
test file is read, with the TOML key in the message, before any blob exists."""
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "host"))
from rths import testdesc  # noqa: E402

GM = ROOT.parent / "shared" / "data" / "ground-motions" / "RSN6_IMPVALL.I_I-ELC180.AT2"

BASE = """
[test]
name = "inputs"
duration = "2 s"
[rates]
tick = "4096 Hz"
[structure]
mass = ["1000 kg"]
[[actuator]]
between = ["ground", 1]
k_est = "100 kN/m"
[actuator.compensator]
kind = "ats"
[actuator.ats]
expected_delay = "10 ms"
[actuator.limits]
stroke = "0.2 m"
velocity = "1 m/s"
force = "10 kN"
[[load]]
type = "sine_train"
dof = 1
amplitude = "1 kN"
period = "0.5 s"
[monitor]
dofs = [1]
"""


def parse(text, tmp_path):
    p = tmp_path / "t.toml"
    p.write_text(text)
    d = testdesc.load(p)
    testdesc.compile_blob(d)
    return d


def test_base_is_valid(tmp_path):
    parse(BASE, tmp_path)


CASES = [
    # issue 11: accepted by the host, refused by the firmware before the schema
    ("ATS window 2 s at 4096 Hz", 'expected_delay = "10 ms"', 'expected_delay = "10 ms"\nwindow = "2 s"',
     "actuator[0].ats.window"),
    ("300 DOF", 'mass = ["1000 kg"]', "mass = [" + ", ".join(['"1 kg"'] * 300) + "]", "structure.mass"),
    ("NaN max_rate", 'expected_delay = "10 ms"', 'expected_delay = "10 ms"\nmax_rate = [nan, 0.05, 0.001]',
     "actuator[0].ats.max_rate"),
    ("NaN influence", 'mass = ["1000 kg"]', 'mass = ["1000 kg"]\ninfluence = [nan]', "structure.influence"),
    ("load table with NaN", 'period = "0.5 s"', 'period = "0.5 s"\n[[load]]\ntype = "table"\ndof = 1\n'
     'amplitude = "1 kN"\ndt = "10 ms"\nvalues = [0.0, nan, 1.0]', "load[1].values"),
    ("monitor.dofs = [0]", "dofs = [1]", "dofs = [0]", "monitor.dofs"),
    ("a 1e7 s duration", 'duration = "2 s"', 'duration = "1e7 s"', "test.duration"),
    ("a 10 s emulator delay", 'dofs = [1]', 'dofs = [1]\n[emulator]\n[[emulator.actuator]]\n'
     'model = "delay_lag"\ndelay = "10 s"', "emulator.actuator[0].delay"),
    # issue 13 item 4: strict types and plausible bounds
    ('use_force = "false"', 'k_est = "100 kN/m"', 'k_est = "100 kN/m"\nuse_force = "false"', "actuator[0].use_force"),
    ("c_d = true", 'dofs = [1]', 'dofs = [1]\n[emulator]\n[[emulator.actuator]]\n[emulator.actuator.specimen]\n'
     'model = "maxwell"\nc_d = true', "emulator.actuator[0].specimen.c_d"),
    ("k_est = 1e308", 'k_est = "100 kN/m"', 'k_est = "1e308 N/m"', "actuator[0].k_est"),
    ("mass = [1e-300]", 'mass = ["1000 kg"]', 'mass = ["1e-300 kg"]', "structure.mass"),
    ('"1/0 s"', 'duration = "2 s"', 'duration = "1/0 s"', "test.duration"),
    ("test.name = {a=1}", 'name = "inputs"', "name = {a = 1}", "test.name"),
    # issue 13 item 5: bare numbers where a unit can be mistaken
    ("pga = 0.4", 'dofs = [1]', f'dofs = [1]\n[ground_motion]\nfile = "{GM}"\npga = 0.4', "ground_motion.pga"),
    ("velocity = 1", 'velocity = "1 m/s"', "velocity = 1", "actuator[0].limits.velocity"),
    ("k_est = 1e5", 'k_est = "100 kN/m"', "k_est = 1e5", "actuator[0].k_est"),
    ("mass = [1000]", 'mass = ["1000 kg"]', "mass = [1000]", "structure.mass"),
    ("amplitude = 1000", 'amplitude = "1 kN"', "amplitude = 1000", "load[0].amplitude"),
    # more traps a careless user falls into (wrong dimension, wrong type, out of range)
    ("duration in kg", 'duration = "2 s"', 'duration = "2 kg"', "test.duration"),
    ("k_est as a force", 'k_est = "100 kN/m"', 'k_est = "100 kN"', "actuator[0].k_est"),
    ("bare tick rate", 'tick = "4096 Hz"', "tick = 4096", "rates.tick"),
    ("tick rate below the ISR range", 'tick = "4096 Hz"', 'tick = "100 Hz"', "rates.tick"),
    ("negative stroke", 'stroke = "0.2 m"', 'stroke = "-0.2 m"', "actuator[0].limits.stroke"),
    ("velocity = true", 'velocity = "1 m/s"', "velocity = true", "actuator[0].limits.velocity"),
    ("force NaN", 'force = "10 kN"', 'force = "nan N"', "actuator[0].limits.force"),
    ("actuator on DOF 7 of 1", 'between = ["ground", 1]', 'between = ["ground", 7]', "actuator[0].between"),
    ("unknown compensator", 'kind = "ats"', 'kind = "mff2"', "actuator[0].compensator.kind"),
    ("negative expected delay", 'expected_delay = "10 ms"', 'expected_delay = "-5 ms"',
     "actuator[0].ats.expected_delay"),
    ("monitor DOF 1.5", "dofs = [1]", "dofs = [1.5]", "monitor.dofs"),
    ("load on DOF 0", 'type = "sine_train"\ndof = 1', 'type = "sine_train"\ndof = 0', "load[0].dof"),
    ("zero load period", 'period = "0.5 s"', 'period = "0 s"', "load[0].period"),
    ("a schema from the future", 'name = "inputs"', 'name = "inputs"\nschema = 99', "test.schema"),
]


@pytest.mark.parametrize("name,old,new,key", CASES, ids=[c[0] for c in CASES])
def test_refused_naming_the_key(tmp_path, name, old, new, key):
    text = BASE.replace(old, new, 1)
    assert text != BASE, name
    with pytest.raises(testdesc.TestFileError) as e:
        parse(text, tmp_path)
    assert key in str(e.value), str(e.value)


def test_200000_samples_refused(tmp_path):
    """A record longer than the firmware's pool (RTHS_MAX_LOAD_SAMPLES) is refused."""
    n = 200000
    at2 = tmp_path / "long.AT2"
    at2.write_text("PEER\nlong record\nACCELERATION TIME SERIES IN UNITS OF G\n"
                   f"NPTS= {n}, DT= .0050 SEC\n" + "\n".join("0.001 -0.001 0.0 0.0 0.0" for _ in range(n // 5)) + "\n")
    text = BASE.replace("dofs = [1]", f'dofs = [1]\n[ground_motion]\nfile = "{at2}"\npga = "0.1 g"')
    with pytest.raises(testdesc.TestFileError) as e:
        parse(text, tmp_path)
    assert "ground_motion" in str(e.value), str(e.value)


def test_bare_number_message_shows_the_accepted_forms(tmp_path):
    with pytest.raises(testdesc.TestFileError) as e:
        parse(BASE.replace('dofs = [1]', f'dofs = [1]\n[ground_motion]\nfile = "{GM}"\npga = 0.4'), tmp_path)
    assert '"0.4 g"' in str(e.value) and "m/s**2" in str(e.value), str(e.value)


@pytest.mark.parametrize("name,old,new,key", CASES, ids=[c[0] for c in CASES])
def test_rths_compile_exits_2_naming_the_key(tmp_path, capsys, name, old, new, key):
    """The same rows through the CLI: exit 2, the key on stderr, no blob, no traceback."""
    from rths.cli import main
    p = tmp_path / "t.toml"
    p.write_text(BASE.replace(old, new, 1))
    out = tmp_path / "t.blob"
    code = main(["compile", str(p), str(out)])
    err = capsys.readouterr().err
    assert code == 2, (code, err)
    assert key in err and "Traceback" not in err, err
    assert not out.exists()


def test_migrate_rewrites_a_schema1_file_with_identical_numbers(tmp_path, capsys):
    """rths migrate: a schema-1 file (bare SI numbers) becomes a schema-2 file whose blob
    holds the same numbers; every change is listed."""
    from rths.cli import main
    from rths import blob as B
    old = tmp_path / "old.toml"
    old.write_text(BASE.replace('k_est = "100 kN/m"', "k_est = 1e5").replace('mass = ["1000 kg"]', "mass = [1000.0]")
                   .replace('velocity = "1 m/s"', "velocity = 1.0").replace('amplitude = "1 kN"', "amplitude = 1000"))
    with pytest.raises(testdesc.TestFileError):
        testdesc.load(old)
    new = tmp_path / "new.toml"
    assert main(["migrate", str(old), "-o", str(new)]) == 0
    err = capsys.readouterr().err
    for k in ("actuator[0].k_est", "structure.mass", "actuator[0].limits.velocity", "load[0].amplitude",
              "test.schema"):
        assert k in err, err
    (tmp_path / "ref").mkdir()
    ref = testdesc.compile_blob(parse(BASE, tmp_path / "ref"))
    got = testdesc.compile_blob(testdesc.load(new))
    assert list(B.records(got)) == list(B.records(ref))
