"""Every frame element of firmware/src/model/fe against OpenSees (openseespy): a one-element
model whose six nodal displacements follow an imposed history (sp constraints, Path
series, static analysis), and the element's global resisting force compared point by
point (eleForce), relative to the history's max |force| (per force component group:
forces and moments separately, so that N m and N are not mixed).

Tolerances (issue 14): TOL_ELASTIC for elasticBeamColumn with Linear / PDelta /
Corotational; TOL_NONLINEAR for the nonlinear ones (zeroLength hinges, fiber
dispBeamColumn, forceBeamColumn, Concrete01 and Hysteretic sections, truss, twoNodeLink).
"""
import numpy as np
import pytest

import fe_ctypes as fe
import opensees_ref as osr

TOL_ELASTIC = 1e-10
TOL_NONLINEAR = 1e-6

pytestmark = [
    pytest.mark.skipif(not fe.available(), reason="build/lib/librthsfe.so not built (make build)"),
    pytest.mark.skipif(osr.ops is None, reason="openseespy not installed"),
]
ops = osr.ops

TRANSF = {fe.LINEAR: "Linear", fe.PDELTA: "PDelta", fe.COROT: "Corotational"}
INTEG = {fe.LEGENDRE: "Legendre", fe.LOBATTO: "Lobatto"}


def rel_err(f, f_ref):
    """max |diff| over the force components (0, 1, 3, 4) relative to their max |value|,
    and the same for the moments (2, 5)."""
    out = []
    for idx in ([0, 1, 3, 4], [2, 5]):
        scale = np.max(np.abs(f_ref[:, idx]))
        out.append(np.max(np.abs(f[:, idx] - f_ref[:, idx])) / scale if scale > 0 else 0.0)
    return max(out)


def cyclic(n, amps, phase=0.0):
    k = np.arange(1, n + 1)
    env = np.minimum(1.0, k / (0.6 * n)) * (1.0 + 0.8 * np.sin(0.013 * k))
    return np.stack([a * env * np.sin(2 * np.pi * k / (n / 3.3) + phase * (j + 1) + 0.7 * j)
                     for j, a in enumerate(amps)], axis=1)


XY = (0.5, 0.2, 3.1, 2.9)  # inclined element, L = 3.75 m


def hist_beam(n, scale=1.0, node_i=True):
    h = np.zeros((n, 6))
    h[:, 3:] = cyclic(n, [0.02 * scale, 0.05 * scale, 0.01 * scale])
    if node_i:
        h[:, :3] = cyclic(n, [0.01 * scale, -0.008 * scale, 0.004 * scale], phase=1.3)
    return h


def hist_rigid_rotation(n, L=3.75, theta_max=0.9):
    """rigid rotation of the whole element about node I by up to theta_max rad, plus a
    small deformation (corotational check)"""
    c, s = (XY[2] - XY[0]) / L, (XY[3] - XY[1]) / L
    h = np.zeros((n, 6))
    for k in range(n):
        th = theta_max * (k + 1) / n
        dx = L * (np.cos(th) * c - np.sin(th) * s) - L * c
        dy = L * (np.sin(th) * c + np.cos(th) * s) - L * s
        h[k] = [0.0, 0.0, th, dx + 0.01 * np.sin(k / 5), dy, th + 0.02 * np.sin(k / 7)]
    return h


# ---- elasticBeamColumn ------------------------------------------------------------------
@pytest.mark.parametrize("transf,hist", [(fe.LINEAR, "cyclic"), (fe.PDELTA, "cyclic"),
                                         (fe.COROT, "cyclic"), (fe.COROT, "large_rotation")])
def test_elastic_beam(transf, hist, record_property):
    A, E, I = 0.012, 2.0e11, 2.5e-4
    n = 120
    h = hist_beam(n, 3.0) if hist == "cyclic" else hist_rigid_rotation(n)

    def build():
        ops.node(1, XY[0], XY[1])
        ops.node(2, XY[2], XY[3])
        ops.geomTransf(TRANSF[transf], 1)
        ops.element("elasticBeamColumn", 1, 1, 2, A, E, I, 1)

    ref = osr.element_run(build, h)
    el = fe.Element(fe.elem_desc(type=fe.ELASTIC_BEAM, transf=transf, A=A, E=E, I=I), XY)
    got = el.run(h)
    err = rel_err(got, ref)
    record_property("rel_err", err)
    print(f"elasticBeamColumn {TRANSF[transf]} {hist}: {err:.2e}")
    assert err <= TOL_ELASTIC


# ---- zeroLength, truss, twoNodeLink -------------------------------------------------------
S01 = (fe.STEEL01, [2.5e5, 5.0e7, 0.03, 0.02, 1.0, 0.02, 1.0])    # N m hinge: My, k_rot, b
S02 = (fe.STEEL02, [1.2e5, 4.0e7, 0.02, 18.0, 0.925, 0.15, 0.0, 1.0, 0.0, 1.0, 0.0])
EL = (fe.ELASTIC, [3.0e8, 0.0])
HYS = (fe.HYSTERETIC, [1.0e5, 0.002, 1.4e5, 0.01, 1.1e5, 0.03, -1.0e5, -0.002, -1.4e5, -0.01,
                       -1.1e5, -0.03, 0.7, 0.3, 0.01, 0.01, 0.2])


