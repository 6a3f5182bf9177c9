"""Scenario 5: the RTHS benchmark plant (ALGORITHMS.md 8.1) with a 3-story partition, J1-J9.

Files: hil/scenarios/benchmark_reference.toml (the whole structure numerical, the plant
driven open loop with the first-floor response: use_force = false), benchmark_mff.toml
and benchmark_ats.toml (floor 1's specimen m_e, c_e, k_e emulated behind the benchmark
plant, nominal parameters, benchmark sensor noise), 4096 Hz, El Centro RSN6 x 0.4 (BM
main.m eq_intensity), the first 15 s.

Method (docs/scenarios.md "Scenario 5"):
- x_r, the reference response, is the SIL reference run's committed displacements; it is
  checked against scipy (matrix exponential) of the full structure;
- the plant's delay for the fair MFF baseline is measured on the same reference run: the
  actuator follows the first-floor target open loop, so rths.indices.tracking_delay of
  the measured displacement against the target is the plant's delay on this signal; it
  is checked against -arg G(j w_d) / w_d of the closed-form plant at the dominant
  frequency w_d of the target;
- MFF is the "states" variant u + tau v + tau^2 a / 2 (integrator states, no noise
  amplification of measured signals), tau = the measured delay.

Asserted: the partition reproduces the reference with an ideal actuator; ATS tracking
J2 is at least 2x lower than MFF's over the run (MFF's second-order term has a loop gain
~ (w tau)^2 / 2 ~ 50 at 69 Hz and the run diverges there; before it grows, ATS is
still more than 2x lower); ATS J1 ~ 0; the ATS coefficients converge to the Taylor
coefficients of 1/G(s) at s = 0 (so ats.amp = 1/a0 -> G(0), the plant's DC gain, and not |G(j w_d)|), and the
compensated gain (a0 - a2 w^2 + j a1 w) G(j w) at w_d is 1 within a few %.
"""
import math
import tomllib

import numpy as np
import pytest
from conftest import ROOT
from scipy.signal import lsim

from rths import sil, testdesc
from rths.groundmotion import find_ground_motion_dir
from rths.indices import benchmark_indices, tracking_delay
# the plant's nominal parameters, ALGORITHMS.md 8.1 ("should not be modified" block of BM)
BN = dict(gain=1.0261, a1b0=2.1283e13, a2=4.2297e6, beta1=425.0, beta2=9.9976e4, a3=3.3)

SCEN = ROOT / "hil" / "scenarios"
FS = 4096.0
DT = 1.0 / FS
ME, CE, KE = 29.13, 114.220867, 1.19e6      # benchmark specimen (BM F1_input_file.m)
TOL_REF = 5e-4        # SIL reference vs scipy, of the peak (KR-alpha at 4096 Hz, mode 1 dominant)
TOL_PARTITION = 2e-3  # partitioned + ideal actuator vs reference, of the peak
TOL_DELAY = 2 * DT    # measured open-loop delay vs -arg G / w at w_d (lag grid is one sample)
TOL_GAIN = 0.02       # open-loop amplitude ratio vs |G(j w_d)|
TOL_TAYLOR = (0.005, 0.03, 0.05)  # ATS a0, a1, a2 vs the Taylor coefficients of 1/G at 0
TOL_COMP = 0.02       # |C(j w_d) G(j w_d)| - 1
EARLY = 4.0           # s: window before MFF's high-frequency divergence grows


def plant(s):
    """Closed-form benchmark plant (ALGORITHMS.md 8.1) at nominal values, with the specimen."""
    q = (s + BN["a3"]) * (ME * s * s + CE * s + KE) + BN["a2"] * s
    return BN["gain"] * BN["a1b0"] / ((s * s + BN["beta1"] * s + BN["beta2"]) * q + BN["a1b0"])


def _run(name, gm, mod=None):
    p = SCEN / name
    raw = tomllib.loads(p.read_text())
    raw["ground_motion"]["file"] = str(gm)
    if mod is not None:
        mod(raw)
    out = sil.run_test(testdesc.parse(raw, p))
    run = out["state"] == 3
    return out, run


