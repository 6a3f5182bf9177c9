"""Scenario 1 (seed 002): SDOF with a delayed actuator, RMS error vs delay, in lockstep SIL.

The structure of hil/scenarios/seed002_sdof_delay.toml: m = 1 kg, zeta = 2 %, the whole
spring k = (2 pi / Tn)^2 m is the emulated specimen behind a pure delay tau (emulator
delay_lag, order 0), numerical damping c = 2 zeta wn m, integration every tick at 1 kHz
(dt = 1 ms: every delay of the table is a whole number of steps), El Centro (RSN6 180,
PGA scaled to 0.1 g), the first 20 s.  Grid: Tn in {0.25, 0.5, 1, 2, 3} s x tau in
{0, 2, 5, 10} ms x {CR, KR-alpha rho_inf = 0.5}.

What is asserted (docs/scenarios.md "Scenario 1" has the measured tables):
- the SIL response equals the host's discrete loop (rths.stability.Loop, simulated with
  the same ground-acceleration samples) to rounding: both implement the same
  integrator + delay line (the emulator's FIFO interpolates fractional delays as the host
  does), so TOL_HOST is a rounding tolerance;
- RMS error against the exact SDOF response grows with the delay for every Tn;
- at zero delay the error is the integrator's own, bounded by the phase/amplitude error
  its period elongation and algorithmic damping accumulate over the record;
- runs the host's poles call unstable diverge in SIL and stable ones do not: the free
  vibration (seed002_free_vibration.toml) grows/decays at the rate ln(max|z|)/dt of the
  host's poles, and every run that tripped the safety filter (HOLD) is a host-unstable
  case, every host-stable case finishes DONE.
"""
import copy
import math
import tomllib

import numpy as np
import pytest
from conftest import ROOT

from rths import sil, stability as S, testdesc
from rths.groundmotion import find_ground_motion_dir
from rths.indices import rms

SCEN = ROOT / "hil" / "scenarios"
DT = 1e-3
PERIODS = [0.25, 0.5, 1.0, 2.0, 3.0]
DELAYS = [0.0, 0.002, 0.005, 0.010]
SCHEMES = {"cr": (1.0, S.cr()), "kr-alpha": (0.5, S.kr_alpha(0.5))}
WINDOW = 20.0        # s of the record: the strong motion and ~10 s after it
TOL_HOST = 1e-10     # SIL vs host discrete loop, relative to the peak (rounding only)
TOL_RATE = 2e-3      # free-vibration growth rate vs ln(max|z|)/dt, relative (peaks on 1 ms samples)
ZERO_DELAY_MAX = 0.5  # %, integrator's own error at tau = 0 (1 ms step, Tn >= 0.25 s)


def _base(name):
    p = SCEN / name
    return p, tomllib.loads(p.read_text())


def _sdof(raw, T, tau, kind, rho):
    m, c, k = S.sdof_from_period(T)
    raw = copy.deepcopy(raw)
    raw["structure"]["damping"]["matrix"] = [[c]]
    raw["actuator"][0]["k_est"] = f"{k!r} N/m"
    ea = raw["emulator"]["actuator"][0]
    ea["specimen"]["k"] = f"{k!r} N/m"
    ea["delay"] = f"{tau * 1e3} ms"
    raw["integrator"] = {"kind": kind, "rho_inf": rho}
    return raw


