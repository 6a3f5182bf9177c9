"""Multi-actuator kinematics end to end (issue 16 item 5), from the test file
hil/scenarios/setup_two_actuators.toml: a frame node driven in translation and rotation
by two actuators through the firmware's experimental setup (exact inverse kinematics at
step rate before shaping, forward kinematics + J^T f on the readings) and the emulator's
coupled plant (the pistons drive the node through stiff links to a rigid coupler).

Asserted: both DOFs track with NPE < 5 % (the acceptance) at a rotation beyond the
small-angle range; the telemetered pose is the forward kinematics of the measured
strokes; the hybrid response is the whole structure's (numerical part + the emulated
node's mass, stiffness and damping, integrated by scipy) within TOL_REF of the peak, which
only holds when J^T f of the load cells enters the model correctly; without compensation
the loop is unstable and the online indicator holds it long before a stroke limit; bad
setup tables are refused naming the key."""
import copy
import math
import tomllib

import numpy as np
import pytest
from conftest import ROOT
from scipy.integrate import solve_ivp
from scipy.linalg import eigh

from rths import sil, testdesc
from rths.indices import npe

FILE = ROOT / "hil" / "scenarios" / "setup_two_actuators.toml"
TOL_NPE = 5.0          # %, issue 16 acceptance
TOL_REF = 0.03         # hybrid vs the whole structure, of the peak (link flexibility, 3 deg geometry)
TOL_FK = 1e-9          # m: strokes of the telemetered pose vs the readings
SAFE_ENERGY = 13
GEOM = (((-1.2, 0.0), (0.0, 0.0)), ((-1.2, 0.6), (0.0, 0.6)))    # (base, attach) of the file


def _raw():
    return tomllib.loads(FILE.read_text())


def _run(raw):
    d = testdesc.parse(raw, FILE)
    out = sil.run_test(d)
    return d, out, out["state"] == 3


@pytest.fixture(scope="module")
def nominal():
    return _run(_raw())


def strokes(ux, rz):
    """Exact strokes of the file's geometry at the node pose (ux, 0, rz)."""
    out = []
    for B, a in GEOM:
        c, s = np.cos(rz), np.sin(rz)
        P = np.stack([ux + c * a[0] - s * a[1], s * a[0] + c * a[1]])
        out.append(np.hypot(P[0] - B[0], P[1] - B[1]) - np.hypot(a[0] - B[0], a[1] - B[1]))
    return out


def test_node_tracks_translation_and_rotation(nominal):
    d, out, run = nominal
    assert out["final_state"] == "DONE" and out["fault"][-1] == 0
    n_u = npe(out["mon0"][run], out["setup.ux"][run])
    n_r = npe(out["mon1"][run], out["setup.rz"][run])
    print(f"NPE ux {n_u:.3f} %, rz {n_r:.3f} %; peaks {1e3 * np.max(np.abs(out['mon0'][run])):.2f} mm, "
          f"{math.degrees(np.max(np.abs(out['mon1'][run]))):.2f} deg")
    assert n_u < TOL_NPE and n_r < TOL_NPE
    assert np.max(np.abs(out["mon1"][run])) > math.radians(2.5)       # beyond small angles
    assert np.max(np.abs(out["mon0"][run])) > 0.02


def test_pose_is_the_forward_kinematics_of_the_readings(nominal):
    _, out, run = nominal
    s0, s1 = strokes(out["setup.ux"][run], out["setup.rz"][run])
    assert np.max(np.abs(s0 - out["act0.disp"][run])) < TOL_FK
    assert np.max(np.abs(s1 - out["act1.disp"][run])) < TOL_FK
    assert "setup.uy" not in out                                     # not a controlled DOF: not sent


