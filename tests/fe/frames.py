"""2D steel / RC moment frames as FE descriptions (the [fe] dict of docs/fe.md) for the
comparisons with OpenSees and the benchmarks.

frame(stories, bays, ...) -> dict with nodes on a (bays+1) x (stories+1) grid (tags
100*floor + line + 1), fixed base, lumped masses (translational on every floor node,
a rotational mass J on every node with a rotation, as OpenSees' KRAlphaExplicit needs),
columns and beams by the chosen element kinds, optional beam-end hinges (zeroLength
rotational springs between the column node and a hinge node tied by equalDOF 1 2),
Rayleigh damping with the initial stiffness, a ground motion and recorders: roof ux,
every base node's horizontal reaction (their sum is the base shear) and one
hinge / section / element history.
"""
from pathlib import Path

import numpy as np

GM_DIR = Path("/work/shared/data/ground-motions")
G = 9.80665

E_S = 200e9
FY = 345e6
COL = dict(A=1.5e-2, Iz=5.0e-4)
BEAM = dict(A=1.0e-2, Iz=3.5e-4)


def record(name="RSN6_IMPVALL.I_I-ELC180.AT2", n=None, scale=1.0):
    """(dt, values in g) of a PEER record from the shared data (a synthetic record if the
    file is missing)."""
    p = GM_DIR / name
    if p.exists():
        from rths.groundmotion import read_at2
        g = read_at2(p)
        acc, dt = np.asarray(g.acc) / g.g, g.dt  # in g
    else:  # pragma: no cover - the data folder is part of the machine set-up
        dt = 0.01
        t = np.arange(0, 20, dt)
        acc = 0.3 * np.sin(2 * np.pi * 1.3 * t) * np.exp(-0.2 * t)
    if n is not None:
        acc = acc[:n]
    # two trailing zeros: the record ends at rest, so the step where the load is first
    # evaluated past the end (OpenSees Path: 0 after the last sample) does not depend on
    # how the time was rounded
    return dt, list(scale * acc) + [0.0, 0.0]


def steel_section_fibers(d=0.4, bf=0.3, tw=0.012, tf=0.02, mat=10, nf_web=8, nf_fl=2):
    """A wide-flange section as fiber patches (y along the depth)."""
    hw = d / 2 - tf
    return {"patches": [
        {"kind": "rect", "material": mat, "divisions": [nf_fl, 1], "coords": [hw, -bf / 2, d / 2, bf / 2]},
        {"kind": "rect", "material": mat, "divisions": [nf_web, 1], "coords": [-hw, -tw / 2, hw, tw / 2]},
        {"kind": "rect", "material": mat, "divisions": [nf_fl, 1], "coords": [-d / 2, -bf / 2, -hw, bf / 2]},
    ]}


def rc_section_fibers(h=0.5, b=0.4, cover=0.04, core=11, cov=12, steel=13, bar_area=5.1e-4,
                      n_core=8, n_cover=2):
    yc, zc = h / 2 - cover, b / 2 - cover
    return {
        "patches": [
            {"kind": "rect", "material": core, "divisions": [n_core, 1], "coords": [-yc, -zc, yc, zc]},
            {"kind": "rect", "material": cov, "divisions": [n_cover, 1], "coords": [yc, -b / 2, h / 2, b / 2]},
            {"kind": "rect", "material": cov, "divisions": [n_cover, 1], "coords": [-h / 2, -b / 2, -yc, b / 2]},
            {"kind": "quad", "material": cov, "divisions": [n_core, 1],
             "coords": [-yc, -b / 2, yc, -b / 2, yc, -zc, -yc, -zc]},
            {"kind": "quad", "material": cov, "divisions": [n_core, 1],
             "coords": [-yc, zc, yc, zc, yc, b / 2, -yc, b / 2]},
        ],
        "layers": [
            {"kind": "straight", "material": steel, "bars": 3, "area": bar_area, "coords": [yc, zc, yc, -zc]},
            {"kind": "straight", "material": steel, "bars": 3, "area": bar_area, "coords": [-yc, zc, -yc, -zc]},
        ],
    }


