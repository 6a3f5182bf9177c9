"""The OpenSees (openseespy) side of the FE comparisons: build the model of an FE
description (the [fe] dict, docs/fe.md) with the same tags, run KRAlphaExplicit with the
settings that make OpenSees comparable (TOOLCHAIN.md "OpenSees as a reference"):
constraints Transformation, numberer Plain, system FullGeneral, algorithm Linear, the
equilibrium start by setNodeAccel, -doRayleigh as in the description, commit at u_alpha
(default) or -updateElemDisp.  Returns the same recorder histories as FeModel.run."""
import time

import numpy as np

try:
    import openseespy.opensees as ops
except Exception:  # pragma: no cover
    ops = None

INT_ARGS = {"BoucWen": {10}}


def _mat(m):
    ints = INT_ARGS.get(m["type"], set())
    args = [int(v) if i in ints else float(v) for i, v in enumerate(m["params"])]
    ops.uniaxialMaterial(m["type"], int(m["tag"]), *args)


def build(fe):
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    for r in fe["nodes"]:
        ops.node(int(r[0]), float(r[1]), float(r[2]))
    for r in fe.get("fix", []):
        ops.fix(int(r[0]), *[int(x) for x in r[1:4]])
    for r in fe.get("mass", []):
        ops.mass(int(r[0]), *[float(x) for x in r[1:4]])
    for r, c, dofs in fe.get("equal_dof", []):
        ops.equalDOF(int(r), int(c), *[int(k) for k in dofs])
    for r, cs in fe.get("rigid_diaphragm", []):  # 2D: the floor's ux (docs/fe.md)
        for c in cs:
            ops.equalDOF(int(r), int(c), 1)
    for m in fe.get("materials", []):
        _mat(m)
    for s in fe.get("sections", []):
        args = ["-noCentroid"] if s.get("no_centroid") else []
        ops.section("Fiber", int(s["tag"]), *args)
        for p in s.get("patches", []):
            ops.patch(p["kind"], int(p["material"]), *[int(x) for x in p["divisions"]],
                      *[float(x) for x in p["coords"]])
        for p in s.get("layers", []):
            ops.layer(p["kind"], int(p["material"]), int(p["bars"]), float(p["area"]),
                      *[float(x) for x in p["coords"]])
        for y, z, a, mt in s.get("fibers", []):
            ops.fiber(float(y), float(z), float(a), int(mt))
    transf = {}
    for e in fe.get("elements", []):
        tag, (i, j), t = int(e["tag"]), (int(x) for x in e["nodes"]), e["type"]
        if t in ("elasticBeamColumn", "dispBeamColumn", "forceBeamColumn"):
            tr = e.get("transf", "Linear")
            if tr not in transf:
                transf[tr] = len(transf) + 1
                ops.geomTransf(tr, transf[tr])
        if t == "elasticBeamColumn":
            ops.element(t, tag, i, j, float(e["A"]), float(e["E"]), float(e["Iz"]), transf[tr])
        elif t in ("dispBeamColumn", "forceBeamColumn"):
            itag = 1000 + tag
            ops.beamIntegration(e["integration"], itag, int(e["section"]), int(e["points"]))
            extra = []
            if t == "forceBeamColumn":
                tol = float(e.get("tolerance", 0.0))
                # ours with tol = 0 runs exactly `iterations` Newton iterations (the real-time
                # mode); OpenSees has no such mode: iterate to 1e-12 N m instead
                it = int(e["iterations"]) if tol > 0 else max(int(e["iterations"]), 50)
                extra = ["-iter", it, tol if tol > 0 else 1e-12]
            ops.element(t, tag, i, j, transf[tr], itag, *extra)
        elif t in ("zeroLength", "twoNodeLink"):
            args = ["-mat", *[int(m) for m in e["materials"]], "-dir", *[int(d) for d in e["dirs"]]]
            if e.get("orient") is not None:
                o = [float(x) for x in e["orient"]]
                args += ["-orient", o[0], o[1], 0.0, o[2], o[3], 0.0]
            if t == "twoNodeLink" and "shear_dist" in e:
                args += ["-shearDist", float(e["shear_dist"])]
            if e.get("do_rayleigh"):
                args += ["-doRayleigh", 1]
            ops.element(t, tag, i, j, *args)
        elif t in ("truss", "corotTruss"):
            name = "corotTruss" if (t == "corotTruss" or e.get("corotational")) else "Truss"
            args = ["-doRayleigh", 1] if e.get("do_rayleigh") else []
            ops.element(name, tag, i, j, float(e["A"]), int(e["material"]), *args)
        else:
            raise ValueError(f"element type {t}")
    d = fe.get("damping", {})
    if d:
        ops.rayleigh(float(d.get("alpha_m", 0.0)), 0.0, float(d.get("beta_k_init", 0.0)), 0.0)
    for s in fe.get("time_series", []):
        t, tag, fac = s["type"], int(s["tag"]), float(s.get("factor", 1.0))
        if t == "Path":
            ops.timeSeries("Path", tag, "-dt", float(s["dt"]), "-values",
                           *[float(v) for v in s["values"]], "-factor", fac,
                           "-startTime", float(s.get("start_time", 0.0)))
        elif t == "Linear":
            ops.timeSeries("Linear", tag, "-factor", fac)
        elif t == "Constant":
            ops.timeSeries("Constant", tag, "-factor", fac)
        elif t == "Trig":
            ops.timeSeries("Trig", tag, float(s["start"]), float(s["end"]), float(s["period"]),
                           "-factor", fac, "-shift", float(s.get("shift", 0.0)))
    ptag = 100
    for x in fe.get("excitation", []):
        ops.pattern("UniformExcitation", ptag, int(x["direction"]), "-accel", int(x["series"]),
                    "-fact", float(x.get("factor", 1.0)))
        ptag += 1
    for p in fe.get("patterns", []):
        ops.pattern("Plain", ptag, int(p["series"]))
        for ld in p.get("loads", []):
            ops.load(int(ld[0]), *[float(v) for v in ld[1:4]])
        ptag += 1