def test_hybrid_response_is_the_whole_structure(nominal):
    d, out, run = nominal
    t = out["t"][run]
    raw = _raw()
    e = raw["emulator"]["coupled"]
    q = lambda k, u: testdesc.si(e[k], u)  # noqa: E731
    M = np.diag([2000.0, 500.0])
    K_ip = d.K + np.diag([a["k_est"] for a in d.actuators])
    w2 = eigh(K_ip, M, eigvals_only=True)
    wa, wb = np.sqrt(w2)
    z = d.damping["zeta"]
    C = 2 * wa * wb * z / (wa + wb) * M + 2 * z / (wa + wb) * K_ip      # the firmware's Rayleigh
    C = C + np.diag([q("damping_x", "N*s/m"), q("damping_rz", "N*m*s")])
    Mt = M + np.diag([q("mass_x", "kg"), q("inertia_z", "kg*m**2")])
    Kt = d.K + np.diag([q("stiffness_x", "N/m"), q("stiffness_rz", "N*m")])
    loads = d.loads

    def F(tt):
        return np.array([L["amplitude"] * math.sin(2 * math.pi * tt / L["period"])
                         if tt < L["period"] * L["cycles"] else 0.0 for L in loads])
    s = solve_ivp(lambda tt, y: np.r_[y[2:], np.linalg.solve(Mt, F(tt) - C @ y[2:] - Kt @ y[:2])],
                  (0, t[-1]), np.zeros(4), t_eval=t, max_step=1e-3, rtol=1e-9, atol=1e-12)
    for i in range(2):
        x = out[f"mon{i}"][run]
        err = np.max(np.abs(x - s.y[i])) / np.max(np.abs(s.y[i]))
        print(f"DOF {i + 1}: peak {np.max(np.abs(x)):.5g} vs {np.max(np.abs(s.y[i])):.5g}, error {100 * err:.2f} % of the peak")
        assert err < TOL_REF


def test_without_compensation_the_indicator_holds_before_any_stroke_limit():
    raw = _raw()
    for a in raw["actuator"]:
        a["compensator"] = {"kind": "none"}
    d, out, run = _run(raw)
    assert out["final_state"] == "HOLD" and out["fault"][-1] == SAFE_ENERGY
    stroke = max(np.max(np.abs(out[f"act{k}.disp"][run])) for k in range(2))
    print(f"uncompensated: HOLD energy at {out['t'][run][-1]:.2f} s, max stroke {1e3 * stroke:.2f} mm of 200")
    assert stroke < 0.5 * 0.2


def test_small_angle_option_runs_and_is_reported():
    raw = _raw()
    raw["setup"]["small_angle"] = True
    d, out, run = _run(raw)
    assert out["final_state"] == "DONE"
    # the linearized forward kinematics misreads the pose at 3 degrees: reported, not asserted
    n_r = npe(out["mon1"][run], out["setup.rz"][run])
    print(f"small angle: NPE rz {n_r:.3f} %")


@pytest.mark.parametrize("mod,msg", [
    (lambda r: r["actuator"][0]["setup"].pop("dof"), "actuator[0].setup.dof: missing"),
    (lambda r: r["actuator"][0]["setup"].update(attach=["-1.2 m", "0 m"]), "zero length"),
    (lambda r: (r["actuator"][1]["setup"].update(dof="ux"), r["actuator"][1].update(k_est="2e5 N/m")),
     "actuator[].setup"),                                   # two actuators on one DOF
    (lambda r: r["actuator"][1]["setup"].update(dof="ux"), "not convertible to N/m"),  # k_est per radian
    (lambda r: r["actuator"][0].update(disp_scale=2.0), "actuator[].disp_scale"),
    (lambda r: r["emulator"]["actuator"][0].update(specimen={"model": "msd", "k": "1 N/m"}), "coupled"),
])
def test_bad_setups_are_refused_naming_the_key(mod, msg):
    raw = _raw()
    mod(raw)
    with pytest.raises(testdesc.TestFileError) as e:
        d = testdesc.parse(raw, FILE)
        testdesc.compile_blob(d)
    assert msg in str(e.value), str(e.value)
