"""host/rths/opensees_import.py without the firmware: the Tcl subset, the translation of
each supported command, the refusals, the TOML round trip (tomllib) and the CLI entry."""
import subprocess
import tomllib
from pathlib import Path

import pytest

from rths.opensees_import import Command, ImportFailed, record_tcl, to_toml, translate

ROOT = Path(__file__).resolve().parents[2]
RTHS = ROOT / ".venv" / "bin" / "rths"


def cmds(*rows):
    return [Command(r[0], list(r[1:]), k + 1, "m.py") for k, r in enumerate(rows)]


def test_translation_of_the_supported_commands():
    res = translate(cmds(
        ("model", "basic", "-ndm", 2, "-ndf", 3),
        ("node", 1, 0.0, 0.0), ("node", 2, 0.0, 3.0, "-mass", 10.0, 10.0, 0.1), ("node", 3, 4.0, 3.0),
        ("fix", 1, 1, 1, 1), ("mass", 3, 5.0, 5.0, 0.05), ("equalDOF", 2, 3, 1),
        ("uniaxialMaterial", "Steel02", 1, 345e6, 200e9, 0.01),
        ("section", "Fiber", 1), ("patch", "rect", 1, 4, 1, -0.1, -0.1, 0.1, 0.1),
        ("layer", "straight", 1, 2, 1e-4, 0.08, 0.0, -0.08, 0.0), ("fiber", 0.0, 0.0, 1e-4, 1),
        ("geomTransf", "Corotational", 1), ("beamIntegration", "Lobatto", 1, 1, 5),
        ("element", "forceBeamColumn", 1, 1, 2, 1, 1, "-iter", 20, 1e-10),
        ("element", "elasticBeamColumn", 2, 2, 3, 1e-2, 200e9, 1e-4, 1, "-mass", 50.0),
        ("element", "zeroLength", 3, 3, 3, "-mat", 1, "-dir", 1, "-doRayleigh", 1),
        ("rayleigh", 0.1, 0.0, 0.002, 0.0),
        ("timeSeries", "Path", 1, "-dt", 0.02, "-values", 0.0, 1.0, 0.5, "-factor", 9.81),
        ("pattern", "UniformExcitation", 1, 1, "-accel", 1, "-fact", 2.0),
        ("recorder", "Node", "-file", "roof.out", "-node", 3, "-dof", 1, 2, "disp"),
    ))
    assert res.ok, [str(u) for u in res.unsupported]
    fe = res.fe
    assert fe["nodes"] == [[1, 0.0, 0.0], [2, 0.0, 3.0], [3, 4.0, 3.0]]
    # element -mass 50 kg/m over 4 m: 100 kg lumped at each node's translations
    m = {r[0]: r[1:] for r in fe["mass"]}
    assert m[2] == [110.0, 110.0, 0.1] and m[3] == [105.0, 105.0, 0.05]
    assert fe["equal_dof"] == [[2, 3, [1]]]
    fb = fe["elements"][0]
    assert fb["type"] == "forceBeamColumn" and fb["transf"] == "Corotational"
    assert (fb["integration"], fb["points"], fb["iterations"], fb["tolerance"]) == ("Lobatto", 5, 20, 1e-10)
    assert fe["elements"][2]["do_rayleigh"] is True
    assert fe["damping"] == {"alpha_m": 0.1, "beta_k_init": 0.002}
    assert fe["excitation"] == [{"tag": 1, "direction": 1, "series": 1, "factor": 2.0}]
    assert [r["dof"] for r in fe["recorders"]] == [1, 2]
    s = fe["sections"][0]
    assert len(s["patches"]) == 1 and len(s["layers"]) == 1 and len(s["fibers"]) == 1
    back = tomllib.loads(to_toml(res))["fe"]
    assert back["nodes"] == fe["nodes"] and back["elements"] == fe["elements"]
    assert back["time_series"] == fe["time_series"]


