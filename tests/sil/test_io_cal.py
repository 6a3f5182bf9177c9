"""I/O calibration and the zeroing step before ARM on the lockstep SIL runner
(firmware/src/exec/exec_io.c, docs/lab-io.md): the SDOF test of test_faults.py.

  - calibration: [actuator.calibration] with lab units (the LVDT in mm with an offset,
    the load cell in V, the command in V); the emulated lab delivers its readings and
    takes its commands in those units (the calibration inverted, hil/sil/lab.c).  The
    run equals the uncalibrated one to rounding (1e-12 m, 1e-9 N): the conversion is
    applied on every channel, in both directions, in every tick;
  - zeroing: the emulated load cell has a 500 N offset ([emulator.actuator.sensors]
    force_offset).  Without zeroing the offset enters the model as a static force: the
    response shifts by 500 N / 100 kN/m = 5 mm.  With `zero_force = true` ARM first
    averages 256 ticks with the actuator held, logs the offset (act0.force_zero =
    500 N within 0.3 N: the noise average is 0.1 N rms / sqrt(256) = 0.006 N, but the
    actuator is held at its measured position, i.e. displaced by the reading noise of
    1 um rms from rest: 1 um x 100 kN/m = 0.1 N of true specimen force; measured here
    -0.06 N) and subtracts it: the
    response is the offset-free one to the sensor-noise level (the 256 extra ARM ticks
    shift the noise draws).
"""
import numpy as np

from test_faults import RUNNING, run

CAL = '''
[actuator.calibration]
disp = { gain = 0.001, offset = "2 mm", unit = "mm" }
force = { gain = 100.0, offset = "20 N", unit = "V" }
cmd = { gain = 400.0, offset = -1.0, unit = "V" }
'''
ZERO = '''
[actuator.calibration]
zero_force = true
zero_ticks = 256
'''
OFFSET = 'force_offset = "500 N"\n'


def running(out, k):
    return out[k][out["state"] == RUNNING]


def test_calibrated_run_equals_the_si_run():
    ref = run()
    out = run(limits=CAL)
    assert out["final_state"] == ref["final_state"] == "DONE"
    assert len(out["t"]) == len(ref["t"])
    for k, tol in (("act0.disp", 1e-12), ("act0.cmd", 1e-12), ("act0.target", 1e-12),
                   ("mon0", 1e-12), ("act0.force", 1e-9)):
        assert np.max(np.abs(out[k] - ref[k])) < tol, (k, np.max(np.abs(out[k] - ref[k])))
    assert np.max(np.abs(ref["act0.disp"])) > 0.02          # the run moves: not a trivial match
    assert (out["act0.force_zero"] == 0).all()


def test_zeroing_removes_the_load_cell_offset():
    ref = run()
    biased = run(faults=OFFSET)
    zeroed = run(limits=ZERO, faults=OFFSET)
    for o in (ref, biased, zeroed):
        assert o["final_state"] == "DONE"
    z = zeroed["act0.force_zero"]
    k = int(np.argmax(z != 0))
    assert abs(z[k] - 500.0) < 0.3, z[k]
    assert (z[k:] == z[k]).all() and (z[:k] == 0).all()     # measured once, at ARM, logged
    assert (zeroed["state"][:k + 1] != RUNNING).all()       # before START
    assert "act0.force_zero" not in ref and "act0.force_zero" not in biased  # no calibration: not sent
    n = min(len(running(ref, "mon0")), len(running(zeroed, "mon0")))
    d_biased = np.max(np.abs(running(biased, "mon0")[:n] - running(ref, "mon0")[:n]))
    d_zeroed = np.max(np.abs(running(zeroed, "mon0")[:n] - running(ref, "mon0")[:n]))
    assert d_biased > 2e-3, d_biased        # the 500 N offset moves the structure by ~5 mm
    assert d_zeroed < 5e-5, d_zeroed        # zeroed: the offset-free response, noise level
    f_err = running(zeroed, "act0.force")[:n] - running(ref, "act0.force")[:n]
    assert abs(np.mean(f_err)) < 0.5, np.mean(f_err)