@pytest.fixture(scope="module")
def runs():
    d = find_ground_motion_dir(ROOT)
    gm = d / "RSN6_IMPVALL.I_I-ELC180.AT2" if d is not None else None
    if gm is None or not gm.exists():
        pytest.skip("PEER ground motions not found (set RTHS_GM_DIR)")
    res = {}
    ref, r = _run("benchmark_reference.toml", gm)
    assert ref["final_state"] == "DONE"
    res["ref"] = ref
    res["x_r"] = np.stack([ref[f"mon{i}"][r] for i in range(3)], axis=1)   # u_j, j = 0..
    res["ag"] = ref["ag"][r]
    # row j + 1 measures the command sent at row j, which targets u_{j+1} = mon0[j + 1]
    xt, xm = ref["mon0"][r][1:], ref["act0.disp"][r][1:]
    res["tau_ol"] = tracking_delay(xt, xm, DT, max_lag=200)
    lag = int(round(res["tau_ol"] / DT))
    res["gain_ol"] = float(np.dot(xm[lag:], xt[:xt.size - lag]) / np.dot(xt[:xt.size - lag], xt[:xt.size - lag]))
    spec = np.abs(np.fft.rfft(xt))
    res["f_d"] = float(np.fft.rfftfreq(xt.size, DT)[np.argmax(spec)])

    def ideal(raw):
        raw["actuator"][0]["compensator"] = {"kind": "none"}
        raw["actuator"][0].pop("ats", None)
        sp = raw["emulator"]["actuator"][0]["specimen"]
        raw["emulator"]["actuator"][0] = {"model": "delay_lag", "order": 0, "delay": "0 ms",
                                          "specimen": sp,
                                          "sensors": {"disp_noise": 0, "force_noise": 0}}
    res["ideal"] = _run("benchmark_ats.toml", gm, ideal)

    def mff(raw):
        raw["actuator"][0]["compensator"]["delay"] = f"{res['tau_ol'] * 1e3:.6f} ms"
    res["mff"] = _run("benchmark_mff.toml", gm, mff)
    res["ats"] = _run("benchmark_ats.toml", gm)
    for k in ("mff", "ats"):
        out, run = res[k]
        n = min(run.sum(), res["x_r"].shape[0])
        xt, xm = out["mon0"][run][1:n], out["act0.disp"][run][1:n]
        xn = np.stack([out["mon1"][run][1:n], out["mon2"][run][1:n]], axis=1)
        res["J_" + k] = benchmark_indices(xm, xt, DT, x_ref=res["x_r"][1:n], x_num=xn)
        ne = int(EARLY * FS)
        res["J2early_" + k] = benchmark_indices(xm[:ne], xt[:ne], DT)["J2"]
        print(k, out["final_state"], f"t_end = {n * DT:.2f} s",
              {j: round(v, 2) for j, v in res["J_" + k].items()}, f"J2(0-{EARLY:g} s) = {res['J2early_' + k]:.2f}")
    print(f"open loop: tau = {res['tau_ol'] * 1e3:.3f} ms, gain = {res['gain_ol']:.4f}, f_d = {res['f_d']:.3f} Hz")
    return res


def test_reference_run_is_the_exact_structure(runs):
    M = np.diag([1000.0] * 3)
    K = np.array([[5e6, -2.5e6, 0], [-2.5e6, 5e6, -2.5e6], [0, -2.5e6, 2.5e6]])
    C = np.array([[3020.00674924, -1182.01809701, 0.0],
                  [-1182.01809701, 3020.00674924, -1182.01809701],
                  [0.0, -1182.01809701, 1837.98865222]])
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    B = np.vstack([np.zeros((3, 1)), -np.ones((3, 1))])          # x'' = ... - iota ag
    ag = runs["ag"]
    _, y, _ = lsim((A, B, np.hstack([np.eye(3), np.zeros((3, 3))]), np.zeros((3, 1))), ag,
                   np.arange(ag.size) * DT)
    xr = runs["x_r"]
    for i in range(3):
        assert np.max(np.abs(xr[:, i] - y[:, i])) < TOL_REF * np.max(np.abs(y[:, i])), i


