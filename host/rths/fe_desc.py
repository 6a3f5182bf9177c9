"""The test file's [fe] section (an FE frame as the numerical substructure, docs/fe.md)
-> the fe_* configuration records of firmware/schema/records.toml.

The section is the one `rths import-opensees` writes: OpenSees tags, OpenSees parameter
order, SI units.  Large tables (nodes, fix, mass, equal_dof) are arrays of bare numbers
in SI (``units = "SI"``, the only system accepted: the quantity strings of the rest of the
test file would be unreadable at 10000 rows); scalars may be bare SI numbers too.
Tags become indices on the wire; every cross-reference is checked here (and again by the
firmware), and an error names the key, e.g. ``fe.elements[3].nodes = [12, 99]: node 99
is not in fe.nodes``.
"""
from __future__ import annotations

import math
from pathlib import Path

from . import schema
from .tomlread import Section, TestFileError

MAT = schema.S.ENUMS["fe_mat"]
ELEM = schema.S.ENUMS["fe_elem"]
TRANSF = schema.S.ENUMS["fe_transf"]
INTEG = schema.S.ENUMS["fe_integ"]
PART = schema.S.ENUMS["fe_part"]
SERIES = schema.S.ENUMS["fe_series"]
REC = schema.S.ENUMS["fe_rec"]
DO_RAYLEIGH, ORIENT, COROT = 1, 2, 4


def _num(v, where):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
        raise TestFileError(f"{where} = {v!r}: expected a finite number (SI)")
    return float(v)


def _int(v, where):
    if isinstance(v, bool) or not isinstance(v, int):
        raise TestFileError(f"{where} = {v!r}: expected an integer")
    return v


def _rows(sec: Section, k: str, width: int | None = None, default=()):
    v = sec.raw_value(k, list(default))
    if not isinstance(v, list):
        raise TestFileError(f"{sec.key(k)}: expected an array of rows")
    for i, r in enumerate(v):
        if not isinstance(r, list) or (width is not None and len(r) != width):
            raise TestFileError(f"{sec.key(k)}[{i}] = {r!r}: expected [{width} values]")
    return v


def _tables(sec: Section, k: str):
    v = sec.raw_value(k, [])
    if not isinstance(v, list) or any(not isinstance(t, dict) for t in v):
        raise TestFileError(f"{sec.key(k)}: expected an array of tables ([[{sec.key(k)}]])")
    return v


def _enum(enum, name, where):
    if name not in enum:
        raise TestFileError(f"{where} = {name!r}: expected one of {', '.join(map(repr, enum))}")
    return enum[name]


