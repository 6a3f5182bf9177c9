"""The tangent ke returned by every element is the derivative of its force fe: central
finite differences of fe (trial only, from a committed state inside a loading branch)
against ke, relative to max |ke|.  (The comparisons with OpenSees check fe; this checks
ke, which the model uses for K_tangent / implicit steps.)"""
import numpy as np
import pytest

import fe_ctypes as fe

pytestmark = pytest.mark.skipif(not fe.available(), reason="build/lib/librthsfe.so not built")

TOL_FD = 1e-5  # central differences with h = 1e-7 of the displacement scale
XY = (0.5, 0.2, 3.1, 2.9)
S02 = (fe.STEEL02, [3.45e8, 2.0e11, 0.01, 18.0, 0.925, 0.15, 0.0, 1.0, 0.0, 1.0, 0.0])
WF = [("rect", 0, 6, 1, 0.18, -0.10, 0.20, 0.10), ("rect", 0, 6, 1, -0.20, -0.10, -0.18, 0.10),
      ("rect", 0, 10, 1, -0.18, -0.005, 0.18, 0.005)]


def pdelta_missing(u, A=0.01, E=2e11):
    """OpenSees' PDelta tangent keeps N/L but drops the term (ul14/L) w (dN/du)^T of its
    own leaning-column force (ul14 = local transverse ul1 - ul4, w = its gradient): the
    firmware returns OpenSees' matrix, so the finite differences differ by exactly this."""
    dx, dy = XY[2] - XY[0], XY[3] - XY[1]
    L = np.hypot(dx, dy)
    c, s = dx / L, dy / L
    w = np.array([-s, c, 0.0, s, -c, 0.0])          # ul14 = w . u
    r0 = np.array([-c, -s, 0.0, c, s, 0.0])         # v0 = r0 . u, N = EA/L v0
    return (w @ u) / L * np.outer(w, E * A / L * r0)


def fd_check(el, u0, scale, correction=None):
    el.step(u0)  # commit a deformed state
    u1 = np.array(u0) * 1.05 + scale * np.array([0.1, -0.2, 0.05, 0.3, 0.1, -0.1])
    f, k = el.step(u1, commit=False)
    if correction is not None:
        k = k + correction(u1)
    kfd = np.zeros((6, 6))
    h = 1e-7 * scale
    for j in range(6):
        up, um = u1.copy(), u1.copy()
        up[j] += h
        um[j] -= h
        kfd[:, j] = (el.step(up, commit=False)[0] - el.step(um, commit=False)[0]) / (2 * h)
    return np.max(np.abs(k - kfd)) / np.max(np.abs(k))


CASES = {
    "elastic_linear": (lambda: fe.Element(fe.elem_desc(type=fe.ELASTIC_BEAM, transf=fe.LINEAR, A=0.01, E=2e11, I=2e-4), XY), 0.01),
    "elastic_pdelta": (lambda: fe.Element(fe.elem_desc(type=fe.ELASTIC_BEAM, transf=fe.PDELTA, A=0.01, E=2e11, I=2e-4), XY), 0.01),
    "elastic_corot": (lambda: fe.Element(fe.elem_desc(type=fe.ELASTIC_BEAM, transf=fe.COROT, A=0.01, E=2e11, I=2e-4), XY), 0.2),
    "corot_truss": (lambda: fe.Element(fe.elem_desc(type=fe.TRUSS, A=1e-3, mat=[0], flags=fe.COROT_TRUSS), XY, [(fe.ELASTIC, [2e11, 0.0])]), 0.2),
    "disp_corot_steel02": (lambda: fe.Element(fe.elem_desc(type=fe.DISP_BEAM, transf=fe.COROT, integ=fe.LOBATTO, n_ip=5, sec=0), XY, section=fe.Section([S02], WF)), 0.01),
    "force_linear_steel02": (lambda: fe.Element(fe.elem_desc(type=fe.FORCE_BEAM, transf=fe.LINEAR, integ=fe.LOBATTO, n_ip=5, sec=0, max_iter=50, tol=1e-20), XY, section=fe.Section([S02], WF)), 0.01),
    "two_node_link": (lambda: fe.Element(fe.elem_desc(type=fe.TWO_NODE_LINK, n_dir=3, dir=[1, 2, 3], mat=[0, 0, 0], shear_dist=0.3), XY, [(fe.ELASTIC, [1e7, 0.0])]), 0.01),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_tangent_is_derivative(case):
    make, scale = CASES[case]
    el = make()
    assert el.code == 0, el.why
    u0 = scale * np.array([0.2, -0.1, 0.3, 1.0, 0.5, 0.8])
    err = fd_check(el, u0, scale, pdelta_missing if case == "elastic_pdelta" else None)
    print(f"{case}: {err:.2e}")
    assert err <= TOL_FD
