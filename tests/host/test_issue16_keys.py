"""The test-file keys of issue 16 (firmware/schema/records.toml; docs/test-description.md):
structure.mat + structure.partition, a .mat ground motion, [actuator.lti] (stages as
written, bus names, design = "lead-pi"), [setup] + [actuator.setup], [safety.indicator],
[emulator.coupled], the ATS initial a0/a2 and [actuator.plant].  Each value reaches its
record; each mistake is refused when the file is read, naming the key."""
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "host"))
from rths import schema, testdesc  # noqa: E402
from rths import stability_mdof as sm  # noqa: E402

BENCH = ROOT.parent / "shared" / "data" / "rths-benchmark"

BASE = """
[test]
name = "keys"
duration = "2 s"
[rates]
tick = "1024 Hz"
[structure]
mass = ["1000 kg"]
stiffness_matrix = [[1e5]]
[[actuator]]
between = ["ground", 1]
k_est = "1e5 N/m"
[actuator.limits]
stroke = "0.2 m"
velocity = "1 m/s"
[[load]]
type = "sine_train"
dof = 1
amplitude = "1 kN"
period = "0.5 s"
"""

LTI = """
[actuator.compensator]
kind = "lti"
[actuator.lti]
[[actuator.lti.stage]]
inputs = ["target"]
A = [[0.5]]
B = [[1.0]]
C = [[0.25]]
D = [[2.0]]
adc = { step = "1 um", range = ["-1 m", "1 m"] }
[[actuator.lti.stage]]
inputs = ["stage0", "measured"]
D = [[1.0, -0.5]]
saturation = ["-0.1 m", "0.1 m"]
"""


def load(text, tmp_path, name="t.toml"):
    p = tmp_path / name
    p.write_text(text)
    d = testdesc.load(p)
    testdesc.compile_blob(d)          # the firmware's staging has the last word
    return d


def refused(text, tmp_path, match):
    with pytest.raises(testdesc.TestFileError) as e:
        load(text, tmp_path)
    assert match in str(e.value), str(e.value)
    return str(e.value)


def test_lti_stages_reach_their_records(tmp_path):
    d = load(BASE + LTI, tmp_path)
    st = d.cfg["lti_stage"]
    assert d.cfg["comp"][0]["kind"] == schema.enum_code("compensator", "lti")
    assert d.cfg["lti"][0]["n_stages"] == 2 and len(st) == 2
    assert st[0]["src"] == [0, 0, 0, 0] and st[0]["A"] == [0.5] and st[0]["adc_on"] == 1.0
    assert st[0]["adc_q"] == 1e-6 and st[0]["adc_lo"] == -1.0 and st[0]["dac_on"] == 0.0
    assert st[1]["src"][:2] == [2, 1] and st[1]["nx"] == 0 and st[1]["D"] == [1.0, -0.5]
    assert st[1]["saturate"] == 1.0 and st[1]["y_hi"] == 0.1
    # rths check sees the same stages
    (A, B, C, D, src), (_, _, _, D1, src1) = d.actuators[0]["lti_stages"]
    assert A[0, 0] == 0.5 and src == (0,) and src1 == (2, 1) and D1.shape == (1, 2)


@pytest.mark.parametrize("edit,match", [
    (("inputs = [\"stage0\", \"measured\"]", "inputs = [\"stage1\", \"measured\"]"), "not an earlier stage"),
    (("inputs = [\"target\"]", "inputs = [\"speed\"]"), "expected \"target\""),
    (("B = [[1.0]]", "B = [[1.0, 2.0]]"), "actuator[0].lti.stage[0].B"),
    (("D = [[1.0, -0.5]]", "D = [[1.0]]"), "actuator[0].lti.stage[1].D"),
    (("A = [[0.5]]", "A = [[1.5]]"), "spectral radius"),                # the firmware: rho(A) > rho_max
    (("saturation = [\"-0.1 m\", \"0.1 m\"]", "saturation = [-0.1, 0.1]"), "a bare number"),
    (("D = [[2.0]]", "D = [[2.0]]\nanti_windup = \"hanus\""), "anti-windup needs an output saturation"),
])
def test_lti_mistakes_are_refused(tmp_path, edit, match):
    refused(BASE + LTI.replace(*edit), tmp_path, match)