@pytest.mark.parametrize("orient", [False, True])
def test_zero_length_hinges(orient, record_property):
    mats = [S02, EL, S01]
    n = 200
    h = np.zeros((n, 6))
    h[:, 3:] = cyclic(n, [0.02, 0.002, 0.03])
    h[:, :3] = cyclic(n, [0.004, -0.001, 0.006], phase=0.9)
    o = (0.8, 0.6, -0.6, 0.8)

    def build():
        ops.node(1, 1.0, 2.0)
        ops.node(2, 1.0, 2.0)
        for i, (t, p) in enumerate(mats):
            osr.define_material(i + 1, t, p)
        args = ["-mat", 1, 2, 3, "-dir", 1, 2, 3]
        if orient:
            args += ["-orient", o[0], o[1], 0.0, o[2], o[3], 0.0]
        ops.element("zeroLength", 1, 1, 2, *args)

    ref = osr.element_run(build, h)
    d = fe.elem_desc(type=fe.ZERO_LENGTH, n_dir=3, dir=[1, 2, 3], mat=[0, 1, 2],
                     flags=fe.ORIENT if orient else 0, orient=o)
    el = fe.Element(d, (1.0, 2.0, 1.0, 2.0), mats)
    got = el.run(h)
    err = rel_err(got, ref)
    record_property("rel_err", err)
    print(f"zeroLength orient={orient}: {err:.2e}")
    assert err <= TOL_NONLINEAR


@pytest.mark.parametrize("corot", [False, True])
def test_truss(corot, record_property):
    m = (fe.STEEL01, [3.45e8, 2.0e11, 0.02, 0.0, 1.0, 0.0, 1.0])
    A = 2.0e-3
    n = 150
    h = np.zeros((n, 6))
    h[:, 3:5] = cyclic(n, [0.02, 0.3 if corot else 0.01])

    def build():
        ops.node(1, XY[0], XY[1])
        ops.node(2, XY[2], XY[3])
        osr.define_material(1, *m)
        ops.element("corotTruss" if corot else "Truss", 1, 1, 2, A, 1)

    ref = osr.element_run(build, h)
    d = fe.elem_desc(type=fe.TRUSS, A=A, mat=[0], flags=fe.COROT_TRUSS if corot else 0)
    got = fe.Element(d, XY, [m]).run(h)
    err = np.max(np.abs(got - ref)) / np.max(np.abs(ref))
    record_property("rel_err", err)
    print(f"truss corot={corot}: {err:.2e}")
    assert err <= TOL_NONLINEAR


@pytest.mark.parametrize("length", [0.0, 0.6])
def test_two_node_link(length, record_property):
    mats = [S02, HYS, EL]
    sd = 0.3
    xy = (1.0, 2.0, 1.0 + length * 0.6, 2.0 + length * 0.8)
    n = 200
    h = np.zeros((n, 6))
    h[:, 3:] = cyclic(n, [0.01, 0.02, 0.004])
    h[:, :3] = cyclic(n, [0.002, -0.003, 0.002], phase=0.5)

    def build():
        ops.node(1, xy[0], xy[1])
        ops.node(2, xy[2], xy[3])
        for i, (t, p) in enumerate(mats):
            osr.define_material(i + 1, t, p)
        ops.element("twoNodeLink", 1, 1, 2, "-mat", 1, 2, 3, "-dir", 1, 2, 3, "-shearDist", sd)

    ref = osr.element_run(build, h)
    d = fe.elem_desc(type=fe.TWO_NODE_LINK, n_dir=3, dir=[1, 2, 3], mat=[0, 1, 2], shear_dist=sd)
    got = fe.Element(d, xy, mats).run(h)
    err = rel_err(got, ref)
    record_property("rel_err", err)
    print(f"twoNodeLink L={length}: {err:.2e}")
    assert err <= TOL_NONLINEAR


# ---- fiber beams ---------------------------------------------------------------------------
STEEL_FIB = (fe.STEEL02, [3.45e8, 2.0e11, 0.01, 18.0, 0.925, 0.15, 0.0, 1.0, 0.0, 1.0, 0.0])
# wide-flange-like: flanges and web as rect patches (y is the bending axis coordinate)
WF = [("rect", 0, 6, 1, 0.18, -0.10, 0.20, 0.10), ("rect", 0, 6, 1, -0.20, -0.10, -0.18, 0.10),
      ("rect", 0, 10, 1, -0.18, -0.005, 0.18, 0.005)]