def test_partition_with_ideal_actuator_reproduces_reference(runs):
    out, run = runs["ideal"]
    assert out["final_state"] == "DONE"
    n = min(run.sum(), runs["x_r"].shape[0])
    for i in range(3):
        x, r = out[f"mon{i}"][run][:n], runs["x_r"][:n, i]
        assert np.max(np.abs(x - r)) < TOL_PARTITION * np.max(np.abs(r)), i


def test_open_loop_delay_and_gain_match_the_plant(runs):
    w = 2 * math.pi * runs["f_d"]
    g = plant(1j * w)
    assert 3.0 < runs["f_d"] < 4.0                                # the first mode (3.54 Hz)
    assert abs(runs["tau_ol"] - (-np.angle(g) / w)) < TOL_DELAY
    assert abs(runs["gain_ol"] - abs(g)) < TOL_GAIN * abs(g)


def test_ats_tracks_at_least_twice_better_than_mff(runs):
    Jm, Ja = runs["J_mff"], runs["J_ats"]
    assert runs["ats"][0]["final_state"] == "DONE"
    assert Ja["J2"] * 2.0 <= Jm["J2"], (Ja["J2"], Jm["J2"])
    assert Ja["J3"] * 2.0 <= Jm["J3"]
    assert Ja["J4"] < Jm["J4"]
    # also before MFF's divergence grows: ATS corrects the amplitude (|G(j w_d)| = 0.92) too
    assert runs["J2early_ats"] * 2.0 <= runs["J2early_mff"]


def test_ats_delay_near_zero_and_coefficients_are_the_inverse_plant(runs):
    out, run = runs["ats"]
    assert runs["J_ats"]["J1"] <= 0.1 * runs["tau_ol"] * 1e3            # ms
    a = np.array([out["ats.a0"][run][-1], out["ats.a1"][run][-1], out["ats.a2"][run][-1]])
    h = 1e-3                                                              # 1/G is a polynomial/const
    ig = [1 / plant(h), 1 / plant(0.0), 1 / plant(-h)]
    taylor = np.array([ig[1], (ig[0] - ig[2]) / (2 * h), (ig[0] - 2 * ig[1] + ig[2]) / (2 * h * h)]).real
    for i in range(3):
        assert abs(a[i] - taylor[i]) < TOL_TAYLOR[i] * abs(taylor[i]), (i, a[i], taylor[i])
    # hence the amplitude estimate 1/a0 is the plant's DC gain (1.0075 at nominal values)
    assert abs(out["ats.amp"][run][-1] - plant(0.0)) < TOL_TAYLOR[0] * plant(0.0)
    assert abs(out["ats.delay"][run][-1] - a[1] / a[0]) < 1e-12
    # and the compensated plant is ~1 at the dominant frequency
    w = 2 * math.pi * runs["f_d"]
    cg = (a[0] - a[2] * w * w + 1j * a[1] * w) * plant(1j * w)
    assert abs(abs(cg) - 1.0) < TOL_COMP
    assert abs(np.angle(cg) / w) < 2 * DT


def test_ats_command_has_all_three_terms(runs):
    """u_c = a0 x_t + a1 x_t' + a2 x_t'' (ALGORITHMS.md 4.4), with the target's backward
    differences at n_sub = 1.  (exec.c used to pass x_t'' = 0 to the ATS: the a2 term
    was lost, and J2 was 5.6 % instead of 1.5 % here.)"""
    out, run = runs["ats"]
    x = out["act0.target"][run]
    v = np.diff(x) / DT
    acc = np.diff(v) / DT
    # coefficients of the tick before: the regression may update them after the command
    a0, a1, a2 = (out[f"ats.a{i}"][run][1:-1] for i in range(3))
    pred = a0 * x[2:] + a1 * v[1:] + a2 * acc
    cmd = out["act0.cmd"][run][2:]
    err = np.abs(cmd - pred)
    assert np.quantile(err, 0.99) < 1e-9 * np.max(np.abs(cmd))
    # the a2 term is not negligible: dropping it leaves a residual of a few % of the peak
    assert np.max(np.abs(a2 * acc)) > 0.02 * np.max(np.abs(cmd))


