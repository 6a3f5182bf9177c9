"""The MDOF whole-loop stability model (rths.stability_mdof) against the SDOF special case
(rths.stability.Loop, itself proven bit-close to the SIL in scenario 1) and theory."""
import math

import numpy as np
import pytest

from rths import benchmark as bm
from rths import stability as st
from rths import stability_mdof as sm

TOL_SDOF = 1e-6       # brief: the SDOF path agrees with the MDOF one to 1e-6
DT = 1 / 1024


def _cases():
    for sch in (st.cr(), st.kr_alpha(1.0), st.kr_alpha(0.5), st.mkr_alpha(0.7), st.newmark_explicit()):
        for T in (0.25, 1.0):
            for kf, cf in ((1.0, 0.0), (0.5, 0.5), (0.0, 0.0)):
                for act, d in (("delay", 0.0), ("delay", 2e-3), ("delay", 5.3e-3), ("lag", 3e-3)):
                    if act == "lag" and cf > 0:
                        continue
                    for comp in ("none", "ff", "mff", "lagrange2"):
                        yield sch, T, kf, cf, act, d, comp


def test_sdof_special_case_agrees_with_the_sdof_loop():
    worst = 0.0
    n = 0
    for sch, T, kf, cf, act, d, comp in _cases():
        m, c, k = st.sdof_from_period(T, 0.02)
        L = st.Loop(sch, m, c, k, DT, k_exp=kf * k, c_exp=cf * c, delay=d, actuator=act,
                    compensator=comp, comp_delay=d, k_est=1.1 * k, c_est=0.9 * c)
        worst = max(worst, abs(st.spectral_radius(L) - sm.spectral_radius(sm.from_sdof(L))))
        n += 1
    assert n > 300
    assert worst < TOL_SDOF, worst          # measured ~5e-15


@pytest.mark.parametrize("T", [0.5, 1.0])
def test_critical_delay_equals_the_sdof_one(T):
    m, c, k = st.sdof_from_period(T, 0.02)
    L = st.Loop(st.cr(), m, c, k, 1e-3, k_exp=k)
    tc_sdof = st.critical_delay(L, tau_max=0.05)
    tc = sm.critical_delay(sm.from_sdof(L), tau_max=0.05)
    assert abs(tc - tc_sdof) < 1e-6
    assert abs(tc - 2 * 0.02 / (2 * math.pi / T)) < 0.05 * tc     # 2 zeta / wn (scenario 1)


def test_simulation_is_the_sdof_simulation():
    m, c, k = st.sdof_from_period(0.5, 0.02)
    L = st.Loop(st.kr_alpha(0.5), m, c, k, DT, k_exp=k, delay=2e-3)
    F = np.sin(2 * np.pi * 1.3 * np.arange(2000) * DT)
    a = st.simulate_matrix(L, F)
    b = sm.simulate(sm.from_sdof(L), F[:, None])
    assert np.max(np.abs(a["u"] - b["u"][:, 0])) < 1e-12 * np.max(np.abs(a["u"]))


def test_benchmark_plant_zoh_is_the_closed_form():
    """The emulator's state model (Plant.ss, ZOH) has the closed-form response of
    ALGORITHMS.md 8.1 (to the half-tick ZOH phase)."""
    p = bm.Plant()
    A, B, Cx, Cf = p.ss()
    P = sm.SSPlant.from_continuous(A, B, Cx, Cf, bm.DT)
    for f, mag, tau in ((1, 0.999, 25.0e-3), (5, 0.851, 22.7e-3), (10, 0.633, 19.0e-3), (20, 0.406, 14.3e-3)):
        z = np.exp(2j * np.pi * f * bm.DT)
        H = z * (Cx @ np.linalg.solve(z * np.eye(5) - P.Phi, P.Gam))     # c_j -> x(t_{j+1})
        w = 2 * np.pi * f
        assert abs(abs(H) - abs(p.freq(f))) < 1e-4
        assert abs(-np.angle(H) / w + bm.DT / 2 - tau) < 0.06e-3          # table rounding
        assert abs(abs(H) - mag) < 1e-3
    num, den = p.tf()
    assert abs(num[0] / den[-1] - 1.0075) < 1e-4                         # DC gain (8.1)


def test_ats_frozen_at_the_inverse_taylor_makes_the_benchmark_stable_and_none_unstable():
    raw = bm.scenario_raw(duration=5.0)
    d = bm.scenario_desc(raw)
    assert not sm.check_desc(d, margins=False)["stable"]        # README: unstable without compensation
    a = bm.Plant().inverse_taylor()
    ok = sm.check_desc(d, comps={0: sm.Comp("ats", a=a)}, margins=False)
    assert ok["stable"]
