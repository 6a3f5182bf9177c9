# A lab's openseespy model of a 3-story 2-bay steel moment frame with beam-end hinges
# (the kind of script issue 14's import must take unchanged).  Units: SI.
import math

import openseespy.opensees as ops

ops.wipe()
ops.model('basic', '-ndm', 2, '-ndf', 3)

H, L, nst, nbay = 3.5, 6.0, 3, 2
m_node, J = 2.0e4, 50.0
E = 200e9
Ac, Ic = 1.5e-2, 5.0e-4
Ab, Ib = 1.0e-2, 3.5e-4


def tag(fl, ln):
    return 100 * fl + ln + 1


for fl in range(nst + 1):
    for ln in range(nbay + 1):
        ops.node(tag(fl, ln), ln * L, fl * H)
        if fl == 0:
            ops.fix(tag(fl, ln), 1, 1, 1)
        else:
            ops.mass(tag(fl, ln), m_node, m_node, J)

ops.geomTransf('PDelta', 1)
ops.geomTransf('Linear', 2)
My = 0.6 * 345e6 * Ib / 0.2
ops.uniaxialMaterial('Steel01', 1, My, 20 * 6 * E * Ib / L, 0.02)

et = 1
for fl in range(1, nst + 1):
    for ln in range(nbay + 1):
        ops.element('elasticBeamColumn', et, tag(fl - 1, ln), tag(fl, ln), Ac, E, Ic, 1)
        et += 1
for fl in range(1, nst + 1):
    for b in range(nbay):
        hs = []
        for cn, side in ((tag(fl, b), 1), (tag(fl, b + 1), 2)):
            hn = 1000 + 10 * cn + side
            x, y = ops.nodeCoord(cn)
            ops.node(hn, x, y)
            ops.mass(hn, 0.0, 0.0, J / 10)
            ops.equalDOF(cn, hn, 1, 2)
            ops.element('zeroLength', et, cn, hn, '-mat', 1, '-dir', 3)
            et += 1
            hs.append(hn)
        ops.element('elasticBeamColumn', et, hs[0], hs[1], Ab, E, Ib, 2)
        et += 1

# Rayleigh with the initial stiffness at 2 % in modes 1 and 3 (from eigen)
lam = ops.eigen('-fullGenLapack', 3)
w1, w3 = math.sqrt(lam[0]), math.sqrt(lam[2])
zeta = 0.02
ops.rayleigh(2 * zeta * w1 * w3 / (w1 + w3), 0.0, 2 * zeta / (w1 + w3), 0.0)

# gravity on the columns, constant during the earthquake (no static analysis here)
ops.timeSeries('Constant', 2)
ops.pattern('Plain', 2, 2)
for fl in range(1, nst + 1):
    for ln in range(nbay + 1):
        ops.load(tag(fl, ln), 0.0, -3.0e5, 0.0)

ops.timeSeries('Path', 1, '-dt', 0.01, '-filePath', 'elcentro_g.txt', '-factor', 9.80665)
ops.pattern('UniformExcitation', 1, 1, '-accel', 1)

ops.recorder('Node', '-file', 'roof.out', '-time', '-precision', 16, '-node', tag(nst, 0), '-dof', 1, 'disp')
ops.recorder('Element', '-file', 'hinge.out', '-precision', 16, '-ele', 3 * 3 + 1, 'deformation')
ops.recorder('Node', '-file', 'base.out', '-precision', 16, '-node', tag(0, 0), tag(0, 1), tag(0, 2), '-dof', 1, 'reaction')

ops.constraints('Transformation')
ops.numberer('Plain')
ops.system('FullGeneral')
ops.algorithm('Linear')
ops.integrator('KRAlphaExplicit', 0.8)
ops.analysis('Transient')
for _ in range(800):
    ops.analyze(1, 0.01)