def test_refusals_named_with_lines():
    res = translate(cmds(
        ("model", "basic", "-ndm", 3, "-ndf", 6),          # 1
        ("node", 1, 0.0, 0.0),
        ("element", "elasticBeamColumn", 1, 1, 9, 1.0, 1.0, 1.0, 1),  # 3: node 9 unknown
        ("uniaxialMaterial", "Elastic", 1, 1.0, 0.0, 0.5),  # 4: Eneg
        ("rayleigh", 0.0, 0.01, 0.0, 0.0),                  # 5: current stiffness
        ("geomTransf", "Linear", 1, "-jntOffset", 0.1, 0.0, 0.0, 0.0),  # 6
        ("timeSeries", "Path", 2, "-time", 0.0, 1.0, "-values", 0.0, 1.0),  # 7
        ("pattern", "MultipleSupport", 3),                  # 8
        ("rigidDiaphragm", 3, 1, 2),                        # 9
        ("region", 1, "-ele", 1),                           # 10: unknown command
    ))
    lines = {u.line: u for u in res.unsupported}
    for ln in (1, 3, 4, 5, 6, 7, 8, 9, 10):
        assert ln in lines, (ln, [str(u) for u in res.unsupported])
    assert "node 9" in lines[3].reason
    assert "initial stiffness" in lines[5].reason


def test_tcl_subset(tmp_path):
    p = tmp_path / "m.tcl"
    p.write_text("""# comment
set n 3 ; set L [expr 2.0*1.5]
model basic -ndm 2 -ndf 3
for {set i 0} {$i <= $n} {incr i} {
  node [expr $i+1] [expr $i*$L] 0.0
}
foreach t {1 4} { fix $t 1 1 1 }
if {$n > 2} { mass 2 1.0 1.0 0.0 } else { mass 2 9.0 9.0 0.0 }
uniaxialMaterial Elastic 1 [expr pow(2,10)]
timeSeries Linear 7 -factor 2.0
pattern Plain 1 7 {
  load 2 1.0 \\
         0.0 0.0
}
""")
    log = record_tcl(p)
    res = translate(log)
    assert res.ok, [str(u) for u in res.unsupported]
    assert [r[1] for r in res.fe["nodes"]] == [0.0, 3.0, 6.0, 9.0]
    assert {r[0] for r in res.fe["fix"]} == {1, 4}
    assert res.fe["mass"] == [[2, 1.0, 1.0, 0.0]]
    assert res.fe["materials"][0]["params"] == [1024.0]
    assert res.fe["patterns"][0]["loads"] == [[2, 1.0, 0.0, 0.0]]
    bad = tmp_path / "b.tcl"
    bad.write_text("set a 1\nnode 1 $b 0\n")
    with pytest.raises(ImportFailed, match="b.tcl:2: variable b"):
        record_tcl(bad)


def test_cli_lists_the_command():
    r = subprocess.run([str(RTHS), "--help"], capture_output=True, text=True, timeout=60)
    assert "import-opensees" in r.stdout
    r = subprocess.run([str(RTHS), "import-opensees", "/nonexistent/x.py"], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 1 and "no such file" in r.stderr and "Traceback" not in r.stderr


def test_star_import_and_zero_length_dir_6(tmp_path):
    """`from openseespy.opensees import *` records like `import ... as ops`; zeroLength
    -dir 6 is the 2D rotation (OpenSees), written as 3; 2D -dir 4/5 are refused."""
    from rths.opensees_import import record_python
    p = tmp_path / "star.py"
    p.write_text("from openseespy.opensees import *\n"
                 "wipe()\nmodel('basic', '-ndm', 2, '-ndf', 3)\n"
                 "node(1, 0.0, 0.0); node(2, 0.0, 0.0)\nfix(1, 1, 1, 1)\nmass(2, 1.0, 1.0, 1.0)\n"
                 "uniaxialMaterial('Elastic', 1, 1e3)\n"
                 "element('zeroLength', 1, 1, 2, '-mat', 1, '-dir', 6)\n"
                 "element('zeroLength', 2, 1, 2, '-mat', 1, '-dir', 5)\n")
    res = translate(record_python(p))
    assert [c["dirs"] for c in res.fe["elements"]] == [[3]]
    assert len(res.unsupported) == 1 and res.unsupported[0].line == 9
    assert "2D directions" in res.unsupported[0].reason
