"""The test file's [fe] section -> fe_* records -> blob staged by the firmware
(host/rths/fe_desc.py, firmware/src/exec/exec_fe_hook.c, docs/fe.md).

Every refusal names the TOML key: the host's own checks (tags, shapes, enums) and the
firmware's (geometry, fibers, singular factor), which reach the host through
rths_sil_check with the key the hook maps the model's field to."""
import copy
import tomllib
from pathlib import Path

import pytest

from rths import testdesc


ROOT = Path(__file__).resolve().parents[2]

HEAD = """
[test]
schema = 2
name = "fe_portal"
duration = "2 s"
[rates]
tick = "1024 Hz"
integration_every = 1
[[actuator]]
k_est = "2e6 N/m"
[actuator.limits]
stroke = "0.3 m"
velocity = "1 m/s"
force = "50 kN"
[integrator]
kind = "kr-alpha"
rho_inf = 0.8
"""

FE = """
[fe]
units = "SI"
nodes = [[1, 0.0, 0.0], [2, 6.0, 0.0], [3, 0.0, 3.5], [4, 6.0, 3.5]]
fix = [[1, 1, 1, 1], [2, 1, 1, 1]]
mass = [[3, 2e4, 2e4, 50.0], [4, 2e4, 2e4, 50.0]]
damping = {alpha_m = 0.2, beta_k_init = 0.002}
[[fe.materials]]
tag = 1
type = "Steel01"
params = [2e5, 2e7, 0.02]
[[fe.elements]]
tag = 1
type = "elasticBeamColumn"
nodes = [1, 3]
A = 0.015
E = 200e9
Iz = 5e-4
transf = "Linear"
[[fe.elements]]
tag = 2
type = "elasticBeamColumn"
nodes = [2, 4]
A = 0.015
E = 200e9
Iz = 5e-4
[[fe.elements]]
tag = 3
type = "elasticBeamColumn"
nodes = [3, 4]
A = 0.01
E = 200e9
Iz = 3.5e-4
[[fe.time_series]]
tag = 1
type = "Path"
dt = 0.01
values = [0.0, 0.5, 1.0, 0.5, 0.0, -0.5, -1.0, -0.5, 0.0]
factor = 9.81
[[fe.excitation]]
direction = 1
series = 1
[[fe.recorders]]
channel = "roof_ux"
kind = "node_disp"
node = 3
dof = 1
[[fe.recorders]]
channel = "col_force"
kind = "element_force"
element = 1
component = 1
[[fe.actuators]]
dofs = [[3, 1, 1.0]]
"""


def _base():
    return tomllib.loads(HEAD + FE)


def _refused(data, *words):
    with pytest.raises(testdesc.TestFileError) as e:
        d = testdesc.parse(data)
        testdesc.compile_blob(d)
    msg = str(e.value)
    for w in words:
        assert w in msg, msg
    return msg


def test_fe_section_compiles_and_stages():
    d = testdesc.parse(_base())
    assert d.n == 0 and d.fe_channels == ["roof_ux", "col_force"]
    assert len(d.cfg["fe_element"]) == 3 and d.cfg["fe_model"]["n_nodes"] == 4
    assert "model" not in d.cfg and "exp_act" not in d.cfg
    blob = testdesc.compile_blob(d)  # staged through the firmware (rths_sil_check)
    assert len(blob) > 1000


def test_host_refusals_name_the_key():
    b = _base()
    b["fe"]["elements"][0]["nodes"] = [1, 99]
    _refused(b, "fe.elements[0].nodes", "99")
    b = _base()
    b["fe"]["elements"][1]["type"] = "nonsenseElement"
    _refused(b, "fe.elements[1].type")
    b = _base()
    b["fe"]["recorders"][1]["element"] = 7
    _refused(b, "fe.recorders[1].element")
    b = _base()
    b["fe"]["excitation"][0]["series"] = 5
    _refused(b, "fe.excitation[0].series")
    b = _base()
    b["fe"]["actuators"][0]["dofs"] = [[3, 4, 1.0]]
    _refused(b, "fe.actuators[0].dofs[0][1]")
    b = _base()
    b["fe"]["solver"] = {"ordering": "nd", "speed": "fast"}
    _refused(b, "fe.solver.speed")
    b = _base()
    b["fe"]["units"] = "kip-in"
    _refused(b, "fe.units")
    b = _base()
    b["structure"] = {"mass": ["1000 kg"]}
    _refused(b, "structure", "[fe]")
    b = _base()
    b["fe"]["bogus"] = 1
    _refused(b, "fe", "bogus")


def test_firmware_refusals_name_the_key():
    # zero-length frame element: node 4 moved onto node 3 (elements 2 and 3 touch it)
    b = _base()
    b["fe"]["nodes"][3] = [4, 0.0, 3.5]
    _refused(b, "fe.elements[", "length")
    # a DOF with neither mass nor stiffness: a singular factor
    b = _base()
    b["fe"]["nodes"].append([5, 9.0, 0.0])
    _refused(b, "fe.nodes", "singular")
    # a fiber section with no fibers
    b = _base()
    b["fe"]["sections"] = [{"tag": 1, "type": "Fiber", "patches": [], "fibers": [], "layers": []}]
    b["fe"]["elements"][0] = {"tag": 1, "type": "dispBeamColumn", "nodes": [1, 3], "section": 1,
                              "transf": "Linear", "points": 3}
    _refused(b, "fe.sections", "fiber")
    # a material the firmware refuses (Steel01 with zero stiffness)
    b = _base()
    b["fe"]["materials"][0]["params"] = [2e5, 0.0, 0.02]
    b["fe"]["elements"].append({"tag": 9, "type": "zeroLength", "nodes": [1, 1], "materials": [1],
                                "dirs": [1]})
    _refused(b, "fe.materials[0]")


def test_over_capacity_is_refused_with_the_field():
    from rths import schema
    b = _base()
    cap = schema.LIMITS["RTHS_FE_MAX_RECORDERS"]
    b["fe"]["recorders"] = [{"channel": f"r{i}", "kind": "node_disp", "node": 3, "dof": 1}
                            for i in range(cap + 1)]
    _refused(b, "fe.recorders", "RTHS_FE_MAX_RECORDERS")


def test_imported_script_round_trip_to_blob(tmp_path):
    """rths import-opensees output + the test's own header -> records -> staged blob."""
    from rths.opensees_import import import_file, to_toml
    res = import_file(ROOT / "tests/fe/scripts/frame_hinges.py")
    assert not res.unsupported
    text = HEAD + "\n" + to_toml(res, "frame_hinges.py") + "\n[[fe.actuators]]\ndofs = [[101, 1, 1.0]]\n"
    data = tomllib.loads(text)
    # the imported frame's series file path is relative to the script's folder
    d = testdesc.parse(copy.deepcopy(data), source=ROOT / "tests/fe/scripts/test.toml")
    assert len(d.cfg["fe_element"]) == len(res.fe["elements"])
    assert d.fe_channels
    testdesc.compile_blob(d)


def test_actuator_on_a_fixed_dof_is_refused():
    b = _base()
    b["fe"]["actuators"][0]["dofs"] = [[1, 1, 1.0]]  # node 1 is fixed
    _refused(b, "fe.actuators[0].dofs")
