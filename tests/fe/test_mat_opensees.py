"""Every uniaxial material of firmware/src/model/mat against OpenSees (openseespy), point by
point on strain histories that visit every branch: elastic, yield, hardening, unloading,
reloading, reversal inside a loop, isotropic shift, pinching, damage, crushing, tension
cut-off.  Tolerance: max |stress difference| <= TOL_MAT x max |stress| of the history
(issue 14), same for the tangent against max |tangent|.

SAWS (CUREE) and Maxwell are measured and reported, with their own documented tolerances
(docs/model.md 1.5, docs/fe.md): SAWS differs from the OpenSees port by design (delta_int2
found to machine precision, not to 1e-6 N), Maxwell has no OpenSees twin.
"""
import math

import numpy as np
import pytest

import fe_ctypes as fe
import opensees_ref as osr

TOL_MAT = 1e-10

pytestmark = [
    pytest.mark.skipif(not fe.available(), reason="build/lib/librthsfe.so not built (make build)"),
    pytest.mark.skipif(osr.ops is None, reason="openseespy not installed"),
]

H = fe.history

# (OpenSees name, firmware type, parameters in OpenSees order, strain history, rates or None)
E_STEEL, FY = 200e9, 345e6
EPSY = FY / E_STEEL
cyc = [2 * EPSY, -3 * EPSY, 5 * EPSY, 1 * EPSY, 3 * EPSY, -8 * EPSY, -6 * EPSY, -9 * EPSY,
       12 * EPSY, 4 * EPSY, 6 * EPSY, -15 * EPSY, 0.0]

CASES = {
    "Elastic": ("Elastic", fe.ELASTIC, [2.1e11, 3.0e7], H([1e-3, -2e-3, 5e-4], 20),
                "rates"),
    "ElasticPP": ("ElasticPP", fe.ELASTIC_PP, [2e11, 0.002, -0.0015, 1e-4],
                  H([0.001, 0.004, 0.001, -0.003, -0.006, 0.0, 0.005, 0.0042, 0.007, -0.01], 20),
                  None),
    "Steel01": ("Steel01", fe.STEEL01, [FY, E_STEEL, 0.02, 0.0, 1.0, 0.0, 1.0], H(cyc), None),
    "Steel01_iso": ("Steel01", fe.STEEL01, [FY, E_STEEL, 0.02, 0.04, 2.0, 0.03, 1.5], H(cyc), None),
    "Steel02": ("Steel02", fe.STEEL02,
                [FY, E_STEEL, 0.01, 18.0, 0.925, 0.15, 0.0, 1.0, 0.0, 1.0, 0.0], H(cyc), None),
    "Steel02_iso_sigInit": ("Steel02", fe.STEEL02,
                            [FY, E_STEEL, 0.015, 20.0, 0.925, 0.15, 0.05, 1.2, 0.04, 1.1, 60e6],
                            H(cyc), None),
    "Concrete01": ("Concrete01", fe.CONCRETE01, [-30e6, -0.002, -6e6, -0.006],
                   H([-0.001, -0.0005, -0.0018, 0.0005, -0.0025, -0.0015, -0.0045, -0.003,
                      -0.008, 0.001, -0.0009, -0.009], 25), None),
    "Concrete01_pos": ("Concrete01", fe.CONCRETE01, [30e6, 0.0025, 5e6, 0.005],
                       H([-0.003, 0.0, -0.0015, -0.006, -0.0052, -0.007], 25), None),
    "Hysteretic3": ("Hysteretic", fe.HYSTERETIC,
                    [100.0, 0.01, 150.0, 0.04, 120.0, 0.10, -90.0, -0.012, -140.0, -0.05,
                     -100.0, -0.11, 0.6, 0.3, 0.02, 0.01, 0.3],
                    H([0.005, 0.02, -0.005, -0.03, 0.01, 0.06, 0.0, -0.07, -0.02, 0.09, 0.05,
                       0.13, -0.13, 0.0], 25), None),
    "Hysteretic3_soft": ("Hysteretic", fe.HYSTERETIC,
                         [100.0, 0.01, 80.0, 0.03, 10.0, 0.08, -100.0, -0.01, -80.0, -0.03,
                          -10.0, -0.08, 0.8, 0.2, 0.0, 0.05, 0.0],
                         H([0.02, -0.015, 0.05, -0.05, 0.09, -0.1, 0.0, 0.12, -0.12], 25), None),
    "Hysteretic2": ("Hysteretic", fe.HYSTERETIC2,
                    [10.0, 0.01, 12.0, 0.05, -10.0, -0.01, -12.0, -0.05, 0.8, 0.2, 0.01, 0.02,
                     0.1],
                    H([0.005, 0.02, -0.02, 0.04, -0.06, 0.08, 0.01, -0.1, 0.0], 25), None),
    "BoucWen": ("BoucWen", fe.BOUCWEN,
                [0.05, 1e6, 2.0, 0.5e4, 0.5e4, 1.0, 0.0, 0.0, 0.0, 1e-14, 50],
                H([0.004, -0.006, 0.01, 0.002, 0.008, -0.012, 0.0], 40), None),
    "BoucWen_degrading": ("BoucWen", fe.BOUCWEN,
                          [0.1, 2e6, 1.5, 3e3, 5e3, 1.0, 0.02, 0.01, 0.01, 1e-14, 50],
                          H([0.005, -0.008, 0.012, -0.012, 0.006, 0.0], 40), None),
    "Viscous": ("Viscous", fe.VISCOUS, [5e4, 0.35, 1e-11], H([0.01, -0.02, 0.0], 20), "rates"),
    "Viscous_linear": ("Viscous", fe.VISCOUS, [5e4, 1.0, 1e-11], H([0.01, -0.02, 0.0], 20),
                       "rates"),
}