def test_lead_pi_design(tmp_path):
    t = BASE + """
[actuator.compensator]
kind = "lti"
[actuator.lti]
design = "lead-pi"
lead = { b1 = 50.8316336, b0 = "8570.39734 1/s", a0 = "8570.39734 1/s" }
pi = { kp = 2.0, ki = "95 1/s" }
converters = { step = "3.814697265625e-6 m", range = ["-3.8 m", "3.8 m"] }
anti_windup = "hanus"
"""
    d = load(t, tmp_path)
    st = d.cfg["lti_stage"]
    assert [r["src"][:r["nu"]] for r in st] == [[0], [2, 1]]
    # Hanus on the PI's error: back-calculation gain L = B_e / D_e, so that the saturated
    # state follows x+ = (1 - L C) x + L ys with L C = Ki dt / (Kp + Ki dt / 2) (any realization)
    dt = 1 / 1024
    assert st[1]["aw"] == schema.enum_code("lti_aw", "backcalc")
    assert abs(st[1]["L"][0] - st[1]["B"][0] / st[1]["D"][0]) < 1e-15
    assert abs(st[1]["L"][0] * st[1]["C"][0] - 95 * dt / (2 + 95 * dt / 2)) < 1e-12
    refused(t.replace('pi = { kp = 2.0, ki = "95 1/s" }', ""), tmp_path, "actuator[0].lti.pi: missing")
    refused(t.replace('ki = "95 1/s"', "ki = 95"), tmp_path, "actuator[0].lti.pi.ki")
    refused(BASE + "[actuator.lti]\ndesign = \"lead-pi\"\n", tmp_path, "compensator.kind is not \"lti\"")


SETUP = """
[test]
name = "setup"
duration = "1 s"
[rates]
tick = "1024 Hz"
[structure]
mass = ["100 kg", "10 kg"]
stiffness_matrix = [[1e5, 0.0], [0.0, 1e4]]
[setup]
newton_iterations = 6
[[actuator]]
between = ["ground", 1]
k_est = "1e5 N/m"
[actuator.setup]
dof = "ux"
base = ["-1 m", "0 m"]
attach = ["0 m", "0 m"]
[actuator.limits]
stroke = "0.1 m"
velocity = "1 m/s"
[[actuator]]
between = ["ground", 2]
k_est = "1e4 N*m/rad"
c_est = "10 N*m*s"
[actuator.setup]
dof = "rz"
base = ["-1 m", "0.5 m"]
attach = ["0 m", "0.5 m"]
[actuator.limits]
stroke = "0.1 m"
velocity = "1 m/s"
[safety.indicator]
window = "0.5 s"
hold = "0.1 s"
specimen_damping = ["20 N*s/m"]
energy_min = "0.2 J"
[emulator.coupled]
link_stiffness = "1e8 N/m"
mass_x = "10 kg"
mass_y = "10 kg"
inertia_z = "1 kg*m**2"
stiffness_x = "1e5 N/m"
stiffness_rz = "1e4 N*m"
[[emulator.actuator]]
model = "delay_lag"
[[emulator.actuator]]
model = "delay_lag"
[emulator.actuator.coupled]
base = ["-1 m", "0.55 m"]
"""


def test_setup_indicator_and_coupled_plant_reach_their_records(tmp_path):
    d = load(SETUP, tmp_path)
    c = d.cfg
    assert c["setup"] == {"n_newton": 6, "small_angle": 0.0}
    assert c["setup_act"][0] == {"dof": 0, "base": [-1.0, 0.0], "attach": [0.0, 0.0]}
    assert c["setup_act"][1]["dof"] == schema.enum_code("setup_dof", "rz")
    assert c["exp_act"][1]["k_est"] == 1e4 and c["exp_act"][1]["c_est"] == 10.0   # per radian
    assert c["safe_ind"]["window"] == 0.5 and c["safe_ind"]["c_exp"] == [20.0, 0.0]
    assert c["safe_ind"]["e_min"] == 0.2
    assert c["emu_coupled"]["k_link"] == 1e8 and c["emu_coupled"]["k_rz"] == 1e4
    # the emulated geometry defaults to the firmware's setup, or is given
    assert c["emu_coupled_act"][0] == {"base": [-1.0, 0.0], "attach": [0.0, 0.0]}
    assert c["emu_coupled_act"][1] == {"base": [-1.0, 0.55], "attach": [0.0, 0.5]}
    with pytest.raises(sm.NotModelled, match="setup"):
        sm.check_desc(d, margins=False)


