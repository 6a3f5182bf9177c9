"""FE frames side by side with OpenSees (openseespy): the same model (tests/fe/frames.py),
the same record (Imperial Valley 1940, El Centro #9, 180), KRAlphaExplicit at the same
rho_inf and dt, with the settings of TOOLCHAIN.md "OpenSees as a reference"
(tests/fe/opensees_fe.py).  Ours runs the displacement-weighted one-solve KR-alpha
(OpenSees' form) through the FE model and rths_exec_fe (tests/fe/fe_capi.c).

Issue 14 acceptance: an elastic multi-story multi-bay frame to <= 1e-10; Steel01
zeroLength hinges, Steel02 fiber dispBeamColumns, forceBeamColumns, PDelta and
Corotational columns, Concrete01 and Hysteretic sections to <= 1e-6 -- displacements,
base shear, one hinge / section history, each relative to the peak of its history.
Elements are committed at u_alpha (OpenSees' default) unless the case says -updateElemDisp.
Large frames: tests/bench/bench_fe_opensees.py (make bench).
"""
import numpy as np
import pytest

import fe_model_ctypes as fm
import frames
import opensees_fe as osf

pytestmark = [
    pytest.mark.skipif(not fm.available(), reason="build/lib/librthsfemodel.so not built (make build)"),
    pytest.mark.skipif(osf.ops is None, reason="openseespy not installed"),
]

TOL_ELASTIC = 1e-10  # issue 14: elastic frame
TOL_NONLINEAR = 1e-6  # issue 14: nonlinear elements and sections
STEPS = 800
DT = 0.01
RHO = 0.8

# yield quantities of tests/fe/frames.py, to prove that the nonlinear cases yield
MY_HINGE = 0.6 * frames.FY * frames.BEAM["Iz"] / 0.2
KAPPA_Y = frames.FY / frames.E_S / 0.2

CASES = {
    # name: (frame kwargs, commit, tolerance, what must yield)
    "elastic_4x3": (dict(stories=4, bays=3), "alpha", TOL_ELASTIC, None),
    "steel01_hinges": (dict(stories=3, bays=2, hinges="Steel01", gm_scale=1.5), "alpha",
                       TOL_NONLINEAR, "hinge"),
    "steel01_hinges_update": (dict(stories=3, bays=2, hinges="Steel01", gm_scale=1.5), "end",
                              TOL_NONLINEAR, "hinge"),
    "steel02_disp_fiber": (dict(stories=2, bays=2, col="disp", gm_scale=1.5), "alpha",
                           TOL_NONLINEAR, "section"),
    "force_beam": (dict(stories=2, bays=1, col="force", gm_scale=1.5), "alpha", TOL_NONLINEAR,
                   "section"),
    "pdelta_columns": (dict(stories=3, bays=2, col_transf="PDelta", gravity=4e5), "alpha",
                       TOL_NONLINEAR, None),
    "corotational_columns": (dict(stories=3, bays=2, col_transf="Corotational", gravity=4e5),
                             "alpha", TOL_NONLINEAR, None),
    "corot_disp_fiber_update": (dict(stories=2, bays=1, col="disp", col_transf="Corotational",
                                     gravity=4e5, gm_scale=1.5), "end", TOL_NONLINEAR, "section"),
    "concrete01_section": (dict(stories=2, bays=1, col="disp", section="rc", gm_scale=1.5),
                           "alpha", TOL_NONLINEAR, "section"),
    "hysteretic_section": (dict(stories=2, bays=1, col="disp", section="hysteretic", gm_scale=1.5),
                           "alpha", TOL_NONLINEAR, "section"),
    "hysteretic_hinges": (dict(stories=3, bays=2, hinges="Hysteretic", gm_scale=1.5), "alpha",
                          TOL_NONLINEAR, "hinge"),
    # rigid floors (each floor's ux tied to its first node: equalDOF 1 in OpenSees); with
    # beam-end hinge nodes the constraints would chain, which OpenSees' Transformation
    # handler cannot do (ours resolves chains: tests/firmware/test_fe_model.c)
    "rigid_floors_fiber": (dict(stories=2, bays=2, col="disp", rigid_floor=True, gm_scale=1.5),
                           "alpha", TOL_NONLINEAR, "section"),
}


def rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


@pytest.mark.parametrize("name", list(CASES))
def test_frame_matches_opensees(name):
    kw, commit, tol, yields = CASES[name]
    fe = frames.frame(gm_steps=STEPS + 2, **kw)
    m = fm.FeModel(fe)
    info = m.prepare(kind="KR", dt=DT, rho=RHO, weighting="displacement", commit=commit)
    ours = m.run(STEPS)["rec"]
    ref, _ = osf.run(fe, STEPS, DT, RHO, update_elem_disp=(commit == "end"), accel0=m.accel0())
    names = m.rec_names
    errs = {n: rel(ours[:, k], ref[:, k]) for k, n in enumerate(names) if not n.startswith("base_rx")}
    errs["base_shear"] = rel(frames.base_shear(ours, names), frames.base_shear(ref, names))
    print(f"{name}: {info['n_eq']} equations, {info['n_looped']} looped elements; "
          + ", ".join(f"{k} {v:.2e}" for k, v in errs.items()))
    for k, v in errs.items():
        assert v <= tol, f"{name}: {k} differs by {v:.3e} of its peak (tolerance {tol:g})"
    if yields == "hinge":
        assert np.abs(ref[:, names.index("hinge_m")]).max() > MY_HINGE
    elif yields == "section":
        assert np.abs(ref[:, names.index("sec_kappa")]).max() > KAPPA_Y


def test_integrator_really_switched():
    """A bad integrator() only warns and runs Newmark (TOOLCHAIN.md): KRAlphaExplicit at
    rho 0.5 must differ from rho 1.0 on the same frame (and ours follows each)."""
    fe = frames.frame(stories=2, bays=1, gm_steps=302)
    out = {}
    for rho in (0.5, 1.0):
        m = fm.FeModel(fe)
        m.prepare(kind="KR", dt=0.02, rho=rho, weighting="displacement")
        ours = m.run(300)["rec"][:, 0]
        ref, _ = osf.run(fe, 300, 0.02, rho, accel0=m.accel0())
        assert rel(ours, ref[:, 0]) <= TOL_ELASTIC
        out[rho] = ref[:, 0]
    assert rel(out[0.5], out[1.0]) > 1e-4
