"""The emulated laboratory's I/O faults on the lockstep SIL runner (hil/include/rths_lab.h,
docs/lab-io.md): the same SDOF test as test_faults.py, fault-free and with one fault.

  - interlock (the lab's hardware E-stop chain opens for 200 ticks): HOLD with the safety
    reason INTERLOCK (14) on the very tick that reads the tripped input, ramp to hold, the
    data before it bit-identical to the fault-free run; the run never leaves HOLD;
  - io_error for 5 ticks: the backend's read fails 5 times: 5 hal errors, 5 stale periods
    (the loop's counters, rths_sil_io: the ones rths-target reports), bridged with the
    held reading (sensor timeout 64): DONE; bit-identical to the fault-free run before;
  - io_error for 100 ticks: longer than the sensor timeout: SENSOR_LOST (12) on the 65th
    failed read, 100 hal errors counted.
"""
import numpy as np

from test_faults import RATE, check_trip, fault, fault_tick, run

INTERLOCK, SENSOR_LOST = 14, 12   # rths_safe_reason (firmware/include/rths/safety.h)


def test_interlock_is_a_hold_with_its_own_reason():
    ref = run()
    out = run(faults=fault("interlock", ticks=200))
    k = check_trip(out, ref, INTERLOCK, fault_tick(out))
    assert out["tick"][k] == fault_tick(out)             # the tick that reads the input
    assert out["io"]["hal_errors"] == 0 and out["io"]["stale"] == 0
    assert (out["state"][k:] == 5).all()                  # and it stays HOLD to the end


def test_short_io_error_is_counted_and_bridged():
    ref = run()
    out = run(faults=fault("io_error", ticks=5))
    assert out["final_state"] == "DONE" and (out["fault"] == 0).all()
    io = out["io"]
    assert (io["hal_errors"], io["read_errors"], io["write_errors"], io["stale"]) == (5, 5, 0, 5)
    assert ref["io"]["hal_errors"] == 0 and ref["io"]["stale"] == 0
    assert io["ticks"] == ref["io"]["ticks"]
    n = int(np.searchsorted(out["tick"], fault_tick(out)))
    assert n > 0.5 * RATE
    for name in ("t", "act0.cmd", "act0.disp", "act0.force", "mon0"):
        assert np.array_equal(out[name][:n], ref[name][:n]), name
    # the 5 failed reads (samples n .. n+4) hold the reading of sample n-1
    d = out["act0.disp"][n - 1:n + 5]
    assert (d[1:] == d[0]).all() and out["act0.disp"][n + 5] != d[0]


def test_long_io_error_trips_sensor_lost():
    out = run(faults=fault("io_error", ticks=100))
    assert out["final_state"] == "HOLD"
    k = int(np.argmax(out["fault"] != 0))
    assert out["fault"][k] == SENSOR_LOST
    assert out["tick"][k] == fault_tick(out) + 64        # the 65th stale period in a row
    assert out["io"]["hal_errors"] == 100 and out["io"]["read_errors"] == 100