# ==========================================================================================
# Scenario 5 on the benchmark's own data: hil/scenarios/benchmark_case1.toml (structure.mat =
# Case_1.mat partitioned at floor 1, ground_motion.file = ElCentroAccelNoScaling.mat x 0.4, the
# benchmark plant with its sensor noise and 2^-18 m quantizer, the online stability indicator
# on), the nominal plant and 20 perturbed plants drawn by rths.benchmark.perturbed_plants
# (numpy, seed 2020), five controllers, every one in the lockstep SIL: none; the benchmark's
# sample controller G_T + PI (the firmware's LTI cascade, design = "lead-pi", 18-bit
# converters); MFF (integrator states, tuned by J2); ATS (initial values from the
# characterized model); the robust H-infinity controller + feedforward (rths.robust, the
# firmware's LTI cascade, the same converters).  `make test` runs the plants in SUBSET with
# every assertion; `make bench` (tests/bench/bench_scenario5.py) all 21 and prints the tables
# of docs/scenarios.md.
import copy  # noqa: E402
import os  # noqa: E402
import warnings  # noqa: E402

from rths import benchmark as bm  # noqa: E402
from rths import characterize as ch  # noqa: E402
from rths import robust as rb  # noqa: E402
from rths import stability_mdof as sm  # noqa: E402

CASE1 = SCEN / "benchmark_case1.toml"
SUBSET = (0, 1, 7)                  # nominal + two perturbed (plant 7: the lowest beta2 draw of the first 8)
FULL = os.environ.get("RTHS_BENCH_FULL") == "1"
CONTROLLERS = ("none", "gt_pi", "mff", "ats", "robust")
NON_ADAPTIVE = ("none", "gt_pi", "mff", "robust")
TOL_EQ_DELAY = 0.5e-3               # s, acceptance (ALGORITHMS.md 8.1 table)
TOL_FRF_MAG = 0.05                  # relative, up to 20 Hz
TOL_TF = 1e-10                      # lead-pi stages vs the analytic Tustin of G_T and the PI
TABLE_81 = {1.0: 25.0e-3, 5.0: 22.7e-3, 10.0: 19.0e-3, 20.0: 14.3e-3}
GROUP_81 = {1.0: 24.7e-3, 5.0: 19.0e-3, 10.0: 12.3e-3, 20.0: 8.0e-3}
MFF_GRID = [round(x * 1e-3, 6) for x in np.arange(16.0, 23.01, 1.0)]
SAFE_ENERGY = 13                    # rths_safe_reason RTHS_SAFE_ENERGY (firmware/include/rths/safety.h)


def _sil_ok(J):
    return J["final_state"] == "DONE" and J["fault"] == 0


