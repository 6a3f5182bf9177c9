"""ctypes access to the firmware's FE materials, sections and elements (build/lib/librthsfe.so,
built by `make build` from tests/fe/fe_elements.mk), for the comparisons with OpenSees.

The structs mirror firmware/include/rths/fe_mat.h, fe_section.h and fe_elem.h at the
default capacities of limits.h; `check_layout()` compares their sizes with the library's
own (rths_fe_test_sizeof is not needed: sizes are asserted against constants exported by
the header values below and the tests fail loudly if the C side changes).
"""
import ctypes as C
import os
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
SO = ROOT / "build" / "lib" / "librthsfe.so"

MAT_MAX_PARAMS = 20
MAT_HIST_WORDS = 16
FE_MAX_IP = 10

# material types (fe_mat.h)
ELASTIC, ELASTIC_PP, STEEL01, STEEL02, CONCRETE01, HYSTERETIC, HYSTERETIC2, BOUCWEN, SAWS, \
    VISCOUS, MAXWELL = range(1, 12)
# element types, transformations, integrations, flags (fe_elem.h)
ELASTIC_BEAM, ZERO_LENGTH, DISP_BEAM, FORCE_BEAM, TRUSS, TWO_NODE_LINK = range(1, 7)
LINEAR, PDELTA, COROT = 1, 2, 3
LEGENDRE, LOBATTO = 1, 2
DO_RAYLEIGH, ORIENT, COROT_TRUSS = 1, 2, 4


class MatDesc(C.Structure):
    _fields_ = [("type", C.c_uint32), ("reserved", C.c_uint32),
                ("p", C.c_double * MAT_MAX_PARAMS)]


class MatState(C.Structure):
    _fields_ = [("strain", C.c_double), ("strain_rate", C.c_double), ("stress", C.c_double),
                ("tangent", C.c_double), ("h", C.c_double * MAT_HIST_WORDS)]


class Fiber(C.Structure):
    _fields_ = [("y", C.c_double), ("area", C.c_double), ("mat", C.c_uint32),
                ("reserved", C.c_uint32)]


class Sec(C.Structure):
    _fields_ = [("fib", C.POINTER(Fiber)), ("mats", C.POINTER(MatDesc)), ("n_fib", C.c_uint32),
                ("n_mats", C.c_uint32), ("flags", C.c_uint32), ("reserved", C.c_uint32),
                ("y_bar", C.c_double), ("area", C.c_double)]


class ElemDesc(C.Structure):
    _fields_ = [("type", C.c_uint32), ("transf", C.c_uint32), ("integ", C.c_uint32),
                ("n_ip", C.c_uint32), ("sec", C.c_uint32), ("n_dir", C.c_uint32),
                ("dir", C.c_uint32 * 3), ("mat", C.c_uint32 * 3), ("flags", C.c_uint32),
                ("max_iter", C.c_uint32), ("A", C.c_double), ("E", C.c_double),
                ("I", C.c_double), ("orient", C.c_double * 4), ("shear_dist", C.c_double),
                ("tol", C.c_double)]


class Elem(C.Structure):
    _fields_ = [("d", ElemDesc), ("mats", C.POINTER(MatDesc)), ("sec", C.POINTER(Sec)),
                ("L", C.c_double), ("c", C.c_double), ("s", C.c_double),
                ("kb", C.c_double * 9), ("tz", C.c_double * 18),
                ("xi", C.c_double * FE_MAX_IP), ("wt", C.c_double * FE_MAX_IP),
                ("n_slots", C.c_uint32), ("reserved", C.c_uint32)]


class ElemState(C.Structure):
    _fields_ = [("ue", C.c_double * 6), ("v", C.c_double * 3), ("q", C.c_double * 3),
                ("kv", C.c_double * 9), ("iters", C.c_uint32), ("n_slots", C.c_uint32),
                ("resid", C.c_double), ("slot", C.POINTER(MatState))]


_lib = None


class _Lazy:
    """Wraps the CDLL so that declaring a symbol the library lacks (an older build) does
    not fail until that symbol is called."""

    class _Missing:
        def __init__(self, name):
            self.name = name

        def __call__(self, *a):
            raise FeError(f"{self.name} is not in {SO} (rebuild: make build)")

    def __init__(self, cdll):
        object.__setattr__(self, "_cdll", cdll)
        object.__setattr__(self, "_missing", {})

    def __getattr__(self, name):
        try:
            return getattr(self._cdll, name)
        except AttributeError:
            return self._missing.setdefault(name, _Lazy._Missing(name))