def fe_records(sec: Section, actuators: list, base: Path | None) -> dict:
    """The fe_* records (cfg dict entries) of the [fe] section; `actuators` are the test's
    [[actuator]] entries (their k_est, c_est, force_scale)."""
    units = sec.raw_value("units", "SI")
    if units != "SI":
        raise TestFileError(f"{sec.key('units')} = {units!r}: the [fe] section is written in SI "
                            "(m, N, kg, s, Pa): units = \"SI\"")
    cfg: dict = {}
    # ---- nodes ----
    nodes = _rows(sec, "nodes", 3)
    if not nodes:
        raise TestFileError(f"{sec.key('nodes')}: missing (at least one node [tag, x, y])")
    idx = {}
    for i, (t, x, y) in enumerate(nodes):
        tag = _int(t, f"{sec.key('nodes')}[{i}][0]")
        if tag in idx:
            raise TestFileError(f"{sec.key('nodes')}[{i}]: node {tag} defined twice")
        idx[tag] = len(idx)
    node_rec = [{"x": _num(x, f"{sec.key('nodes')}[{i}][1]"), "y": _num(y, f"{sec.key('nodes')}[{i}][2]"),
                 "fix": 0, "mx": 0.0, "my": 0.0, "mr": 0.0} for i, (_, x, y) in enumerate(nodes)]

    def node(t, where):
        if isinstance(t, bool) or not isinstance(t, int) or t not in idx:
            raise TestFileError(f"{where} = {t!r}: node {t!r} is not in {sec.key('nodes')}")
        return idx[t]
    for i, r in enumerate(_rows(sec, "fix", 4)):
        n = node(r[0], f"{sec.key('fix')}[{i}][0]")
        node_rec[n]["fix"] = sum((1 << k) for k in range(3) if _int(r[1 + k], f"{sec.key('fix')}[{i}]"))
    for i, r in enumerate(_rows(sec, "mass", 4)):
        n = node(r[0], f"{sec.key('mass')}[{i}][0]")
        for k, name in enumerate(("mx", "my", "mr")):
            node_rec[n][name] = _num(r[1 + k], f"{sec.key('mass')}[{i}][{1 + k}]")
    cfg["fe_node"] = node_rec
    # ---- constraints ----
    mpc = []
    for i, r in enumerate(_rows(sec, "equal_dof", 3)):
        w = f"{sec.key('equal_dof')}[{i}]"
        dofs = r[2]
        if not isinstance(dofs, list) or not dofs or any(d not in (1, 2, 3) for d in dofs):
            raise TestFileError(f"{w}[2] = {dofs!r}: expected DOFs among 1, 2, 3")
        mpc.append({"kind": 1, "retained": node(r[0], f"{w}[0]"), "constrained": node(r[1], f"{w}[1]"),
                    "dofs": sum(1 << (d - 1) for d in dofs)})
    for i, r in enumerate(_rows(sec, "rigid_diaphragm", 2)):
        w = f"{sec.key('rigid_diaphragm')}[{i}]"
        if not isinstance(r[1], list):
            raise TestFileError(f"{w}[1]: expected the list of constrained nodes")
        for c in r[1]:
            mpc.append({"kind": 2, "retained": node(r[0], f"{w}[0]"), "constrained": node(c, f"{w}[1]"),
                        "dofs": 1})
    if mpc:
        cfg["fe_mpc"] = mpc
    # ---- materials ----
    mats = {}
    mat_rec = []
    for i, m in enumerate(_tables(sec, "materials")):
        w = f"{sec.key('materials')}[{i}]"
        tag = _int(m.get("tag"), f"{w}.tag")
        if tag in mats:
            raise TestFileError(f"{w}.tag = {tag}: material {tag} defined twice")
        params = m.get("params", [])
        if not isinstance(params, list):
            raise TestFileError(f"{w}.params: expected the OpenSees parameters")
        p = [_num(x, f"{w}.params[{k}]") for k, x in enumerate(params)]
        name = m.get("type")
        if name == "Hysteretic" and len(p) in (12, 13):
            name = "Hysteretic2"
        mats[tag] = len(mats)
        mat_rec.append({"type": _enum(MAT, name, f"{w}.type"), "n": len(p), "p": p})
    if mat_rec:
        cfg["fe_material"] = mat_rec

    def mat(t, where):
        if isinstance(t, bool) or not isinstance(t, int) or t not in mats:
            raise TestFileError(f"{where} = {t!r}: material {t!r} is not in {sec.key('materials')}")
        return mats[t]
    # ---- sections ----
    secs, sec_rec, parts = {}, [], []
    for i, s in enumerate(_tables(sec, "sections")):
        w = f"{sec.key('sections')}[{i}]"
        tag = _int(s.get("tag"), f"{w}.tag")
        if s.get("type", "Fiber") != "Fiber":
            raise TestFileError(f"{w}.type = {s.get('type')!r}: only Fiber sections")
        first = len(parts)
        for k, p in enumerate(s.get("patches", [])):
            pw = f"{w}.patches[{k}]"
            co = [_num(x, f"{pw}.coords") for x in p.get("coords", [])]
            dv = p.get("divisions", [1, 1])
            parts.append({"kind": _enum(PART, p.get("kind"), f"{pw}.kind"),
                          "material": mat(p.get("material"), f"{pw}.material"),
                          "n1": _int(dv[0], f"{pw}.divisions"), "n2": _int(dv[1], f"{pw}.divisions"),
                          "area": 0.0, "v": (co + [0.0] * 8)[:8]})
        for k, p in enumerate(s.get("layers", [])):
            pw = f"{w}.layers[{k}]"
            co = [_num(x, f"{pw}.coords") for x in p.get("coords", [])]
            parts.append({"kind": _enum(PART, p.get("kind"), f"{pw}.kind"),
                          "material": mat(p.get("material"), f"{pw}.material"),
                          "n1": _int(p.get("bars"), f"{pw}.bars"), "n2": 0,
                          "area": _num(p.get("area"), f"{pw}.area"), "v": (co + [0.0] * 8)[:8]})
        for k, f in enumerate(s.get("fibers", [])):
            pw = f"{w}.fibers[{k}]"
            parts.append({"kind": PART["fiber"], "material": mat(f[3], f"{pw}[3]"), "n1": 0, "n2": 0,
                          "area": _num(f[2], f"{pw}[2]"),
                          "v": [_num(f[0], f"{pw}[0]"), _num(f[1], f"{pw}[1]")] + [0.0] * 6})
        secs[tag] = len(secs)
        sec_rec.append({"no_centroid": 1.0 if s.get("no_centroid") else 0.0, "first_part": first,
                        "n_parts": len(parts) - first})
    if sec_rec:
        cfg["fe_section"] = sec_rec
        cfg["fe_part"] = parts
    # ---- elements ----
    elems, el_rec = {}, []
    for i, e in enumerate(_tables(sec, "elements")):
        w = f"{sec.key('elements')}[{i}]"
        tag = _int(e.get("tag"), f"{w}.tag")
        if tag in elems:
            raise TestFileError(f"{w}.tag = {tag}: element {tag} defined twice")
        t = e.get("type")
        if t == "corotTruss":
            t, corot = "truss", True
        else:
            corot = bool(e.get("corotational", False))
        ns = e.get("nodes")
        if not isinstance(ns, list) or len(ns) != 2:
            raise TestFileError(f"{w}.nodes = {ns!r}: expected [node_i, node_j]")
        r = {"type": _enum(ELEM, t, f"{w}.type"), "node_i": node(ns[0], f"{w}.nodes"),
             "node_j": node(ns[1], f"{w}.nodes"), "transf": 0, "integ": 0, "n_ip": 0, "section": 0,
             "n_dir": 0, "dir": [0.0, 0.0, 0.0], "mat": [0.0, 0.0, 0.0], "flags": 0, "max_iter": 0,
             "A": 0.0, "E": 0.0, "I": 0.0, "orient": [0.0] * 4, "shear_dist": 0.5, "tol": 0.0}
        if t in ("elasticBeamColumn", "dispBeamColumn", "forceBeamColumn"):
            r["transf"] = _enum(TRANSF, e.get("transf", "Linear"), f"{w}.transf")
        if t == "elasticBeamColumn":
            r.update(A=_num(e.get("A"), f"{w}.A"), E=_num(e.get("E"), f"{w}.E"), I=_num(e.get("Iz"), f"{w}.Iz"))
        elif t in ("dispBeamColumn", "forceBeamColumn"):
            st = e.get("section")
            if st not in secs:
                raise TestFileError(f"{w}.section = {st!r}: section {st!r} is not in {sec.key('sections')}")
            r.update(section=secs[st], integ=_enum(INTEG, e.get("integration", "Legendre"), f"{w}.integration"),
                     n_ip=_int(e.get("points", 5), f"{w}.points"))
            if t == "forceBeamColumn":
                r.update(max_iter=_int(e.get("iterations", 10), f"{w}.iterations"),
                         tol=_num(e.get("tolerance", 0.0), f"{w}.tolerance"))
        elif t in ("zeroLength", "twoNodeLink"):
            ms, ds = e.get("materials", []), e.get("dirs", [])
            if not isinstance(ms, list) or not isinstance(ds, list) or len(ms) != len(ds) or not 1 <= len(ms) <= 3:
                raise TestFileError(f"{w}: materials and dirs: 1 to 3 entries each, the same number")
            if t == "zeroLength":  # OpenSees 2D: -dir 6 is the rotation, as 3
                ds = [3 if d == 6 else d for d in ds]
            r.update(n_dir=len(ds), dir=[float(_int(d, f"{w}.dirs")) for d in ds] + [0.0] * (3 - len(ds)),
                     mat=[float(mat(m, f"{w}.materials")) for m in ms] + [0.0] * (3 - len(ms)))
            if t == "twoNodeLink":
                r["shear_dist"] = _num(e.get("shear_dist", 0.5), f"{w}.shear_dist")
        elif t == "truss":
            r.update(A=_num(e.get("A"), f"{w}.A"), mat=[float(mat(e.get("material"), f"{w}.material")), 0.0, 0.0])
        flags = (DO_RAYLEIGH if e.get("do_rayleigh") else 0) | (COROT if corot else 0)
        if e.get("orient") is not None:
            o = e["orient"]
            if not isinstance(o, list) or len(o) != 4:
                raise TestFileError(f"{w}.orient = {o!r}: expected [x1, x2, yp1, yp2]")
            r["orient"] = [_num(x, f"{w}.orient") for x in o]
            flags |= ORIENT
        r["flags"] = flags
        elems[tag] = len(elems)
        el_rec.append(r)
    if el_rec:
        cfg["fe_element"] = el_rec
    # ---- damping ----
    d = sec.raw_value("damping", {})
    if not isinstance(d, dict):
        raise TestFileError(f"{sec.key('damping')}: expected {{alpha_m = .., beta_k_init = ..}}")
    unknown = set(d) - {"alpha_m", "beta_k_init"}
    if unknown:
        raise TestFileError(f"{sec.key('damping')}.{sorted(unknown)[0]}: unknown (Rayleigh with the "
                            "initial stiffness: alpha_m (1/s), beta_k_init (s))")
    # ---- time series, excitation, patterns ----
    series, ser_rec = {}, []
    for i, s in enumerate(_tables(sec, "time_series")):
        w = f"{sec.key('time_series')}[{i}]"
        tag = _int(s.get("tag"), f"{w}.tag")
        kind = _enum(SERIES, s.get("type"), f"{w}.type")
        r = {"kind": kind, "factor": _num(s.get("factor", 1.0), f"{w}.factor"),
             "t_start": _num(s.get("start_time", s.get("start", 0.0)), f"{w}.start_time"),
             "dt": 0.0, "period": 0.0, "t_end": 0.0, "shift": 0.0, "count": 0, "values": []}
        if s.get("type") == "Path":
            vals = s.get("values")
            if "file" in s:
                from .groundmotion import read_at2
                p = Path(s["file"])
                if not p.is_absolute() and base is not None:
                    p = base / p
                try:
                    g = read_at2(p)
                except Exception as ex:  # noqa: BLE001 -- said with the key
                    raise TestFileError(f"{w}.file = {s['file']!r}: {ex}") from None
                vals = [float(x) for x in g.acc]  # m/s^2
                r["dt"] = float(g.dt)
            else:
                r["dt"] = _num(s.get("dt"), f"{w}.dt")
            if not isinstance(vals, list) or len(vals) < 2:
                raise TestFileError(f"{w}.values: expected at least two values (or file = AT2 record)")
            r["values"] = [_num(x, f"{w}.values") for x in vals]
            r["count"] = len(vals)
        elif s.get("type") == "Trig":
            r.update(period=_num(s.get("period"), f"{w}.period"), t_end=_num(s.get("end"), f"{w}.end"),
                     shift=_num(s.get("shift", 0.0), f"{w}.shift"))
        series[tag] = len(series)
        ser_rec.append(r)
    if ser_rec:
        cfg["fe_series"] = ser_rec

    def ser(t, where):
        if t not in series:
            raise TestFileError(f"{where} = {t!r}: series {t!r} is not in {sec.key('time_series')}")
        return series[t]
    ex = [{"dir": _int(x.get("direction", 1), f"{sec.key('excitation')}[{i}].direction"),
           "series": ser(x.get("series"), f"{sec.key('excitation')}[{i}].series"),
           "factor": _num(x.get("factor", 1.0), f"{sec.key('excitation')}[{i}].factor")}
          for i, x in enumerate(_tables(sec, "excitation"))]
    if ex:
        cfg["fe_excite"] = ex
    pats, loads = [], []
    for i, p in enumerate(_tables(sec, "patterns")):
        w = f"{sec.key('patterns')}[{i}]"
        ls = p.get("loads", [])
        for k, ld in enumerate(ls):
            if not isinstance(ld, list) or len(ld) != 4:
                raise TestFileError(f"{w}.loads[{k}] = {ld!r}: expected [node, fx, fy, mz]")
            loads.append({"node": node(ld[0], f"{w}.loads[{k}][0]"), "fx": _num(ld[1], f"{w}.loads[{k}]"),
                          "fy": _num(ld[2], f"{w}.loads[{k}]"), "mz": _num(ld[3], f"{w}.loads[{k}]")})
        pats.append({"series": ser(p.get("series"), f"{w}.series"), "n_loads": len(ls)})
    if pats:
        cfg["fe_pattern"] = pats
    if loads:
        cfg["fe_load"] = loads
    # ---- recorders ----
    recs, names = [], []
    for i, r in enumerate(_tables(sec, "recorders")):
        w = f"{sec.key('recorders')}[{i}]"
        kind = r.get("kind")
        k = _enum(REC, kind, f"{w}.kind")
        if kind in ("node_disp", "node_vel", "node_accel", "reaction"):
            index, comp, ip = node(r.get("node"), f"{w}.node"), _int(r.get("dof", 1), f"{w}.dof") - 1, 0
        else:
            et = r.get("element")
            if et not in elems:
                raise TestFileError(f"{w}.element = {et!r}: element {et!r} is not in {sec.key('elements')}")
            index, comp = elems[et], _int(r.get("component", 1), f"{w}.component") - 1
            ip = _int(r.get("section", 1), f"{w}.section") - 1
        recs.append({"kind": k, "index": index, "comp": comp, "ip": ip})
        names.append(str(r.get("channel", f"fe.rec{i}")))
    if recs:
        cfg["fe_recorder"] = recs
    # ---- actuators: [[fe.actuators]] dofs beside [[actuator]] k_est / c_est / force_scale ----
    fa = _tables(sec, "actuators")
    if len(fa) != len(actuators):
        raise TestFileError(f"{sec.key('actuators')}: {len(fa)} entries for {len(actuators)} [[actuator]] "
                            "tables (one each, in order: dofs = [[node, dof, w], ...])")
    cfg["fe_act"] = {}
    for k, (a, act) in enumerate(zip(fa, actuators)):
        w = f"{sec.key('actuators')}[{k}]"
        terms = a.get("dofs")
        if not isinstance(terms, list) or not terms:
            raise TestFileError(f"{w}.dofs: expected [[node, dof, w], ...]")
        nd, cp, ww = [], [], []
        for q, t in enumerate(terms):
            if not isinstance(t, list) or len(t) not in (2, 3):
                raise TestFileError(f"{w}.dofs[{q}] = {t!r}: expected [node, dof] or [node, dof, w]")
            nd.append(node(t[0], f"{w}.dofs[{q}][0]"))
            dof = _int(t[1], f"{w}.dofs[{q}][1]")
            if dof not in (1, 2, 3):
                raise TestFileError(f"{w}.dofs[{q}][1] = {dof}: DOF 1 (ux), 2 (uy) or 3 (rz)")
            cp.append(dof - 1)
            ww.append(_num(t[2], f"{w}.dofs[{q}][2]") if len(t) == 3 else 1.0)
        cfg["fe_act"][k] = {"n_terms": len(nd), "node": nd, "comp": cp, "w": ww,
                            "k_est": act["k_est"], "c_est": act["c_est"], "force_scale": act["force_scale"]}
    # ---- solver ----
    sv = sec.raw_value("solver", {})
    if not isinstance(sv, dict):
        raise TestFileError(f"{sec.key('solver')}: expected a table")
    model = {"n_nodes": len(node_rec), "alpha_m": _num(d.get("alpha_m", 0.0), f"{sec.key('damping')}.alpha_m"),
             "beta_k_init": _num(d.get("beta_k_init", 0.0), f"{sec.key('damping')}.beta_k_init")}
    for key, rec_field, enum in (("ordering", "ordering", "fe_order"), ("weighting", "weighting", "fe_weighting"),
                                 ("commit", "commit", "fe_commit"), ("path", "solver", "fe_solver"),
                                 ("start", "start", "fe_start")):
        if key in sv:
            model[rec_field] = _enum(schema.S.ENUMS[enum], sv[key], f"{sec.key('solver')}.{key}")
        else:
            model[rec_field] = schema.defaults("fe_model")[rec_field]
    bad = set(sv) - {"ordering", "weighting", "commit", "path", "start"}
    if bad:
        raise TestFileError(f"{sec.key('solver')}.{sorted(bad)[0]}: unknown (ordering, weighting, commit, path, start)")
    cfg["fe_model"] = model
    # capacities (limits.h) said with the TOML key, before the schema's record-level check
    for rec, key, cap in (("fe_node", "nodes", "RTHS_FE_MAX_NODES"), ("fe_mpc", "equal_dof/rigid_diaphragm",
                          "RTHS_FE_MAX_MPC"), ("fe_material", "materials", "RTHS_FE_MAX_MATS"),
                          ("fe_section", "sections", "RTHS_FE_MAX_SECS"),
                          ("fe_part", "sections (patches, layers, fibers)", "RTHS_FE_MAX_SEC_PARTS"),
                          ("fe_element", "elements", "RTHS_FE_MAX_ELEMS"), ("fe_series", "time_series", "RTHS_FE_MAX_SERIES"),
                          ("fe_excite", "excitation", "RTHS_FE_MAX_EXCITE"), ("fe_pattern", "patterns", "RTHS_FE_MAX_PATTERNS"),
                          ("fe_load", "patterns.loads", "RTHS_FE_MAX_NODAL_LOADS"),
                          ("fe_recorder", "recorders", "RTHS_FE_MAX_RECORDERS")):
        got, lim = len(cfg.get(rec, [])), schema.LIMITS[cap]
        if got > lim:
            raise TestFileError(f"{sec.key(key)}: {got} entries, more than this build's capacity "
                                f"{cap} = {lim} (firmware/include/rths/limits.h)")
    samples = sum(r["count"] for r in cfg.get("fe_series", []))
    if samples > schema.LIMITS["RTHS_FE_MAX_SAMPLES"]:
        raise TestFileError(f"{sec.key('time_series')}: {samples} values in all, more than this build's "
                            f"capacity RTHS_FE_MAX_SAMPLES = {schema.LIMITS['RTHS_FE_MAX_SAMPLES']}")
    for k in ("nodes", "fix", "mass", "equal_dof", "rigid_diaphragm", "materials", "sections", "elements",
              "damping", "time_series", "excitation", "patterns", "recorders", "actuators", "solver", "units"):
        if sec.has(k):
            sec.raw_value(k)
    sec.finish()
    return cfg, names
