"""An FE frame with an emulated fluid damper on the lockstep SIL runner (issue 14;
hil/scenarios/fe_frame_damper.toml, docs/fe.md "A scenario").

The numerical substructure is a 3-story, 2-bay steel moment frame (24 equations after
the rigid floors and the hinge equalDOFs: PDelta elastic columns, elastic beams, Steel01
rotational zeroLength hinges at the column bases, Rayleigh on the initial stiffness); the
experimental element is a nonlinear Maxwell damper (emulated: 4 ms delay + 2 ms lag
actuator, MFF compensation) between the ground and floor 1, integrated with KR-alpha at
dt = tick = 1/1024 s through the firmware's exec tick (exec_fe_hook.c).

Checks: the run ends DONE without a fault; the tick's FE frame is the standalone FE model
(tests/fe/fe_model_ctypes.py) driven by the run's own measured forces, bit for bit; the
damper cuts the drifts of the undamped twin (specimen none: the same file with a free
actuator) and dissipates energy; the base hinges yield.
"""
from __future__ import annotations

import functools
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "host"))
sys.path.insert(0, str(ROOT / "tests" / "fe"))

from rths import groundmotion, sil, testdesc  # noqa: E402

SCEN = ROOT / "hil" / "scenarios" / "fe_frame_damper.toml"
MY = 4.0e5                # N m, Steel01 Fy of the base hinges (the scenario file)
MIN_RED_FLOOR1 = 0.30     # damper: first-story peak drift reduction (measured 0.46)
MIN_RED_ROOF = 0.15       # roof (measured 0.27)
TOL_REPLAY = 0.0          # the tick's FE step is the standalone step: identical doubles


def _gm(name: str) -> Path:
    p = (SCEN.parent / name).resolve()
    if p.exists():
        return p
    d = groundmotion.find_ground_motion_dir(ROOT)
    if d is None or not (d / p.name).exists():
        pytest.skip(f"ground motion {p.name} not found (set RTHS_GM_DIR)")
    return d / p.name


def _data(specimen: str = "maxwell") -> dict:
    d = tomllib.loads(SCEN.read_text())
    ts = d["fe"]["time_series"][0]
    ts["file"] = str(_gm(ts["file"]))
    if specimen == "none":  # the undamped twin: a free actuator, no force noise
        d["emulator"]["actuator"][0]["specimen"] = {"model": "none"}
        d["emulator"]["actuator"][0]["sensors"]["force_noise"] = "0 N"
    return d


@functools.lru_cache(maxsize=None)
def run(specimen: str = "maxwell"):
    desc = testdesc.parse(_data(specimen), SCEN)
    out = sil.run_test(desc)
    assert out["final_state"] == "DONE", out["final_state"]
    assert np.all(out["fault"] == 0)
    r = out["state"] == 3
    return desc, {k: v[r] for k, v in out.items() if isinstance(v, np.ndarray)}


def peaks(out) -> np.ndarray:
    u = np.vstack([out[f"mon{i}"] for i in range(3)])   # floor1, floor2, roof ux
    drift = np.diff(np.vstack([np.zeros(u.shape[1]), u]), axis=0)
    return np.max(np.abs(drift), axis=1), np.max(np.abs(u[2]))


def test_fe_scenario_runs_done_with_recorders_in_mon_channels():
    desc, out = run()
    assert desc.n == 0 and desc.fe_channels == ["floor1_ux", "floor2_ux", "roof_ux", "hinge1_m", "col11_v"]
    assert abs(len(out["t"]) - 12 * 1024) <= 2        # 12 s at 1024 Hz
    for k in range(5):
        assert np.all(np.isfinite(out[f"mon{k}"]))
    assert out["mon0"][0] == 0.0                      # t = 0: u0 = 0
    assert 0.9 * 4.13 < np.max(np.abs(out["ag"])) < 1.1 * 4.13   # 1.5 x PGA 0.281 g
    # the base hinges yield (Steel01, 2 % hardening): the moment passes My
    assert np.max(np.abs(out["mon3"])) > MY


def _standalone(desc):
    import fe_model_ctypes as fm
    if not fm.available():
        pytest.skip("build/lib/librthsfemodel.so not built (make tests)")
    fe = _data()["fe"]
    g = groundmotion.read_at2(fe["time_series"][0].pop("file"))
    fe["time_series"][0].update(values=[float(x) for x in g.acc], dt=float(g.dt))
    a = desc.actuators[0]
    fe["actuators"][0].update(k_est=a["k_est"], c_est=a["c_est"], force_scale=a["force_scale"])
    m = fm.FeModel(fe)
    m.prepare(kind="KR", dt=desc.dt, rho=desc.integrator["rho_inf"], weighting="displacement",
              commit="alpha")
    return m


@pytest.mark.parametrize("specimen", ["maxwell", "none"])
def test_tick_equals_standalone_fe_model_replayed_with_measured_forces(specimen):
    desc, out = run(specimen)
    rec = _standalone(desc).replay(out["act0.force"])
    for k in range(5):
        s = out[f"mon{k}"][1:]
        err = np.max(np.abs(rec[:, k] - s)) / np.max(np.abs(s))
        assert err <= TOL_REPLAY, (desc.fe_channels[k], err)


def test_damper_reduces_drifts_and_dissipates_energy():
    _, dam = run("maxwell")
    _, und = run("none")
    (d_dam, roof_dam), (d_und, roof_und) = peaks(dam), peaks(und)
    assert 1 - d_dam[0] / d_und[0] >= MIN_RED_FLOOR1, (d_dam, d_und)
    assert 1 - roof_dam / roof_und >= MIN_RED_ROOF, (roof_dam, roof_und)
    f, x = dam["act0.force"], dam["act0.disp"]
    energy = np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(x))
    assert energy > 0.0
    assert np.all(und["act0.force"] == 0.0)


def test_pre_run_check_says_an_fe_frame_is_not_modelled():
    """`rths run` / `rths sil` check the loop before they run: an [fe] frame is not a model
    the stability check linearizes, so the verdict is 'not checked', saying why (it was an
    IndexError: the whole-loop check took the FE test's 0 dense DOFs as a model)."""
    from rths import preflight
    d = testdesc.load(SCEN)
    verdict, text = preflight.stability_check(d)
    assert verdict is None
    assert "not checked" in text and "[fe] frame" in text, text
