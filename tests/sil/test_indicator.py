"""The online energy stability indicator in the tick ([safety.indicator], issue 16 item 7;
docs/control.md 13): it never trips on the stable scenarios of hil/scenarios (each run
with the indicator added), it holds with its own reason (energy) on deliberately
unstable configurations long before a displacement limit would, its telemetry is the
energy balance of the logged signals, and its noise floor ("auto") is what the sensors'
noise implies."""
import copy
import math
import tomllib

import numpy as np
import pytest
from conftest import ROOT

from rths import sil, testdesc
from rths.groundmotion import find_ground_motion_dir

SCEN = ROOT / "hil" / "scenarios"
SAFE_ENERGY, SAFE_STROKE_CMD = 13, 2
TOL_ENERGY = 1e-9      # relative: the telemetered injected energy vs the logged signals
# unstable by design (docs/scenarios.md): not "stable scenarios"
UNSTABLE = {"benchmark_mff.toml": "MFF diverges at 69 Hz (velocity HOLD at 6.1 s)",
            "seed002_free_vibration.toml": "5 ms delay > the critical 3.18 ms: the vibration grows"}
STABLE = sorted(p.name for p in SCEN.glob("*.toml")
                if not p.name.startswith("sweep_") and p.name not in set(UNSTABLE))


def _raw(name, indicator=True):
    p = SCEN / name
    raw = tomllib.loads(p.read_text())
    gm = raw.get("ground_motion", {}).get("file", "")
    if gm.upper().endswith(".AT2"):
        d = find_ground_motion_dir(ROOT)
        f = d / gm.rsplit("/", 1)[-1] if d is not None else None
        if f is None or not f.exists():
            pytest.skip("PEER ground motions not found (set RTHS_GM_DIR)")
        raw["ground_motion"]["file"] = str(f)
    if indicator:
        raw.setdefault("safety", {}).setdefault("indicator", {})
    else:
        raw.get("safety", {}).pop("indicator", None)
    return raw, p


def _run(raw, p):
    d = testdesc.parse(raw, p)
    out = sil.run_test(d)
    return d, out, out["state"] == 3


@pytest.mark.parametrize("name", STABLE)
def test_never_trips_on_the_stable_scenarios(name):
    raw, p = _raw(name)
    d, out, run = _run(raw, p)
    armed = out["ind.e_inj"][run] > d.cfg["safe_ind"]["e_min"]
    r = out["ind.ratio"][run][armed]
    print(f"{name}: {out['final_state']}, energy floor {d.cfg['safe_ind']['e_min']:.3g} J, "
          f"ratio max above it {np.max(r, initial=0.0):.3f}")
    assert out["final_state"] == "DONE" and out["fault"][-1] == 0


def test_holds_a_growing_free_vibration_early():
    """seed002_free_vibration: the whole spring behind 5 ms (critical 3.18 ms).  Without the
    indicator the vibration grows for the whole 10 s (no limit is reached); with it the
    test holds at 1.25 s (a full 1 s window + the 0.25 s hold), at less than half the
    amplitude the vibration reaches by the end."""
    raw, p = _raw("seed002_free_vibration.toml", indicator=False)
    _, free, frun = _run(raw, p)
    raw, p = _raw("seed002_free_vibration.toml")
    _, out, run = _run(raw, p)
    assert free["final_state"] == "DONE"
    assert out["final_state"] == "HOLD" and out["fault"][-1] == SAFE_ENERGY
    t_trip = out["t"][run][-1]
    a_trip = np.max(np.abs(out["act0.disp"][run]))
    a_end = np.max(np.abs(free["act0.disp"][frun][-1000:]))
    print(f"free vibration at 5 ms: HOLD energy at {t_trip:.2f} s, |x| {1e3 * a_trip:.3f} mm; "
          f"without the indicator {1e3 * a_end:.3f} mm at 10 s")
    assert t_trip < 2.0 and a_trip < 0.5 * a_end


