"""ctypes access to the firmware's FE model and its integration step (build/lib/
librthsfemodel.so = the core + tests/fe/fe_capi.c), driven by an FE model description in
the test file's format (docs/fe.md "Model description": the dict that `rths
import-opensees` writes as the [fe] section; tags as OpenSees, SI units, DOFs 1..3).

    m = FeModel(fe_dict)                       # builds and validates (FeError names the field)
    m.prepare(kind="KR", dt=0.01, rho=0.8, weighting="displacement", commit="alpha")
    rec = m.run(steps)                         # (steps, n_recorders), recorder order of the dict
"""
import ctypes as C
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
SO = ROOT / "build" / "lib" / "librthsfemodel.so"

MAT_TYPES = {"Elastic": 1, "ElasticPP": 2, "Steel01": 3, "Steel02": 4, "Concrete01": 5,
             "Hysteretic": 6, "BoucWen": 8, "SAWS": 9, "Viscous": 10, "Maxwell": 11}
ELEM_TYPES = {"elasticBeamColumn": 1, "zeroLength": 2, "dispBeamColumn": 3,
              "forceBeamColumn": 4, "truss": 5, "corotTruss": 5, "twoNodeLink": 6}
TRANSF = {"Linear": 1, "PDelta": 2, "Corotational": 3}
INTEG = {"Legendre": 1, "Lobatto": 2}
DO_RAYLEIGH, ORIENT, COROT_TRUSS = 1, 2, 4
PART = {"rect": 1, "quad": 2, "straight": 3, "fiber": 4}
TS = {"Constant": 1, "Linear": 2, "Path": 3, "Trig": 4}
REC = {"node_disp": 1, "node_vel": 2, "node_accel": 3, "element_force": 4,
       "element_deformation": 5, "element_basic_force": 6, "section_force": 7,
       "section_deformation": 8, "reaction": 9}
KIND = {"CR": 1, "KR": 2, "MKR": 3, "NE": 5}
WEIGHTING = {"force": 0, "displacement": 1}
COMMIT = {"alpha": 0, "end": 1}
SOLVER = {"auto": 0, "dense": 1, "sparse": 2}
ORDER = {"auto": 0, "natural": 1, "rcm": 2, "nd": 3}
START = {"equilibrium": 0, "zero_accel": 1}


class FeError(RuntimeError):
    def __init__(self, msg, code=0, field="", index=-1):
        super().__init__(msg)
        self.code, self.field, self.index = code, field, index


_lib = None


def available():
    return SO.exists()


def lib():
    global _lib
    if _lib is not None:
        return _lib
    L = C.CDLL(str(SO))
    d, i, dp, ip = C.c_double, C.c_int, C.POINTER(C.c_double), C.POINTER(C.c_int)
    sig = {
        "fe_reset": ([], None),
        "fe_node": ([d, d, i, d, d, d], i),
        "fe_mpc": ([i, i, i, i], i),
        "fe_mat": ([i, i, dp], i),
        "fe_section": ([i], i),
        "fe_part": ([i, i, i, i, d, dp, i], i),
        "fe_elem": ([i, i, i, i, i, i, i, i, ip, ip, i, i, d, d, d, dp, d, d], i),
        "fe_rayleigh": ([d, d], None),
        "fe_series": ([i, d, d, d, d, d, d, dp, i], i),
        "fe_excite": ([i, i, d], i),
        "fe_pattern": ([i], i),
        "fe_load": ([i, d, d, d], i),
        "fe_recorder": ([i, i, i, i], i),
        "fe_actuator": ([i, ip, ip, dp, d, d, d], i),
        "fe_order": ([i], None),
        "fe_prepare": ([i, d, d, d, i, i, i, i], i),
        "fe_err_field": ([], C.c_char_p),
        "fe_err_index": ([], i),
        "fe_err_why": ([], C.c_char_p),
        "fe_eq": ([i, i], i),
        "fe_run": ([i, dp, dp, dp, dp], i),
        "fe_run_forces": ([i, dp, dp, dp], i),
        "fe_info": ([C.POINTER(C.c_uint), C.POINTER(C.c_uint), dp, dp,
                     C.POINTER(C.c_ulonglong), C.POINTER(C.c_uint), C.POINTER(C.c_char_p)], i),
        "fe_a0": ([dp], i),
        "rths_status_str": ([i], C.c_char_p),
    }
    for name, (args, res) in sig.items():
        f = getattr(L, name)
        f.argtypes = args
        f.restype = res
    _lib = L
    return L


def _dvec(xs, n=None):
    xs = [float(x) for x in xs]
    if n is not None:
        xs = xs + [0.0] * (n - len(xs))
    return (C.c_double * max(len(xs), 1))(*xs)


def _ivec(xs, n=None):
    xs = [int(x) for x in xs]
    if n is not None:
        xs = xs + [0] * (n - len(xs))
    return (C.c_int * max(len(xs), 1))(*xs)


def _ok(idx, what):
    if idx < 0:
        raise FeError(f"{what}: over capacity")
    return idx