@pytest.fixture(scope="module")
def grid():
    gm = find_ground_motion_dir(ROOT)
    if gm is None or not (gm / "RSN6_IMPVALL.I_I-ELC180.AT2").exists():
        pytest.skip("PEER ground motions not found (set RTHS_GM_DIR)")
    p, raw = _base("seed002_sdof_delay.toml")
    raw["ground_motion"]["file"] = str(gm / "RSN6_IMPVALL.I_I-ELC180.AT2")
    raw["test"]["duration"] = f"{WINDOW} s"
    res = {}
    for kind, (rho, scheme) in SCHEMES.items():
        shape = (len(PERIODS), len(DELAYS))
        r = {"rms_exact": np.full(shape, np.nan), "rms_xm_xc": np.full(shape, np.nan),
             "host_dev": np.full(shape, np.nan), "margin": np.zeros(shape),
             "final": np.empty(shape, dtype=object), "tau_cr": np.zeros(len(PERIODS))}
        for i, T in enumerate(PERIODS):
            m, c, k = S.sdof_from_period(T)
            r["tau_cr"][i] = S.critical_delay(S.Loop(scheme, m, c, k, DT, k_exp=k))
            for j, tau in enumerate(DELAYS):
                out = sil.run_test(testdesc.parse(_sdof(raw, T, tau, kind, rho), p))
                run = out["state"] == 3
                u = out["mon0"][run]                 # u_j committed, j = 0, 1, ...
                F = -m * out["ag"][run]              # the load of step j (same samples)
                L = S.Loop(scheme, m, c, k, DT, k_exp=k, delay=tau)
                r["margin"][i, j] = S.margin(L)
                r["final"][i, j] = out["final_state"]
                h = S.simulate_matrix(L, F)["u"]
                r["host_dev"][i, j] = np.max(np.abs(h - u)) / np.max(np.abs(u))
                if out["final_state"] == "DONE":
                    ex = S.exact_sdof(m, c, k, np.arange(u.size) * DT, F)
                    r["rms_exact"][i, j] = rms(ex, u)
                    # seed 002 eq. 8 between the command sent at tick j and the
                    # displacement measured at tick j + 1 (x in m)
                    xc, xm = out["act0.cmd"][run][:-1], out["act0.disp"][run][1:]
                    r["rms_xm_xc"][i, j] = 100.0 * math.sqrt(np.mean((xm - xc) ** 2))
        res[kind] = r
        print(S.format_table(PERIODS, DELAYS, r["rms_exact"], fmt="{:8.3g}",
                             title=f"{kind}: RMS error vs exact, % (* host-unstable)",
                             margin=r["margin"]))
        print(S.format_table(PERIODS, DELAYS, r["rms_xm_xc"], fmt="{:8.3g}",
                             title=f"{kind}: seed 002 eq. 8, 100 rms(x_m - x_c), x in m", margin=r["margin"]))
        print("critical delays (ms):", np.round(1e3 * r["tau_cr"], 3))
    return res


@pytest.mark.parametrize("kind", list(SCHEMES))
def test_sil_equals_host_discrete_loop(grid, kind):
    assert np.all(grid[kind]["host_dev"] < TOL_HOST), grid[kind]["host_dev"]


@pytest.mark.parametrize("kind", list(SCHEMES))
def test_error_grows_with_delay(grid, kind):
    e = np.where(np.isnan(grid[kind]["rms_exact"]), np.inf, grid[kind]["rms_exact"])
    for i, T in enumerate(PERIODS):
        row = e[i]
        # strictly up while finite; a tripped (diverged) run counts as infinite error
        assert all(b > a or (np.isinf(a) and np.isinf(b)) for a, b in zip(row, row[1:])), (T, row)
    # and, for a given delay > 0, it falls with the period (seed 002 Figs. 5-6)
    for j in range(1, len(DELAYS)):
        col = e[:, j]
        assert all(b < a or (np.isinf(a) and np.isinf(b)) for a, b in zip(col, col[1:])), col


@pytest.mark.parametrize("kind", list(SCHEMES))
def test_zero_delay_error_is_the_integrators(grid, kind):
    rho, scheme = SCHEMES[kind]
    for i, T in enumerate(PERIODS):
        wn = 2 * math.pi / T
        sp = S.spectral_properties(scheme, wn * DT, 0.02)
        # algorithmic period error relative to the damped period, and added damping
        pe = wn * DT * math.sqrt(1 - 0.02 ** 2) / sp["Omega_bar"] - 1.0
        # rms over the window of the phase + amplitude error of free vibration at wn
        bound = 100.0 * wn * WINDOW * (abs(pe) + abs(sp["damping"])) / math.sqrt(3.0)
        e0 = grid[kind]["rms_exact"][i, 0]
        assert e0 < min(bound, ZERO_DELAY_MAX), (T, e0, bound)
        # the zero-delay loop has no tracking error: x_m is the command of the step before
        assert grid[kind]["rms_xm_xc"][i, 0] < 1e-9