def case1_data():
    """Everything the rows need: data, reference, characterization, the tuned MFF, the
    robust design (shared with tests/bench/bench_scenario5.py)."""
    raw = tomllib.loads(CASE1.read_text())
    try:
        M, K, C = bm.load_structure(bm.data_dir() / "Case_1.mat")
        gm = bm.load_ground_motion()
    except bm.BenchmarkDataError:
        pytest.skip("RTHS benchmark data not found (set RTHS_BENCHMARK_DIR)")
    dur = (gm[1].size - 1) * gm[0]
    _, xr = bm.reference_response(M, K, C, *gm, duration=dur)
    res = {"M": M, "K": K, "C": C, "gm": gm, "xr": xr, "dur": dur, "plants": bm.perturbed_plants(),
           "raw": raw, "desc": testdesc.parse(copy.deepcopy(raw), CASE1)}
    # characterize: the log sweep, open loop, compensator off, on the emulated nominal plant
    x = ch.excitation("sweep", ch.TABLE_FS, 120.0, 0.002, f0=0.2, f1=40.0)
    x = np.concatenate([x, np.zeros(int(2 * ch.TABLE_FS))])
    out, _ = ch.run_sil(ch.driver_raw(raw, x, tick_hz=bm.FS), CASE1)
    c, y = ch.io_pairs(out)
    F = ch.frf(c, y, bm.FS, method="fft")
    res["frf"], res["sweep"] = F, ch.summary(F, c, y)
    res["fit"] = ch.fit_tf(F, 0, 3, fmin=0.2, fmax=40.0)
    res["ats_init"] = ch.inverse_taylor(res["fit"])
    res["f1"] = ch.first_mode_hz(res["desc"])
    res["tau_meas"] = float(F.equivalent_delay(res["f1"]))
    # the MFF (integrator states) tuned by J2 over its grid, closed loop (seed 001 Tables 2-3)
    res["mff_tuning"] = ch.tune_grid(plant_raw(res, 0, "none"),
                                     lambda v: ({"kind": "states", "delay": f"{v * 1e3:.6f} ms"}, None),
                                     MFF_GRID, source=CASE1)
    res["tau_mff"] = res["mff_tuning"]["best"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)   # python-control's connect() inside mixsyn
        res["robust"] = rb.design(res["fit"], [p.freq for p in res["plants"]], bm.DT, w1_hz=1.0, f_ff=30.0)
    res["robust_toml"] = rb.toml_fragment(res["robust"].stages, note="rths.robust.design (scenario 5)")
    return res


@pytest.fixture(scope="module")
def case1():
    return case1_data()


def plant_raw(res, i, name):
    """benchmark_case1.toml with plant i emulated and controller `name`."""
    raw = copy.deepcopy(res["raw"])
    ea, sp = res["plants"][i].emulator_keys()
    e = raw["emulator"]["actuator"][0]
    e.update(ea)
    e["specimen"] = sp
    a = raw["actuator"][0]
    for k in ("lti", "ats"):
        a.pop(k, None)
    if name == "none":
        a["compensator"] = {"kind": "none"}
    elif name == "gt_pi":
        a["compensator"] = {"kind": "lti"}
        a["lti"] = bm.sample_controller_lti()
    elif name == "mff":
        a["compensator"] = {"kind": "states", "delay": f"{res['tau_mff'] * 1e3:.6f} ms"}
    elif name == "ats":
        a0, a1, a2 = res["ats_init"]
        a["compensator"] = {"kind": "ats"}
        a["ats"] = {"expected_delay": f"{a1 * 1e3:.6f} ms", "a0_initial": a0, "a2_initial": a2}
    elif name == "robust":           # the design's TOML fragment, as a user pastes it
        a.update(tomllib.loads("[[actuator]]\n" + res["robust_toml"])["actuator"][0])
    else:
        raise ValueError(name)
    return raw


def plant_desc(res, i, name):
    return testdesc.parse(plant_raw(res, i, name), CASE1)


def sil_row(res, i, name):
    d = plant_desc(res, i, name)
    J = bm.evaluate(sil.run_test(d), res["xr"])
    v = sm.check_desc(d, margins=False)
    J["verdict"], J["rho"] = v["stable"], v["rho"]
    return J


def all_rows(res, plants):
    return {(name, i): sil_row(res, i, name) for i in plants for name in CONTROLLERS}


@pytest.fixture(scope="module")
def rows(case1):
    return all_rows(case1, range(len(case1["plants"])) if FULL else SUBSET)