C01 = (fe.CONCRETE01, [-30e6, -0.002, -6e6, -0.006])
C01_CORE = (fe.CONCRETE01, [-36e6, -0.0025, -20e6, -0.012])
RC = [("quad", 1, 8, 2, -0.25, -0.2, 0.25, -0.2, 0.25, 0.2, -0.25, 0.2),
      ("rect", 2, 8, 1, -0.25, -0.2, 0.25, 0.2),
      ("layer", 0, 3, 5e-4, 0.21, -0.15, 0.21, 0.15), ("layer", 0, 3, 5e-4, -0.21, -0.15, -0.21, 0.15)]
HYS_FIB = (fe.HYSTERETIC, [3.0e8, 0.0015, 4.0e8, 0.01, 3.5e8, 0.03, -3.0e8, -0.0015, -4.0e8,
                           -0.01, -3.5e8, -0.03, 0.6, 0.4, 0.0, 0.02, 0.1])
SECTIONS = {
    "steel02_wf": ([STEEL_FIB], WF),
    "concrete01_rc": ([STEEL_FIB, C01, C01_CORE], RC),
    "hysteretic": ([HYS_FIB], [("rect", 0, 8, 2, -0.2, -0.1, 0.2, 0.1)]),
}


def hist_fiber(n, scale):
    h = np.zeros((n, 6))
    h[:, 3:] = cyclic(n, [0.002 * scale, 0.06 * scale, 0.02 * scale])
    h[:, 2] = cyclic(n, [0.01 * scale], phase=0.4)[:, 0]
    return h


def _fiber_case(kind, sec_name, integ, npts, transf, scale, max_iter=50, tol=1e-12, n=160,
                ref_iter=50):
    mats, cmds = SECTIONS[sec_name]
    h = hist_fiber(n, scale)

    def build():
        ops.node(1, XY[0], XY[1])
        ops.node(2, XY[2], XY[3])
        osr.define_section(1, mats, cmds)
        ops.geomTransf(TRANSF[transf], 1)
        ops.beamIntegration(INTEG[integ], 1, 1, npts)
        if kind == "disp":
            ops.element("dispBeamColumn", 1, 1, 2, 1, 1)
        else:
            ops.element("forceBeamColumn", 1, 1, 2, 1, 1, "-iter", ref_iter, 1e-12)

    ref = osr.element_run(build, h)
    sec = fe.Section(mats, cmds)
    d = fe.elem_desc(type=fe.DISP_BEAM if kind == "disp" else fe.FORCE_BEAM, transf=transf,
                     integ=integ, n_ip=npts, sec=0, max_iter=max_iter, tol=tol)
    el = fe.Element(d, XY, section=sec)
    assert el.code == 0, el.why
    got = el.run(h)
    return rel_err(got, ref), el


@pytest.mark.parametrize("sec_name", sorted(SECTIONS))
@pytest.mark.parametrize("integ,npts,transf", [(fe.LOBATTO, 5, fe.LINEAR), (fe.LEGENDRE, 3, fe.PDELTA),
                                               (fe.LOBATTO, 4, fe.COROT)])
def test_disp_beam(sec_name, integ, npts, transf, record_property):
    err, _ = _fiber_case("disp", sec_name, integ, npts, transf, 1.0)
    record_property("rel_err", err)
    print(f"dispBeamColumn {sec_name} {INTEG[integ]}{npts} {TRANSF[transf]}: {err:.2e}")
    assert err <= TOL_NONLINEAR


@pytest.mark.parametrize("sec_name", sorted(SECTIONS))
@pytest.mark.parametrize("integ,npts,transf", [(fe.LOBATTO, 5, fe.LINEAR), (fe.LEGENDRE, 4, fe.COROT)])
def test_force_beam(sec_name, integ, npts, transf, record_property):
    # steps small enough that OpenSees converges without subdividing the step (which
    # this element does not do: docs/fe.md)
    err, _ = _fiber_case("force", sec_name, integ, npts, transf, 0.5, n=400)
    record_property("rel_err", err)
    print(f"forceBeamColumn {sec_name} {INTEG[integ]}{npts} {TRANSF[transf]}: {err:.2e}")
    assert err <= TOL_NONLINEAR


# fixed iteration count (tol = 0, the real-time mode): the error against the converged
# OpenSees element on a finely sampled history (1000 steps over ~3 cycles), per count.
# Measured here: 2.1e-3 (1 iteration), 9.7e-4 (2), 2.0e-4 (3), 9.9e-9 (5); docs/fe.md.
FIXED_ITER_BOUND = {1: 1e-2, 2: 2e-3, 3: 5e-4, 5: 1e-7}


def test_force_beam_fixed_iterations(record_property):
    errs = {}
    for k in sorted(FIXED_ITER_BOUND):
        err, _ = _fiber_case("force", "steel02_wf", fe.LOBATTO, 5, fe.LINEAR, 0.5, max_iter=k,
                             tol=0.0, n=1000)
        errs[k] = err
        record_property(f"rel_err_{k}_iter", err)
        print(f"forceBeamColumn fixed {k} iterations: {err:.2e}")
    for k, bound in FIXED_ITER_BOUND.items():
        assert errs[k] <= bound
