"""OpenSees (openseespy) side of the comparisons: the same material on the same strain
history, point by point (testUniaxialMaterial + setStrain commits every point)."""
import numpy as np

try:
    import openseespy.opensees as ops
except Exception:  # pragma: no cover - openseespy is in the test extras
    ops = None


INT_ARGS = {"BoucWen": {10}}  # arguments OpenSees reads as integers


def mat_args(name, params):
    ints = INT_ARGS.get(name, set())
    return [int(v) if i in ints else float(v) for i, v in enumerate(params)]


def mat_run(name, params, strains, rates=None):
    ops.wipe()
    ops.uniaxialMaterial(name, 1, *mat_args(name, params))
    ops.testUniaxialMaterial(1)
    n = len(strains)
    sig, tan = np.empty(n), np.empty(n)
    for i, e in enumerate(strains):
        if rates is None:
            ops.setStrain(float(e))
        else:
            ops.setStrain(float(e), float(rates[i]))
        sig[i] = ops.getStress()
        tan[i] = ops.getTangent()
    ops.wipe()
    return sig, tan


MAT_NAMES = {1: "Elastic", 2: "ElasticPP", 3: "Steel01", 4: "Steel02", 5: "Concrete01",
             6: "Hysteretic", 7: "Hysteretic", 8: "BoucWen", 9: "SAWS", 10: "Viscous"}


def define_material(tag, mtype, params):
    name = MAT_NAMES[mtype]
    ops.uniaxialMaterial(name, tag, *mat_args(name, params))


def define_section(tag, mats, cmds, mat_tag0=100):
    """Fiber section `tag` with materials mat_tag0 + i and the same patch/layer commands
    as fe_ctypes.Section."""
    for i, (t, p) in enumerate(mats):
        define_material(mat_tag0 + i, t, p)
    ops.section("Fiber", tag)
    for c in cmds:
        if c[0] == "rect":
            ops.patch("rect", mat_tag0 + c[1], c[2], c[3], *map(float, c[4:8]))
        elif c[0] == "quad":
            ops.patch("quad", mat_tag0 + c[1], c[2], c[3], *map(float, c[4:12]))
        else:
            ops.layer("straight", mat_tag0 + c[1], c[2], float(c[3]), *map(float, c[4:8]))


def element_run(build, hist):
    """Impose the global displacements hist[k] = (ux_I, uy_I, rz_I, ux_J, uy_J, rz_J) on a
    one-element model (nodes 1 and 2, element 1 defined by build()) through sp constraints
    with Path series, a static LoadControl analysis with one step per row, and return the
    element's global resisting force (eleForce) after each step."""
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    build()
    # a spring on a separate node keeps the system of equations non-empty
    ops.node(98, 0.0, 0.0)
    ops.fix(98, 1, 1, 1)
    ops.node(99, 0.0, 0.0)
    ops.fix(99, 0, 1, 1)
    ops.uniaxialMaterial("Elastic", 9999, 1.0)
    ops.element("zeroLength", 9999, 98, 99, "-mat", 9999, "-dir", 1)
    for k in range(6):
        node, dof = (1 if k < 3 else 2), k % 3 + 1
        # (the value at the last point of a Path is 0 in OpenSees: repeat the last one)
        ops.timeSeries("Path", 100 + k, "-dt", 1.0, "-values", 0.0,
                       *[float(x) for x in hist[:, k]], float(hist[-1, k]))
        ops.pattern("Plain", 100 + k, 100 + k)
        ops.sp(node, dof, 1.0)
    ops.constraints("Transformation")
    ops.numberer("Plain")
    ops.system("FullGeneral")
    ops.test("NormDispIncr", 1e-12, 10)
    ops.algorithm("Newton")
    ops.integrator("LoadControl", 1.0)
    ops.analysis("Static")
    out = []
    for i in range(len(hist)):
        if ops.analyze(1) != 0:
            raise RuntimeError(f"OpenSees analyze failed at step {i}")
        out.append(ops.eleForce(1))
    ops.wipe()
    return np.array(out)