def test_case1_file_is_the_benchmark_partition(case1):
    from scipy.linalg import eigh
    w2 = eigh(case1["K"], case1["M"], eigvals_only=True)
    f = np.sqrt(w2) / (2 * np.pi)
    assert np.allclose(f, [3.612, 15.997, 38.086], atol=1e-3)          # data README
    Mn, Kn, Cn = bm.partition(case1["M"], case1["K"], case1["C"])
    d = case1["desc"]                                                    # the TOML file
    assert np.array_equal(d.M, Mn) and np.array_equal(d.K, Kn) and np.array_equal(d.damping["C"], Cn)
    assert np.allclose(d.M @ d.iota, case1["M"] @ np.ones(3), rtol=1e-15)   # -M_N iota ag = -M 1 ag
    assert Mn[0, 0] == case1["M"][0, 0] - 29.13 and Kn[0, 0] == case1["K"][0, 0] - 1190e3
    assert abs(bm.CE - 2 * 0.0097 * math.sqrt(1190e3 * 29.13)) < 1e-12
    assert abs(d.ground["dt"] - 0.02) < 1e-12 and d.ground["scale"] == 0.4
    assert abs(np.max(np.abs(d.ground["accel"])) / 9.80665 - 0.3196) < 2e-4
    assert abs(bm.DISP_NOISE - 1.6e-5) < 0.01e-5 and abs(bm.FORCE_NOISE - 2.18) < 0.01


def test_perturbed_plants_are_seeded_and_drawn_from_the_benchmark_distributions():
    a, b = bm.perturbed_plants(), bm.perturbed_plants()
    assert a == b and len(a) == 21 and a[0] == bm.Plant()
    rng = np.random.default_rng(bm.PLANT_SEED)
    z = rng.standard_normal(4)
    assert a[1].beta1 == 425.0 + 3.3 * z[0] and a[1].beta2 == 9.9976e4 + 3.3e3 * z[1]
    assert a[1].a3 == 3.3 + 1.3 * z[2] and a[1].k_e == 1190e3 + 50e3 * z[3]
    many = bm.perturbed_plants(2000, seed=7)[1:]
    assert abs(np.mean([p.k_e for p in many]) - 1190e3) < 4 * 50e3 / math.sqrt(2000)
    assert abs(np.std([p.beta2 for p in many]) / 3.3e3 - 1) < 0.05


def test_characterize_measures_the_benchmark_delays(case1):
    s, p = case1["sweep"], bm.Plant()
    for f, tau, gd, mag in zip(s["f_hz"], s["equivalent_delay_s"], s["group_delay_s"], s["magnitude"]):
        assert abs(tau - TABLE_81[f]) < TOL_EQ_DELAY, (f, tau)
        assert abs(mag / abs(p.freq(f)) - 1) < TOL_FRF_MAG, (f, mag)
    F = case1["frf"]
    band = (F.f >= 0.5) & (F.f <= 20.0)
    assert np.max(np.abs(np.abs(F.H[band]) / np.abs(p.freq(F.f[band])) - 1)) < TOL_FRF_MAG
    # the fitted 3rd-order model: within 5 % of the plant up to 20 Hz
    Gf = ch.tf_freq(case1["fit"], F.f[band])
    assert np.max(np.abs(np.abs(Gf) / np.abs(p.freq(F.f[band])) - 1)) < TOL_FRF_MAG


def test_tuned_mff_minimises_j2_on_its_grid(case1):
    t = case1["mff_tuning"]
    j = np.asarray(t["J2"])
    assert t["J2"][t["best_index"]] == np.min(j) and np.isfinite(np.min(j))
    assert t["best"] == case1["tau_mff"]
    # its offset from the measured delay (the equivalent delay at the first mode, where the
    # response is) is reported; MFF's second-order term destabilizes the loop at high
    # frequency before the delay is fully compensated: the tuned tau is below it
    offset = case1["tau_mff"] - case1["tau_meas"]
    assert 3.0 < case1["f1"] < 4.0
    assert offset < 0, offset