class FeModel:
    """One FE model in the library (the library holds one at a time)."""

    def __init__(self, fe):
        L = lib()
        self.fe = fe
        L.fe_reset()
        self.node = {}
        fix = {int(r[0]): r[1:4] for r in fe.get("fix", [])}
        mass = {int(r[0]): r[1:4] for r in fe.get("mass", [])}
        for r in fe["nodes"]:
            tag = int(r[0])
            fx = fix.get(tag, (0, 0, 0))
            bits = sum((1 << k) for k in range(3) if int(fx[k]))
            m = mass.get(tag, (0.0, 0.0, 0.0))
            self.node[tag] = _ok(L.fe_node(float(r[1]), float(r[2]), bits, *map(float, m)), "node")
        for r, c, dofs in fe.get("equal_dof", []):
            mask = sum(1 << (int(k) - 1) for k in dofs)
            _ok(L.fe_mpc(1, self.node[int(r)], self.node[int(c)], mask), "equal_dof")
        for r, cs in fe.get("rigid_diaphragm", []):
            for c in cs:
                _ok(L.fe_mpc(2, self.node[int(r)], self.node[int(c)], 1), "rigid_diaphragm")
        self.mat = {}
        for m in fe.get("materials", []):
            p = [float(x) for x in m["params"]]
            t = MAT_TYPES[m["type"]]
            if m["type"] == "Hysteretic" and len(p) in (12, 13):
                t = 7  # the 2-point backbone form (OpenSees decides by the count too)
            self.mat[int(m["tag"])] = _ok(L.fe_mat(t, len(p), _dvec(p)), "material")
        self.sec = {}
        for s in fe.get("sections", []):
            self.sec[int(s["tag"])] = _ok(L.fe_section(1 if s.get("no_centroid") else 0), "section")
            for p in s.get("patches", []):
                dv = p["divisions"]
                _ok(L.fe_part(PART[p["kind"]], self.mat[int(p["material"])], int(dv[0]),
                              int(dv[1]), 0.0, _dvec(p["coords"]), len(p["coords"])), "patch")
            for p in s.get("layers", []):
                _ok(L.fe_part(PART[p["kind"]], self.mat[int(p["material"])], int(p["bars"]), 0,
                              float(p["area"]), _dvec(p["coords"]), len(p["coords"])), "layer")
            for y, z, a, mt in s.get("fibers", []):
                _ok(L.fe_part(4, self.mat[int(mt)], 0, 0, float(a), _dvec([y, z]), 2), "fiber")
        self.elem = {}
        for e in fe.get("elements", []):
            self.elem[int(e["tag"])] = self._element(L, e)
        dmp = fe.get("damping", {})
        L.fe_rayleigh(float(dmp.get("alpha_m", 0.0)), float(dmp.get("beta_k_init", 0.0)))
        self.series = {}
        for s in fe.get("time_series", []):
            t = s["type"]
            vals = [float(v) for v in s.get("values", [])]
            self.series[int(s["tag"])] = _ok(L.fe_series(
                TS[t], float(s.get("factor", 1.0)),
                float(s.get("start_time", s.get("start", 0.0))), float(s.get("dt", 0.0)),
                float(s.get("period", 0.0)), float(s.get("end", 0.0)), float(s.get("shift", 0.0)),
                _dvec(vals) if vals else None, len(vals)), "time_series")
        for x in fe.get("excitation", []):
            _ok(L.fe_excite(int(x["direction"]), self.series[int(x["series"])],
                            float(x.get("factor", 1.0))), "excitation")
        for p in fe.get("patterns", []):
            _ok(L.fe_pattern(self.series[int(p["series"])]), "pattern")
            for ld in p.get("loads", []):
                _ok(L.fe_load(self.node[int(ld[0])], *map(float, ld[1:4])), "load")
        self.rec_names = []
        for r in fe.get("recorders", []):
            k = REC[r["kind"]]
            if k in (1, 2, 3, 9):
                idx, comp, ip = self.node[int(r["node"])], int(r["dof"]) - 1, 0
            else:
                idx = self.elem[int(r["element"])]
                comp = int(r.get("component", 1)) - 1
                ip = int(r.get("section", 1)) - 1
            _ok(L.fe_recorder(k, idx, comp, ip), "recorder")
            self.rec_names.append(r.get("channel", f"rec{len(self.rec_names)}"))
        for a in fe.get("actuators", []):
            nodes = [self.node[int(t[0])] for t in a["dofs"]]
            comps = [int(t[1]) - 1 for t in a["dofs"]]
            ws = [float(t[2]) if len(t) > 2 else 1.0 for t in a["dofs"]]
            _ok(L.fe_actuator(len(nodes), _ivec(nodes), _ivec(comps), _dvec(ws),
                              float(a.get("k_est", 0.0)), float(a.get("c_est", 0.0)),
                              float(a.get("force_scale", 1.0))), "actuator")
        self.n_act = len(fe.get("actuators", []))
        L.fe_order(ORDER[fe.get("solver", {}).get("ordering", "auto")])

    def _element(self, L, e):
        t = e["type"]
        ni, nj = (self.node[int(x)] for x in e["nodes"])
        transf = TRANSF.get(e.get("transf", "Linear"), 0)
        flags = DO_RAYLEIGH if e.get("do_rayleigh") else 0
        orient = e.get("orient")
        if orient is not None:
            flags |= ORIENT
        if t == "corotTruss" or e.get("corotational"):
            flags |= COROT_TRUSS
        mats = [self.mat[int(m)] for m in e.get("materials", [e["material"]] if "material" in e else [])]
        dirs = [int(x) for x in e.get("dirs", [])]
        sec = self.sec[int(e["section"])] if "section" in e else 0
        return _ok(L.fe_elem(
            ni, nj, ELEM_TYPES[t], transf, INTEG.get(e.get("integration", ""), 0),
            int(e.get("points", 0)), sec, len(dirs), _ivec(dirs, 3), _ivec(mats, 3), flags,
            int(e.get("iterations", 0)), float(e.get("A", 0.0)), float(e.get("E", 0.0)),
            float(e.get("Iz", 0.0)), _dvec(orient or [], 4), float(e.get("shear_dist", 0.5)),
            float(e.get("tolerance", 0.0))), "element")

    def prepare(self, kind="KR", dt=0.01, rho=1.0, gamma=0.5, weighting="force", commit="alpha",
                solver="auto", start=None):
        """start: 'equilibrium' (default) or 'zero_accel' (OpenSees without setNodeAccel);
        None = the description's fe.solver.start."""
        L = lib()
        if start is None:
            start = self.fe.get("solver", {}).get("start", "equilibrium")
        code = L.fe_prepare(KIND[kind], float(dt), float(rho), float(gamma), WEIGHTING[weighting],
                            COMMIT[commit], SOLVER[solver], START[start])
        if code != 0:
            field = L.fe_err_field().decode()
            idx = L.fe_err_index()
            why = L.fe_err_why().decode()
            raise FeError(f"{field}[{idx}]: {L.rths_status_str(code).decode()}"
                          + (f" ({why})" if why else ""), code, field, idx)
        self.dt = dt
        return self.info()

    def info(self):
        L = lib()
        n, s, nl = C.c_uint(), C.c_uint(), C.c_uint()
        du, su = C.c_double(), C.c_double()
        nnz = C.c_ulonglong()
        why = C.c_char_p()
        L.fe_info(C.byref(n), C.byref(s), C.byref(du), C.byref(su), C.byref(nnz), C.byref(nl),
                  C.byref(why))
        return {"n_eq": n.value, "solver": {1: "dense", 2: "sparse"}[s.value],
                "dense_us": du.value, "sparse_us": su.value, "factor_nnz": nnz.value,
                "n_looped": nl.value, "why": why.value.decode()}

    def accel0(self):
        """{(node tag, dof): a0} of the equilibrium start at rest (non-zero entries of
        free DOFs), for OpenSees' setNodeAccel."""
        L = lib()
        nn = len(self.node)
        out = (C.c_double * (3 * nn))()
        L.fe_a0(out)
        res = {}
        for tag, idx in self.node.items():
            for c in range(3):
                if out[3 * idx + c] != 0.0:
                    res[(tag, c + 1)] = out[3 * idx + c]
        return res

    def eq(self, tag, dof):
        return lib().fe_eq(self.node[int(tag)], int(dof) - 1)

    def replay(self, forces):
        """The tick's order driven by measured forces ((steps + 1) x n_act: row 0 starts the
        model, row i + 1 corrects step i): the recorders after each step (steps x n_rec)."""
        L = lib()
        f = np.ascontiguousarray(np.asarray(forces, dtype=float).reshape(len(forces), -1))
        steps = f.shape[0] - 1
        nrec = len(self.rec_names)
        rec = np.zeros((steps, max(nrec, 1)))
        code = L.fe_run_forces(int(steps), f.ctypes.data_as(C.POINTER(C.c_double)),
                               rec.ctypes.data_as(C.POINTER(C.c_double)), None)
        if code != 0:
            raise FeError(f"replay failed: {L.rths_status_str(code).decode()}", code)
        return rec[:, :nrec]

    def run(self, steps, k_spec=None, with_u=False, timing=False):
        L = lib()
        nrec = len(self.rec_names)
        rec = np.zeros((steps, max(nrec, 1)))
        n = self.info()["n_eq"]
        u = np.zeros((steps, n)) if with_u else None
        ns = np.zeros(steps) if timing else None
        ks = _dvec(k_spec) if k_spec is not None else None
        code = L.fe_run(int(steps), ks, rec.ctypes.data_as(C.POINTER(C.c_double)),
                        u.ctypes.data_as(C.POINTER(C.c_double)) if with_u else None,
                        ns.ctypes.data_as(C.POINTER(C.c_double)) if timing else None)
        if code != 0:
            raise FeError(f"run failed: {L.rths_status_str(code).decode()}", code)
        out = {"rec": rec[:, :nrec]}
        if with_u:
            out["u"] = u
        if timing:
            out["ns"] = ns
        return out