def frame(stories=3, bays=2, h=3.5, L=6.0, m_node=2.0e4, J=50.0, col="elastic", beam="elastic",
          col_transf="Linear", hinges=None, gravity=0.0, zeta=0.03, record_name=None,
          gm_scale=1.0, gm_steps=None, n_ip=5, fb_iter=10, rigid_floor=False, section="steel"):
    """col / beam: 'elastic' | 'disp' | 'force'; hinges: None | 'Steel01' | 'Hysteretic'
    (beam-end rotational springs); gravity: N per floor node (constant, -y)."""
    fe = {"nodes": [], "fix": [], "mass": [], "equal_dof": [], "rigid_diaphragm": [],
          "materials": [], "sections": [], "elements": [], "time_series": [],
          "excitation": [], "patterns": [], "recorders": []}

    def tag(fl, ln):
        return 100 * fl + ln + 1

    for fl in range(stories + 1):
        for ln in range(bays + 1):
            t = tag(fl, ln)
            fe["nodes"].append([t, ln * L, fl * h])
            if fl == 0:
                fe["fix"].append([t, 1, 1, 1])
            else:
                fe["mass"].append([t, m_node, m_node, J])
    # materials and sections
    if col != "elastic" or beam != "elastic":
        if section == "steel":
            fe["materials"].append({"tag": 10, "type": "Steel02",
                                    "params": [FY, E_S, 0.01, 18.0, 0.925, 0.15]})
            fe["sections"].append({"tag": 1, "type": "Fiber", **steel_section_fibers()})
        elif section == "rc":
            fe["materials"] += [
                {"tag": 11, "type": "Concrete01", "params": [-34.5e6, -0.004, -24.1e6, -0.014]},
                {"tag": 12, "type": "Concrete01", "params": [-27.6e6, -0.002, 0.0, -0.006]},
                {"tag": 13, "type": "Steel02", "params": [420e6, E_S, 0.01, 18.0, 0.925, 0.15]}]
            fe["sections"].append({"tag": 1, "type": "Fiber", **rc_section_fibers()})
        elif section == "hysteretic":
            s1, e1 = FY, FY / E_S
            fe["materials"].append({"tag": 10, "type": "Hysteretic", "params": [
                s1, e1, 1.15 * s1, 8 * e1, 1.05 * s1, 30 * e1,
                -s1, -e1, -1.15 * s1, -8 * e1, -1.05 * s1, -30 * e1, 0.8, 0.3, 0.01, 0.005, 0.2]})
            fe["sections"].append({"tag": 1, "type": "Fiber", **steel_section_fibers()})
    if hinges == "Steel01":
        k_rot = 20 * 6 * E_S * BEAM["Iz"] / L
        My = 0.6 * FY * BEAM["Iz"] / 0.2
        fe["materials"].append({"tag": 20, "type": "Steel01", "params": [My, k_rot, 0.02]})
    elif hinges == "Hysteretic":
        k_rot = 20 * 6 * E_S * BEAM["Iz"] / L
        My = 0.6 * FY * BEAM["Iz"] / 0.2
        th = My / k_rot
        fe["materials"].append({"tag": 20, "type": "Hysteretic", "params": [
            My, th, 1.2 * My, 10 * th, -My, -th, -1.2 * My, -10 * th, 0.7, 0.4, 0.0, 0.01, 0.3]})
    etag = 1
    col_tags, first_hinge = [], None

    def member(kind, i, j, sec_props, transf):
        nonlocal etag
        e = {"tag": etag, "nodes": [i, j], "transf": transf}
        if kind == "elastic":
            e.update(type="elasticBeamColumn", E=E_S, **sec_props)
        else:
            e.update(type="dispBeamColumn" if kind == "disp" else "forceBeamColumn", section=1,
                     integration="Lobatto" if kind == "force" else "Legendre", points=n_ip)
            if kind == "force":
                e.update(iterations=fb_iter, tolerance=0.0)
        fe["elements"].append(e)
        etag += 1
        return e["tag"]

    for fl in range(1, stories + 1):
        for ln in range(bays + 1):
            t = member(col, tag(fl - 1, ln), tag(fl, ln), COL, col_transf)
            if fl == 1:
                col_tags.append(t)
    for fl in range(1, stories + 1):
        for b in range(bays):
            i, j = tag(fl, b), tag(fl, b + 1)
            if hinges:
                hi, hj = 10000 + 10 * tag(fl, b) + 1, 10000 + 10 * tag(fl, b + 1) + 2
                for hn, cn in ((hi, i), (hj, j)):
                    fe["nodes"].append([hn, *fe["nodes"][[n[0] for n in fe["nodes"]].index(cn)][1:]])
                    fe["mass"].append([hn, 0.0, 0.0, J / 10])
                    fe["equal_dof"].append([cn, hn, [1, 2]])
                    fe["elements"].append({"tag": etag, "type": "zeroLength", "nodes": [cn, hn],
                                           "materials": [20], "dirs": [3]})
                    if first_hinge is None:
                        first_hinge = etag
                    etag += 1
                i, j = hi, hj
            member(beam, i, j, BEAM, "Linear")
        if rigid_floor:
            fe["rigid_diaphragm"].append([tag(fl, 0), [tag(fl, ln) for ln in range(1, bays + 1)]])
    if gravity:
        fe["time_series"].append({"tag": 2, "type": "Constant", "factor": 1.0})
        fe["patterns"].append({"tag": 2, "series": 2, "loads": [
            [tag(fl, ln), 0.0, -gravity, 0.0] for fl in range(1, stories + 1) for ln in range(bays + 1)]})
    dt, vals = record(record_name or "RSN6_IMPVALL.I_I-ELC180.AT2", gm_steps, gm_scale)
    fe["time_series"].append({"tag": 1, "type": "Path", "dt": dt, "values": vals, "factor": G})
    fe["excitation"].append({"tag": 1, "direction": 1, "series": 1, "factor": 1.0})
    # Rayleigh: zeta at 1.5 and 15 rad/s-ish bounds (initial stiffness)
    wa, wb = 2 * np.pi * 0.5, 2 * np.pi * 8.0
    fe["damping"] = {"alpha_m": 2 * zeta * wa * wb / (wa + wb), "beta_k_init": 2 * zeta / (wa + wb)}
    roof = tag(stories, 0)
    fe["recorders"].append({"channel": "roof_ux", "kind": "node_disp", "node": roof, "dof": 1})
    fe["recorders"].append({"channel": "floor1_ux", "kind": "node_disp", "node": tag(1, bays), "dof": 1})
    for ln in range(bays + 1):
        fe["recorders"].append({"channel": f"base_rx{ln}", "kind": "reaction", "node": tag(0, ln), "dof": 1})
    if first_hinge is not None:
        fe["recorders"].append({"channel": "hinge_rot", "kind": "element_deformation",
                                "element": first_hinge, "component": 1})
        fe["recorders"].append({"channel": "hinge_m", "kind": "element_basic_force",
                                "element": first_hinge, "component": 1})
    if col in ("disp", "force"):
        fe["recorders"].append({"channel": "sec_M", "kind": "section_force", "element": col_tags[0],
                                "section": 1, "component": 2})
        fe["recorders"].append({"channel": "sec_kappa", "kind": "section_deformation",
                                "element": col_tags[0], "section": 1, "component": 2})
    fe["dt_record"] = dt
    return fe