def test_holds_case1_without_compensation_before_the_stroke_limit():
    """The benchmark loop without compensation (unstable: the README): the stroke limit
    (0.1 m) trips at 15.1 s without the indicator; the indicator holds first, at a few mm."""
    try:
        raw, p = _raw("benchmark_case1.toml", indicator=False)
        a = raw["actuator"][0]
        a["compensator"] = {"kind": "none"}
        a.pop("lti")
        _, ref, rrun = _run(copy.deepcopy(raw), p)
    except testdesc.TestFileError as e:
        if "not found" in str(e):
            pytest.skip("RTHS benchmark data not found")
        raise
    raw.setdefault("safety", {})["indicator"] = {}
    _, out, run = _run(raw, p)
    assert ref["final_state"] == "HOLD" and ref["fault"][-1] == SAFE_STROKE_CMD
    assert out["final_state"] == "HOLD" and out["fault"][-1] == SAFE_ENERGY
    t_stroke, t_energy = ref["t"][rrun][-1], out["t"][run][-1]
    x = np.max(np.abs(out["act0.disp"][run]))
    print(f"Case 1, no compensation: stroke HOLD at {t_stroke:.2f} s without the indicator; energy HOLD "
          f"at {t_energy:.2f} s, max |x_m| {1e3 * x:.2f} mm")
    assert t_energy < t_stroke - 5.0 and x < 0.1 * 0.1


def test_telemetry_is_the_energy_balance_of_the_logged_signals():
    """ind.e_inj = sum over the window of (f_k + f_{k-1})/2 ((x_m,k - x_m,k-1) - (x_n,k -
    x_n,k-1)), each reading against the previous tick's uncompensated target."""
    raw, p = _raw("seed002_sdof_delay.toml")
    d, out, run = _run(raw, p)
    f, xm, xt = out["act0.force"][run], out["act0.disp"][run], out["act0.target"][run]
    W = int(round(d.cfg["safe_ind"]["window"] * d.rate_hz))
    # x_n at row j is the target logged at row j - 1 (the indicator runs before the step)
    xn = np.r_[np.nan, xt[:-1]]
    inj = 0.5 * (f[1:] + f[:-1]) * (np.diff(xm) - np.diff(xn))
    # the indicator starts one tick into the run (the integrator's first step)
    for j in (W + 10, len(inj) // 2, len(inj) - 1):
        want = np.sum(inj[j - W + 1:j + 1])
        got = out["ind.e_inj"][run][j + 1]
        assert abs(got - want) <= TOL_ENERGY * max(1.0, abs(want)), (j, got, want)


def test_auto_noise_floor_is_the_sensor_noise():
    raw, p = _raw("benchmark_case1.toml")
    try:
        d = testdesc.parse(raw, p)
    except testdesc.TestFileError as e:
        pytest.skip(str(e))
    W = d.cfg["safe_ind"]["window"] * d.rate_hz
    want = 10 * math.sqrt(W) * 1.6e-5 * 2.18          # [emulator.actuator.sensors]
    assert abs(d.cfg["safe_ind"]["e_min"] - want) < 1e-12
    raw["safety"]["indicator"]["energy_min"] = "0.5 J"
    assert testdesc.parse(raw, p).cfg["safe_ind"]["e_min"] == 0.5
    raw["safety"]["indicator"]["energy_min"] = 0.5
    with pytest.raises(testdesc.TestFileError, match="energy_min"):
        testdesc.parse(raw, p)


def test_fe_frame_dissipation_is_its_rayleigh_damping():
    """With an [fe] frame the indicator's E_diss is the frame's Rayleigh damping, v^T C v
    with C = alphaM M + betaK K0 at the committed state (rths_fe_damping_power; the C test
    test_fe_model.c checks it against the assembled C to 1e-13).  The damped frame
    dissipates energy in every full window once it moves; the same frame without Rayleigh
    damping dissipates none (E_diss is exactly 0: the damper specimen's own damping is not
    declared in specimen_damping), and the indicator still never trips on either."""
    raw, p = _raw("fe_frame_damper.toml")
    d, out, run = _run(raw, p)
    W = int(round(d.cfg["safe_ind"]["window"] * d.rate_hz))
    e_diss = out["ind.e_diss"][run]
    assert out["final_state"] == "DONE" and out["fault"][-1] == 0
    moving = np.arange(len(e_diss)) > W + int(3.0 * d.rate_hz)   # full windows after 3 s
    assert np.all(e_diss[moving] > 0.0)
    raw, p = _raw("fe_frame_damper.toml")
    raw["fe"]["damping"] = {"alpha_m": 0.0, "beta_k_init": 0.0}
    _, und, urun = _run(raw, p)
    assert und["final_state"] == "DONE" and und["fault"][-1] == 0
    assert np.all(und["ind.e_diss"][urun] == 0.0)
    print(f"FE frame: E_diss over the window up to {np.max(e_diss):.4g} J with Rayleigh damping, "
          f"{np.max(und['ind.e_diss'][urun]):.3g} J without")
