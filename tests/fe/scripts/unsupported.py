# A script with commands the FE model does not support (each must be listed with its line).
import openseespy.opensees as ops

ops.wipe()
ops.model('basic', '-ndm', 2, '-ndf', 3)
ops.node(1, 0.0, 0.0)
ops.node(2, 0.0, 3.0)
ops.fix(1, 1, 1, 1)
ops.mass(2, 1e3, 1e3, 1.0)
ops.uniaxialMaterial('Steel4', 1, 345e6, 200e9)                      # line 10: material
ops.geomTransf('Linear', 1)
ops.element('ElasticTimoshenkoBeam', 1, 1, 2, 200e9, 80e9, 0.01, 1e-4, 0.005, 1)  # line 12
ops.rayleigh(0.1, 0.002, 0.0, 0.0)                                    # line 13: current stiffness
ops.timeSeries('Linear', 1)
ops.pattern('Plain', 1, 1)
ops.load(2, 1e3, 0.0, 0.0)
ops.eleLoad('-ele', 1, '-type', '-beamUniform', -1e3)                 # line 17
ops.integrator('LoadControl', 0.1)
ops.analysis('Static')
ops.analyze(10)                                                        # line 20: static (note)
ops.loadConst('-time', 0.0)                                            # line 21: held constant