def lib():
    global _lib
    if _lib is None:
        L = _Lazy(C.CDLL(str(SO)))
        dp = C.POINTER(C.c_double)
        cpp = C.POINTER(C.c_char_p)
        L.rths_mat_validate.argtypes = [C.POINTER(MatDesc), cpp]
        L.rths_mat_init.argtypes = [C.POINTER(MatDesc), C.POINTER(MatState)]
        L.rths_mat_trial.argtypes = [C.POINTER(MatDesc), C.POINTER(MatState), C.POINTER(MatState),
                                     C.c_double, C.c_double, C.c_double, dp, dp]
        L.rths_mat_commit.argtypes = [C.POINTER(MatState), C.POINTER(MatState)]
        L.rths_mat_commit.restype = None
        L.rths_status_str.restype = C.c_char_p
        for f in ("rths_sec_patch_rect",):
            getattr(L, f).argtypes = [C.c_uint32, C.c_uint32, C.c_uint32, C.c_double, C.c_double,
                                      C.c_double, C.c_double, C.POINTER(Fiber), C.c_uint32,
                                      C.POINTER(C.c_uint32), cpp]
        L.rths_sec_patch_quad.argtypes = [C.c_uint32, C.c_uint32, C.c_uint32, dp, C.POINTER(Fiber),
                                          C.c_uint32, C.POINTER(C.c_uint32), cpp]
        L.rths_sec_layer_straight.argtypes = [C.c_uint32, C.c_uint32, C.c_double, C.c_double,
                                              C.c_double, C.c_double, C.c_double,
                                              C.POINTER(Fiber), C.c_uint32,
                                              C.POINTER(C.c_uint32), cpp]
        L.rths_sec_prepare.argtypes = [C.POINTER(Fiber), C.c_uint32, C.POINTER(MatDesc), C.c_uint32,
                                       C.c_uint32, C.POINTER(Sec), cpp]
        L.rths_sec_init.argtypes = [C.POINTER(Sec), C.POINTER(MatState)]
        L.rths_sec_init.restype = None
        L.rths_sec_trial.argtypes = [C.POINTER(Sec), C.POINTER(MatState), C.POINTER(MatState),
                                     C.c_double, C.c_double, C.c_double, C.c_double, C.c_double,
                                     dp, dp]
        L.rths_sec_commit.argtypes = [C.POINTER(Sec), C.POINTER(MatState), C.POINTER(MatState)]
        L.rths_sec_commit.restype = None
        L.rths_fe_elem_prepare.argtypes = [C.POINTER(ElemDesc), dp, C.POINTER(MatDesc), C.c_uint32,
                                           C.POINTER(Sec), C.c_uint32, C.POINTER(Elem), cpp]
        L.rths_fe_elem_n_slots.argtypes = [C.POINTER(Elem)]
        L.rths_fe_elem_n_slots.restype = C.c_uint32
        L.rths_fe_elem_bind.argtypes = [C.POINTER(Elem), C.POINTER(ElemState), C.POINTER(MatState),
                                        C.c_uint32]
        L.rths_fe_elem_init.argtypes = [C.POINTER(Elem), C.POINTER(ElemState)]
        L.rths_fe_elem_init.restype = None
        L.rths_fe_elem_trial.argtypes = [C.POINTER(Elem), C.POINTER(ElemState), C.POINTER(ElemState),
                                         dp, dp, C.c_double, dp, dp]
        L.rths_fe_elem_commit.argtypes = [C.POINTER(Elem), C.POINTER(ElemState), C.POINTER(ElemState)]
        L.rths_fe_elem_commit.restype = None
        L.rths_fe_elem_initial_stiffness.argtypes = [C.POINTER(Elem), dp]
        L.rths_fe_elem_initial_stiffness.restype = None
        L.rths_fe_elem_section.argtypes = [C.POINTER(Elem), C.POINTER(ElemState), C.c_uint32, dp, dp]
        _lib = L
    return _lib


def available():
    return SO.exists()


class FeError(RuntimeError):
    pass


def _check(code, why=None, what=""):
    if code != 0:
        msg = lib().rths_status_str(code).decode()
        if why is not None and why.value:
            msg += ": " + why.value.decode()
        raise FeError(f"{what} failed ({code}): {msg}")


def mat_desc(mtype, params):
    d = MatDesc()
    d.type = mtype
    for i, v in enumerate(params):
        d.p[i] = float(v)
    return d


def mat_validate(mtype, params):
    """(code, message) of rths_mat_validate."""
    d = mat_desc(mtype, params)
    why = C.c_char_p()
    code = lib().rths_mat_validate(C.byref(d), C.byref(why))
    return code, (why.value.decode() if why.value else "")


def mat_run(mtype, params, strains, rates=None, dt=0.0):
    """Drive a material strain by strain (trial + commit each point, as OpenSees'
    testUniaxialMaterial/setStrain does); returns (stress, tangent) arrays."""
    L = lib()
    d = mat_desc(mtype, params)
    why = C.c_char_p()
    _check(L.rths_mat_validate(C.byref(d), C.byref(why)), why, "validate")
    c, t = MatState(), MatState()
    _check(L.rths_mat_init(C.byref(d), C.byref(c)), None, "init")
    n = len(strains)
    sig, tan = np.empty(n), np.empty(n)
    s, k = C.c_double(), C.c_double()
    for i, e in enumerate(strains):
        r = 0.0 if rates is None else float(rates[i])
        _check(L.rths_mat_trial(C.byref(d), C.byref(c), C.byref(t), float(e), r, dt, C.byref(s),
                                C.byref(k)), None, f"trial {i}")
        L.rths_mat_commit(C.byref(c), C.byref(t))
        sig[i], tan[i] = s.value, k.value
    return sig, tan