def _rates(strains):
    # a smooth, sign-changing rate history independent of the strains
    k = np.arange(len(strains))
    return 0.3 * np.sin(0.21 * k) + 0.05 * np.cos(0.05 * k) - 0.01


@pytest.mark.parametrize("case", sorted(CASES))
def test_material_matches_opensees(case, record_property):
    name, mtype, params, strains, rates = CASES[case]
    r = _rates(strains) if rates == "rates" else None
    s_ref, k_ref = osr.mat_run(name, params, strains, r)
    s, k = fe.mat_run(mtype, params, strains, r)
    ds = np.max(np.abs(s - s_ref)) / np.max(np.abs(s_ref))
    dk = np.max(np.abs(k - k_ref)) / max(np.max(np.abs(k_ref)), 1e-300)
    record_property("rel_stress", ds)
    record_property("rel_tangent", dk)
    print(f"{case}: stress rel {ds:.2e}, tangent rel {dk:.2e}")
    assert ds <= TOL_MAT, f"{case}: stress differs by {ds:.3e} of max |stress|"
    assert dk <= TOL_MAT, f"{case}: tangent differs by {dk:.3e} of max |tangent|"


# SAWS: the forces follow the OpenSees port to round-off; the tangent on the envelope
# (path 2) is the envelope's own slope here, the port evaluates it with overwritten
# factors (docs/model.md 1.5): measured 4e-3 of max |tangent| on these histories.
TOL_SAWS_TANGENT = 1e-2
SAWS_P = [22241.1, 2579.97, 0.096774, 1544600.0, 0.067, -0.132, 1.164, 0.012, 0.75, 1.10]
SAWS_HIST = {
    "cycles": H([0.01, -0.01, 0.03, -0.03, 0.06, -0.06, 0.02, -0.02, 0.09, -0.09, 0.0], 40),
    "inner_loops": H([0.005, -0.005, 0.012, -0.004, 0.02, -0.025, 0.04, 0.0, 0.07, -0.07, 0.11,
                      -0.1], 40),
}


@pytest.mark.parametrize("hist", sorted(SAWS_HIST))
def test_saws_matches_opensees(hist, record_property):
    strains = SAWS_HIST[hist]
    s_ref, k_ref = osr.mat_run("SAWS", SAWS_P, strains)
    s, k = fe.mat_run(fe.SAWS, SAWS_P, strains)
    ds = np.max(np.abs(s - s_ref)) / np.max(np.abs(s_ref))
    dk = np.max(np.abs(k - k_ref)) / np.max(np.abs(k_ref))
    record_property("rel_stress", ds)
    record_property("rel_tangent", dk)
    print(f"SAWS {hist}: stress rel {ds:.2e}, tangent rel {dk:.2e}")
    assert ds <= TOL_MAT
    assert dk <= TOL_SAWS_TANGENT


def test_branches_are_visited():
    """The histories above reach the branches they are meant to test (so a match is not
    a match on the elastic line only)."""
    s, k = fe.mat_run(fe.STEEL02, CASES["Steel02"][2], CASES["Steel02"][3])
    assert s.max() > FY and s.min() < -FY  # yield both ways, hardening beyond Fy
    s, k = fe.mat_run(fe.CONCRETE01, CASES["Concrete01"][2], CASES["Concrete01"][3])
    assert np.isclose(s.min(), -30e6, rtol=1e-3) or s.min() <= -29.9e6   # peak reached
    assert np.any(np.isclose(s, -6e6, rtol=1e-12)) and np.any(k == 0.0)  # crushed, tension
    s, k = fe.mat_run(fe.HYSTERETIC, CASES["Hysteretic3"][2], CASES["Hysteretic3"][3])
    # backbone slopes (6), degraded unloading slopes and pinched reloading slopes: many
    # distinct tangents, and both pinching levels reached (|stress| below pinchY * max)
    assert len(np.unique(np.round(k, 6))) >= 12
    assert np.any((np.abs(s) < 0.3 * np.abs(s).max()) & (np.abs(k) < 0.5 * np.abs(k).max()))
    s, k = fe.mat_run(fe.ELASTIC_PP, CASES["ElasticPP"][2], CASES["ElasticPP"][3])
    assert np.any(k == 0.0) and s.max() == pytest.approx(2e11 * 0.002)