def base_shear(rec, names):
    idx = [k for k, n in enumerate(names) if n.startswith("base_rx")]
    return rec[:, idx].sum(axis=1)


def bench_frame(stories, bays, hinge_floors):
    """The frame of tests/firmware/support/fe_frame.c (bench_fe.c) as an FE description:
    elastic columns and beams, Steel01 zeroLength hinges at both beam ends of the lowest
    `hinge_floors` floors, the same masses, damping and synthetic ground motion."""
    h, L, Ib = 3.5, 6.0, 3.5e-4
    fe = {"nodes": [], "fix": [], "mass": [], "equal_dof": [], "materials": [], "elements": [],
          "time_series": [], "excitation": [], "recorders": []}
    tag = lambda fl, ln: fl * (bays + 1) + ln + 1
    for fl in range(stories + 1):
        for ln in range(bays + 1):
            fe["nodes"].append([tag(fl, ln), ln * L, fl * h])
            if fl == 0:
                fe["fix"].append([tag(fl, ln), 1, 1, 1])
            else:
                fe["mass"].append([tag(fl, ln), 2e4, 2e4, 50.0])
    fe["materials"].append({"tag": 1, "type": "Steel01",
                            "params": [0.6 * 345e6 * Ib / 0.2, 20.0 * 6.0 * 200e9 * Ib / L, 0.02]})
    et = 1
    for fl in range(1, stories + 1):
        for ln in range(bays + 1):
            fe["elements"].append({"tag": et, "type": "elasticBeamColumn",
                                   "nodes": [tag(fl - 1, ln), tag(fl, ln)], "A": 1.5e-2,
                                   "E": 200e9, "Iz": 5e-4, "transf": "Linear"})
            et += 1
    hn_tag = 100000
    for fl in range(1, stories + 1):
        for b in range(bays):
            i, j = tag(fl, b), tag(fl, b + 1)
            if fl <= hinge_floors:
                hs = []
                for cn in (i, j):
                    hn_tag += 1
                    x, y = (b + (cn == j)) * L, fl * h
                    fe["nodes"].append([hn_tag, x, y])
                    fe["mass"].append([hn_tag, 0.0, 0.0, 5.0])
                    fe["equal_dof"].append([cn, hn_tag, [1, 2]])
                    fe["elements"].append({"tag": et, "type": "zeroLength", "nodes": [cn, hn_tag],
                                           "materials": [1], "dirs": [3]})
                    et += 1
                    hs.append(hn_tag)
                i, j = hs
            fe["elements"].append({"tag": et, "type": "elasticBeamColumn", "nodes": [i, j],
                                   "A": 1.0e-2, "E": 200e9, "Iz": Ib, "transf": "Linear"})
            et += 1
    t = 0.005 * np.arange(4000)
    ag = 4.0 * np.sin(2 * np.pi * 0.9 * t) * np.exp(-0.1 * t) + 1.5 * np.sin(2 * np.pi * 3.3 * t)
    fe["time_series"].append({"tag": 1, "type": "Path", "dt": 0.005, "values": list(ag) + [0.0, 0.0]})
    fe["excitation"].append({"tag": 1, "direction": 1, "series": 1})
    fe["damping"] = {"alpha_m": 0.2, "beta_k_init": 2e-3}
    fe["recorders"].append({"channel": "roof_ux", "kind": "node_disp", "node": tag(stories, 0), "dof": 1})
    return fe