def test_lead_pi_design_is_the_benchmark_sample_controller(case1):
    """design = "lead-pi" with the released numbers gives the firmware the two stages of
    docs/control.md 11: G_T(z) = (n0 z + n1)/(z + d1) and Kp + Ki dt/2 (z+1)/(z-1) on
    [G_T output, measured], between 18-bit +-3.8 m converters."""
    d = plant_desc(case1, 0, "gt_pi")
    (A0, B0, C0, D0, s0), (A1, B1, C1, D1, s1) = d.actuators[0]["lti_stages"]
    assert s0 == (0,) and s1 == (2, 1)
    K = 2.0 * bm.FS
    b1, b0, a0 = bm.GT_NUM[0], bm.GT_NUM[1], bm.GT_DEN[1]
    n0, n1, d1 = (b1 * K + b0) / (K + a0), (b0 - b1 * K) / (K + a0), (a0 - K) / (K + a0)
    assert abs(n0 - 25.3533627184) < 1e-9 and abs(d1 - 0.0225741779248) < 1e-12   # control.md 11
    for z in (np.exp(2j * np.pi * f * bm.DT) for f in (0.5, 3.6, 16.0, 200.0, 1900.0)):
        g = (C0 @ np.linalg.solve(z * np.eye(1) - A0, B0) + D0)[0, 0]
        assert abs(g - (n0 * z + n1) / (z + d1)) < TOL_TF * abs(g)
        h = (C1 @ np.linalg.solve(z * np.eye(1) - A1, B1) + D1)[0]
        pi = bm.PI_KP + bm.PI_KI * bm.DT / 2 * (z + 1) / (z - 1)
        assert abs(h[0] - pi) < TOL_TF * abs(pi) and abs(h[1] + pi) < TOL_TF * abs(pi)
    st = [r for r in d.cfg["lti_stage"]]
    assert all(r["adc_on"] == r["dac_on"] == 1.0 and r["adc_q"] == 2.0 ** -18 and r["dac_hi"] == 3.8 for r in st)


def test_check_verdict_agrees_with_sil_for_the_non_adaptive_controllers(rows):
    for (name, i), J in rows.items():
        if name in NON_ADAPTIVE:
            assert J["verdict"] == _sil_ok(J), (name, i, J)


def test_no_compensation_is_unstable_and_the_indicator_holds_it_first(rows):
    """The README: unstable without compensation.  The online indicator of the file holds
    each of these runs with its own reason, before any displacement limit (without it
    the nominal run reaches the 0.1 m stroke at 15.1 s, docs/scenarios.md)."""
    for (name, i), J in rows.items():
        if name == "none":
            assert not J["verdict"] and not _sil_ok(J), (i, J)
            assert J["fault"] == SAFE_ENERGY, (i, J)


def test_ats_runs_and_its_frozen_verdict_is_reported(rows):
    for (name, i), J in rows.items():
        if name == "ats":
            assert _sil_ok(J), (i, J)
            assert J["J2"] < 5.0
            assert J["verdict"] in (True, False)


def test_robust_is_stable_on_every_plant_and_beats_mff_worst_case_j2(rows):
    plants = sorted({i for (_, i) in rows})
    for i in plants:
        assert _sil_ok(rows[("robust", i)]) and rows[("robust", i)]["verdict"], (i, rows[("robust", i)])
    worst_robust = max(rows[("robust", i)]["J2"] for i in plants)
    worst_mff = max(rows[("mff", i)]["J2"] for i in plants)
    assert worst_robust < worst_mff, (worst_robust, worst_mff)


def test_stable_runs_never_trip_the_indicator(rows):
    for (name, i), J in rows.items():
        if J["verdict"] or name == "ats":
            assert J["fault"] != SAFE_ENERGY, (name, i, J)


def test_lti_controllers_checked_stable_on_all_21_plants(case1):
    """`rths check` of the test file (the LTI stages exactly as sent) with each of the 21
    plants: stable (the SIL of every plant runs in make bench)."""
    for name in ("gt_pi", "robust"):
        for i in range(len(case1["plants"])):
            assert sm.check_desc(plant_desc(case1, i, name), margins=False)["stable"], (name, i)