@pytest.mark.parametrize("edit,match", [
    (('dof = "rz"', 'dof = "rx"'), "actuator[1].setup.dof"),
    (('base = ["-1 m", "0.5 m"]', 'base = ["-1 m"]'), "actuator[1].setup.base"),
    (('newton_iterations = 6', 'newton_iterations = 99'), "setup.newton_iterations"),
    (('window = "0.5 s"', 'window = "10 ms"'), "window shorter than 16 ticks"),
    (('hold = "0.1 s"', 'hold = "1 s"'), "hold longer than the window"),
    (('specimen_damping = ["20 N*s/m"]', 'specimen_damping = ["1 N", "2 N", "3 N"]'), "up to one damping"),
    (('link_stiffness = "1e8 N/m"', 'link_stiffness = "0 N/m"'), "emulator.coupled.link_stiffness"),
    (('[[emulator.actuator]]\nmodel = "delay_lag"\n[emulator.actuator.coupled]', '[emulator.actuator.coupled]'),
     "every [[actuator]] needs its [[emulator.actuator]]"),
])
def test_setup_mistakes_are_refused(tmp_path, edit, match):
    assert edit[0] in SETUP
    refused(SETUP.replace(*edit), tmp_path, match)


def test_ats_initial_values_and_plant(tmp_path):
    t = BASE + """
[actuator.compensator]
kind = "ats"
[actuator.ats]
expected_delay = "24 ms"
a0_initial = 0.99
a2_initial = 3.1e-4
[actuator.plant]
num = [3.095e6]
den = [1.0, 260.1, 7.629e4, 2.997e6]
"""
    d = load(t, tmp_path)
    assert d.cfg["ats"][0]["a_init"] == [0.99, 0.024, 3.1e-4]
    comp = sm.comp_from_actuator(d.actuators[0], d.dt)
    assert comp.kind == "ats" and comp.a == (0.99, 0.024, 3.1e-4)
    # no [emulator]: rths check uses the characterized model with the specimen k_est x
    L = sm.loop_from_desc(d)
    P = L.actuators[0].plant
    dc = P.Cx @ np.linalg.solve(np.eye(3) - P.Phi, P.Gam)
    assert abs(dc - 3.095e6 / 2.997e6) < 1e-9
    refused(t.replace("a0_initial = 0.99", "a0_initial = 2.0"), tmp_path, "a0_initial, expected_delay, a2_initial) outside their ranges")
    refused(t.replace("num = [3.095e6]", "num = [1.0, 2.0, 3.0, 4.0, 5.0]"), tmp_path, "proper")


@pytest.mark.skipif(not (BENCH / "Case_1.mat").exists(), reason="RTHS benchmark data not found")
def test_mat_structure_and_ground_motion(tmp_path):
    t = f"""
[test]
name = "mat"
duration = "1 s"
[rates]
tick = "1024 Hz"
[structure]
mat = "{BENCH / 'Case_1.mat'}"
[structure.partition]
dof = 1
mass = "29.13 kg"
stiffness = "1190 kN/m"
damping_ratio = 0.0097
[[actuator]]
between = ["ground", 1]
k_est = "1190 kN/m"
[actuator.limits]
stroke = "0.1 m"
velocity = "1 m/s"
[ground_motion]
file = "{BENCH / 'ElCentroAccelNoScaling.mat'}"
unit = "m/s**2"
scale = 0.4
"""
    d = load(t, tmp_path)
    assert d.n == 3 and d.M[0, 0] == 1000.0 - 29.13 and d.damping["kind"] == "matrix"
    assert abs(d.iota[0] - 1000.0 / 970.87) < 1e-12 and d.iota[1] == 1.0
    assert d.ground["dt"] == pytest.approx(0.02) and d.ground["accel"].size == 2060
    g = load(t.replace('unit = "m/s**2"', 'unit = "g0"'), tmp_path).ground
    assert g["accel"][100] == pytest.approx(9.80665 * d.ground["accel"][100])
    refused(t.replace('unit = "m/s**2"\n', ""), tmp_path, "ground_motion.unit: missing")
    refused(t.replace('dof = 1', 'dof = 4'), tmp_path, "structure.partition.dof")
    refused(t.replace("Case_1.mat", "Case_9.mat"), tmp_path, "structure.mat")
    refused(t.replace("[structure.partition]", 'mass = ["1 kg"]\n[structure.partition]'), tmp_path,
            "either structure.mat or the matrices")
    refused(t.replace('scale = 0.4', 'scale = 0.4\nvariable = "X"'), tmp_path, "ground_motion.variable")