@pytest.mark.parametrize("kind", list(SCHEMES))
def test_hold_only_where_host_says_unstable(grid, kind):
    r = grid[kind]
    unstable = r["margin"] < 0
    for i, T in enumerate(PERIODS):
        for j, tau in enumerate(DELAYS):
            # the analytic critical delay and the sign of the margin agree
            assert (tau > r["tau_cr"][i]) == unstable[i, j], (T, tau, r["tau_cr"][i])
            if r["final"][i, j] == "HOLD":
                assert unstable[i, j], (T, tau)
            if not unstable[i, j]:
                assert r["final"][i, j] == "DONE", (T, tau)
    assert (r["final"] == "HOLD").any()   # the fastest-growing cases do trip the stroke limit


def _growth_rate(t, u):
    """Slope of ln(positive peaks) vs t: the free vibration's exponential rate (1/s)."""
    pk = np.flatnonzero((u[1:-1] > u[:-2]) & (u[1:-1] >= u[2:])) + 1
    pk = pk[u[pk] > 0]
    return np.polyfit(t[pk], np.log(u[pk]), 1)[0]


@pytest.mark.parametrize("kind", list(SCHEMES))
@pytest.mark.parametrize("tau", [0.002, 0.005])
def test_free_vibration_rate_matches_host_poles(kind, tau):
    """Tn = 0.5 s: critical delay 3.18 ms; 2 ms must decay and 5 ms must grow, each at the
    rate of the host's dominant pole, ln(max|z|)/dt."""
    rho, scheme = SCHEMES[kind]
    p, raw = _base("seed002_free_vibration.toml")
    T = 0.5
    m, c, k = S.sdof_from_period(T)
    out = sil.run_test(testdesc.parse(_sdof(raw, T, tau, kind, rho), p))
    assert out["final_state"] == "DONE"
    run = out["state"] == 3
    u = out["mon0"][run]
    t = np.arange(u.size) * DT
    free = t > 1.0                                   # one load cycle of 0.5 s, then free
    sigma = _growth_rate(t[free], u[free])
    L = S.Loop(scheme, m, c, k, DT, k_exp=k, delay=tau)
    sigma_host = math.log(S.spectral_radius(L)) / DT
    assert S.is_stable(L) == (tau < 0.00318)
    assert np.sign(sigma) == np.sign(sigma_host) == (1 if tau > 0.00318 else -1)
    print(f"{kind} tau = {tau * 1e3:g} ms: sigma SIL {sigma:.5f} 1/s, host {sigma_host:.5f} 1/s")
    assert abs(sigma - sigma_host) < TOL_RATE * abs(sigma_host), (sigma, sigma_host)
    # continuous-time check of the same number: sigma ~ -wn (zeta - wn tau / 2)
    wn = 2 * math.pi / T
    assert abs(sigma - (-wn * (0.02 - wn * tau / 2))) < 0.1 * abs(sigma_host)


TOL_RVD = 2e-3  # host rms_vs_delay (own resampling, window one sample longer) vs SIL, relative


def test_host_rms_vs_delay_table_is_the_sil_table(grid):
    """`rths check`'s table (rths.stability.rms_vs_delay, which reads the record itself)
    gives the SIL numbers: same cells, same values where SIL finished, and the cells SIL
    tripped are host-unstable there too."""
    from rths.groundmotion import read_at2
    gm = read_at2(find_ground_motion_dir(ROOT) / "RSN6_IMPVALL.I_I-ELC180.AT2")
    ag = gm.acc * (0.1 * 9.80665 / np.max(np.abs(gm.acc)))      # PGA 0.1 g, as the TOML
    n = int(round(WINDOW / gm.dt)) + 1
    r = S.rms_vs_delay(S.cr(), PERIODS, DELAYS, ag[:n], gm.dt, DT)
    sil_e = grid["cr"]["rms_exact"]
    done = np.isfinite(sil_e)
    rel = np.abs(r["rms_exact"][done] - sil_e[done]) / sil_e[done]
    print("host rms_vs_delay vs SIL, max relative difference:", rel.max())
    assert rel.max() < TOL_RVD
    assert np.all(r["margin"][~done] < 0)
    assert np.allclose(r["margin"], grid["cr"]["margin"], rtol=0, atol=1e-12)