def record(fe):
    out = []
    need_reactions = any(r["kind"] == "reaction" for r in fe.get("recorders", []))
    if need_reactions:
        ops.reactions()
    for r in fe.get("recorders", []):
        k = r["kind"]
        if k == "node_disp":
            out.append(ops.nodeDisp(int(r["node"]), int(r["dof"])))
        elif k == "node_vel":
            out.append(ops.nodeVel(int(r["node"]), int(r["dof"])))
        elif k == "node_accel":
            out.append(ops.nodeAccel(int(r["node"]), int(r["dof"])))
        elif k == "reaction":
            out.append(ops.nodeReaction(int(r["node"]), int(r["dof"])))
        elif k == "element_force":
            out.append(ops.eleResponse(int(r["element"]), "force")[int(r.get("component", 1)) - 1])
        elif k == "element_deformation":
            out.append(ops.eleResponse(int(r["element"]), "deformation")[int(r.get("component", 1)) - 1])
        elif k == "element_basic_force":
            out.append(ops.eleResponse(int(r["element"]), "basicForce")[int(r.get("component", 1)) - 1])
        elif k in ("section_force", "section_deformation"):
            what = "force" if k == "section_force" else "deformation"
            v = ops.eleResponse(int(r["element"]), "section", int(r.get("section", 1)), what)
            out.append(v[int(r.get("component", 1)) - 1])
        else:
            raise ValueError(k)
    return out


def run(fe, steps, dt, rho, update_elem_disp=False, accel0=None, system="FullGeneral",
        timing=False, record_every=1):
    """KRAlphaExplicit(rho) for `steps` steps of dt; accel0: {(node, dof): a0} equilibrium
    start (setNodeAccel -commit).  Returns (recorders (steps, n), seconds per step)."""
    build(fe)
    if accel0:
        for (node, dof), a in accel0.items():
            ops.setNodeAccel(int(node), int(dof), float(a), "-commit")
    ops.constraints("Transformation")
    ops.numberer("Plain")
    ops.system(system)
    ops.algorithm("Linear")
    args = ["-updateElemDisp"] if update_elem_disp else []
    ops.integrator("KRAlphaExplicit", float(rho), *args)
    ops.analysis("Transient")
    rec = []
    t0 = time.perf_counter()
    for s in range(steps):
        if ops.analyze(1, float(dt)) != 0:
            raise RuntimeError(f"OpenSees analyze failed at step {s}")
        if not timing and (s % record_every == 0):
            rec.append(record(fe))
    sec = (time.perf_counter() - t0) / steps
    return np.array(rec), sec