def bench_shape_near(target, min_hinges):
    """(stories, bays, hinge_floors) of bench_fe.c's shape_near(): the smallest frame of at
    least target DOF, stories round(0.65 bays) +- 1, the fewest hinge floors or one more."""
    def ndof(s, b, hf):
        return 3 * s * (b + 1) + 2 * b * min(hf, s)
    best, bd = (1, 1, 1), None
    for b in range(2, 200):
        for ds in (-1, 0, 1):
            s = int(np.floor(0.65 * b + 0.5)) + ds
            if s < 1:
                continue
            h0 = -(-min_hinges // (2 * b))
            for h in (h0, h0 + 1):
                if h > s:
                    continue
                n = ndof(s, b, h)
                if n >= target and (bd is None or n - target < bd):
                    bd, best = n - target, (s, b, h)
    return best


def bench_shape(target, min_hinges):
    """(stories, bays, hinge_floors) of bench_fe.c's shape()."""
    def ndof(s, b, hf):
        return 3 * s * (b + 1) + 2 * b * min(hf, s)
    best = 2
    for b in range(2, 400):
        s = max(1, int(np.floor(0.65 * b + 0.5)))
        hf = -(-min_hinges // (2 * b))
        if ndof(s, b, hf) > target:
            break
        best = b
    s = max(1, int(np.floor(0.65 * best + 0.5)))
    return s, best, min(-(-min_hinges // (2 * best)), s)