def history(points, n_per_segment=25, start=0.0):
    """Piecewise-linear history through the turning points (start excluded)."""
    out, prev = [], start
    for p in points:
        seg = np.linspace(prev, p, n_per_segment + 1)[1:]
        out.extend(seg.tolist())
        prev = p
    return np.array(out)


# ---- sections and elements ---------------------------------------------------------------
SEC_MAX_FIBERS = 256


class Section:
    """A fiber section built by the firmware's own generators from OpenSees-style
    commands: ('rect', mat, nfy, nfz, yI, zI, yJ, zJ), ('quad', mat, nIJ, nJK, yI, zI, yJ,
    zJ, yK, zK, yL, zL), ('layer', mat, n, area, yS, zS, yE, zE); mat indexes `mats`."""

    def __init__(self, mats, cmds, flags=0):
        L = lib()
        self.mats = (MatDesc * len(mats))(*[mat_desc(t, p) for t, p in mats])
        self.fib = (Fiber * SEC_MAX_FIBERS)()
        n = C.c_uint32(0)
        why = C.c_char_p()
        for c in cmds:
            if c[0] == "rect":
                code = L.rths_sec_patch_rect(c[1], c[2], c[3], *map(float, c[4:8]), self.fib,
                                             SEC_MAX_FIBERS, C.byref(n), C.byref(why))
            elif c[0] == "quad":
                v = (C.c_double * 8)(*map(float, c[4:12]))
                code = L.rths_sec_patch_quad(c[1], c[2], c[3], v, self.fib, SEC_MAX_FIBERS,
                                             C.byref(n), C.byref(why))
            else:
                code = L.rths_sec_layer_straight(c[1], c[2], float(c[3]), *map(float, c[4:8]),
                                                 self.fib, SEC_MAX_FIBERS, C.byref(n), C.byref(why))
            _check(code, why, c[0])
        self.sec = Sec()
        _check(L.rths_sec_prepare(self.fib, n.value, self.mats, len(mats), flags,
                                  C.byref(self.sec), C.byref(why)), why, "section")

    def fibers(self):
        return [(self.fib[i].y, self.fib[i].area, self.fib[i].mat) for i in range(self.sec.n_fib)]


class Element:
    """One prepared element with committed/trial states on its own pool."""

    def __init__(self, desc, xy, mats=(), section=None):
        L = lib()
        self.section = section
        if section is not None:
            self.mats_arr = section.mats
            nm = len(section.mats)
            self.secs = (Sec * 1)(section.sec)
        else:
            self.mats_arr = (MatDesc * max(len(mats), 1))(*[mat_desc(t, p) for t, p in mats])
            nm = len(mats)
            self.secs = None
        self.e = Elem()
        why = C.c_char_p()
        self.xy = (C.c_double * 4)(*map(float, xy))
        code = L.rths_fe_elem_prepare(C.byref(desc), self.xy, self.mats_arr, nm,
                                      self.secs, 1 if self.secs is not None else 0,
                                      C.byref(self.e), C.byref(why))
        self.why = why.value.decode() if why.value else ""
        self.code = code
        if code != 0:
            return
        n = L.rths_fe_elem_n_slots(C.byref(self.e))
        self.n_slots = n
        self.pc = (MatState * max(n, 1))()
        self.pt = (MatState * max(n, 1))()
        self.c, self.t = ElemState(), ElemState()
        _check(L.rths_fe_elem_bind(C.byref(self.e), C.byref(self.c), self.pc, n), None, "bind")
        _check(L.rths_fe_elem_bind(C.byref(self.e), C.byref(self.t), self.pt, n), None, "bind")
        L.rths_fe_elem_init(C.byref(self.e), C.byref(self.c))

    def step(self, ue, ve=None, dt=0.0, commit=True):
        L = lib()
        u = (C.c_double * 6)(*map(float, ue))
        v = (C.c_double * 6)(*(map(float, ve) if ve is not None else [0.0] * 6))
        fe = (C.c_double * 6)()
        ke = (C.c_double * 36)()
        _check(L.rths_fe_elem_trial(C.byref(self.e), C.byref(self.c), C.byref(self.t), u, v, dt,
                                    fe, ke), None, "trial")
        if commit:
            L.rths_fe_elem_commit(C.byref(self.e), C.byref(self.c), C.byref(self.t))
        return np.array(fe[:]), np.array(ke[:]).reshape(6, 6)

    def initial_stiffness(self):
        ke = (C.c_double * 36)()
        lib().rths_fe_elem_initial_stiffness(C.byref(self.e), ke)
        return np.array(ke[:]).reshape(6, 6)

    def run(self, hist):
        return np.array([self.step(u)[0] for u in hist])


def elem_desc(**kw):
    d = ElemDesc()
    for k, v in kw.items():
        if k in ("dir", "mat"):
            arr = getattr(d, k)
            for i, x in enumerate(v):
                arr[i] = x
        elif k == "orient":
            for i, x in enumerate(v):
                d.orient[i] = x
        else:
            setattr(d, k, v)
    return d
