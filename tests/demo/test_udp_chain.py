"""The real-time chain over UDP: rths-emu --io udp:127.0.0.1:PORT plays the lab's servo
controller (the layout of firmware/include/rths/hal_udp.h, docs/lab-io.md), rths-target
--io udp:127.0.0.1:PORT sends one command datagram per tick and reads the reply at its
next tick; `rths run` uploads, arms, starts and gathers over LCM, all inside a private
network namespace (loopback only).

Scenario: the seed 001 damped wall at its 1024 Hz, 6 s, noise-free sensors (as in
test_io_emu.py: the peer steps from its own start, the SIL runner from LOAD), sensor
timeout 1 s (this VM stalls processes for up to ~100 ms: measured 99989 us worst wake-up
of the target in one run, 532 stale reads; the default 64 ticks tripped SENSOR_LOST).

Assertions:
  * clean run: DONE, every RUNNING sample (6143), 0 telemetry samples lost, no reply lost;
    the RUNNING samples are bit-identical to the lockstep SIL run when no reply missed
    its deadline while enabled (the peer is command-driven: each command is one emulator
    step, so with every reply in time the data are the lockstep ones); when one did
    (this shared VM wakes a process late now and then), the samples before the first
    affected one are identical and the rest is checked loosely;
  * injected faults, counted exactly: the peer withholds the reply to every command
    whose seq is a multiple of 101 while enabled (--drop-every) and sends 7 replies
    malformed (emulator fault io_error, 7 ticks): the target counts those 7 as malformed
    (`bad`) and exactly dropped + malformed replies as lost (missed - late), whatever
    the wake-up latencies; 0 telemetry samples lost; the 7 I/O errors are the SIL
    runner's 7 hal errors (equal on the target when they arrived in time);
  * watchdog: the target killed while RUNNING: the peer detects the silent target
    within the command's watchdog time and holds (one watchdog trip).
"""
from __future__ import annotations

import json
import re
import signal
import socket
import subprocess
import time

import numpy as np
import pytest

from rtchain import EMU_BIN, ROOT, TARGET_BIN, URL, inside, rths
from test_io_emu import DURATION, EXPECTED, IO_TICKS, RATE, SKIP_CH, scenario, with_io_error

DROP_EVERY = 101
MARGIN = 2                                     # samples before the first miss treated as affected


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def udp_stats(log: str) -> dict:
    m = re.search(r"rths-target: udp stats (\{.*\})", log)
    assert m, log
    return json.loads(m.group(1))


def _stop(p, sig=signal.SIGTERM, timeout=15):
    if p.poll() is None:
        p.send_signal(sig)
        try:
            p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def chain_run(netns_holder, tmp, toml, lab_blob, tag, drop_every=0):
    """rths-emu --io udp (lab_blob) + rths-target --io udp + `rths run toml`."""
    port = None
    with inside(netns_holder):
        port = free_port()
        spec = f"udp:127.0.0.1:{port}"
        elog = open(tmp / f"{tag}.emu.log", "w")
        emu_cmd = [str(EMU_BIN), "--io", spec, "--config", str(lab_blob), "--stats",
                   str(tmp / f"{tag}.emu.json"), "--cpu", "1"]
        if drop_every:
            emu_cmd += ["--drop-every", str(drop_every)]
        emu = subprocess.Popen(emu_cmd, stdout=elog, stderr=subprocess.STDOUT)
        tlog = open(tmp / f"{tag}.target.log", "w")
        tp = subprocess.Popen([str(TARGET_BIN), "--rate", str(RATE), "--lcm-url", URL, "--io", spec,
                               "--cpu", "0"], stdout=tlog, stderr=subprocess.STDOUT)
        try:
            time.sleep(0.3)
            run = rths("run", toml, "--lcm-url", URL, "-o", tmp / f"{tag}.h5", "--quiet", timeout=90)
        finally:
            _stop(tp)         # the target first: every command it sent reaches the peer
            _stop(emu)
    tl = (tmp / f"{tag}.target.log").read_text()
    el = (tmp / f"{tag}.emu.log").read_text()
    for log in (tl, el):
        assert "AddressSanitizer" not in log and "runtime error" not in log, log
    assert run.returncode == 0, run.stdout + run.stderr + tl + el
    return {"run": run, "h5": tmp / f"{tag}.h5", "udp": udp_stats(tl), "target_log": tl, "emu_log": el,
            "emu": json.loads((tmp / f"{tag}.emu.json").read_text())}


@pytest.fixture(scope="module")
def udp_runs(netns_holder, gm_dir, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("udp")
    toml = scenario(tmp, gm_dir)
    # this shared VM stalls a process for up to ~100 ms now and then (both ends of the
    # exchange): bridge stale periods up to 1 s instead of the default 64 ticks
    toml.write_text(toml.read_text() + "sensor_timeout_ticks = 1024\n")
    blob = tmp / "wall.blob"
    r = rths("compile", toml, blob)
    assert r.returncode == 0, r.stderr
    faulty = tmp / "wall_io_error.blob"
    r = rths("compile", with_io_error(toml), faulty)
    assert r.returncode == 0, r.stderr
    clean = chain_run(netns_holder, tmp, toml, blob, "clean")
    lossy = chain_run(netns_holder, tmp, toml, faulty, "lossy", drop_every=DROP_EVERY)
    sil = rths("sil", toml, "-o", tmp / "sil.h5")
    assert sil.returncode == 0, sil.stderr
    return {"tmp": tmp, "toml": toml, "blob": blob, "faulty": faulty, "clean": clean, "lossy": lossy}


def _complete(h5):
    from rths import runfile
    f = runfile.read(h5)
    s = f["summary"]
    assert s["final_state"] == "DONE"
    assert s["samples_received"] == s["samples_expected"] == EXPECTED
    assert s["samples_lost"] == 0 and s["gaps"] == []
    assert np.all(np.diff(f["channels"]["seq"]) == 1)
    return f


def test_udp_run_complete_and_identical_to_lockstep_sil(udp_runs):
    from rths import runfile
    c = udp_runs["clean"]
    f = _complete(c["h5"])
    u, e = c["udp"], c["emu"]
    assert f["summary"]["target_status"]["io"].startswith("udp:127.0.0.1:")
    assert u["lost"] == 0 and u["bad"] == 0 and u["foreign"] == 0 and u["send_errors"] == 0
    # (watchdog trips are possible here: this VM stalls the target longer than 20 periods
    # now and then; the peer holds until commands resume, the data are unaffected)
    assert e["dropped"] == 0 and e["skipped"] == 0 and e["bad"] == 0
    assert u["sent"] == u["last_seq"] and e["exchanges"] == u["sent"]   # every command stepped once
    rt = f["channels"]
    sl = runfile.read(udp_runs["tmp"] / "sil.h5")["channels"]
    rr, sr = rt["state"] == 3, sl["state"] == 3
    assert rr.sum() == sr.sum() == EXPECTED
    seq = rt["seq"][rr]
    first = u["first_missed_enabled"]
    # command c is written by tick c-1 (telemetry seq c-1); its missing reply is read by tick c
    n = EXPECTED if (first == 0 or first - MARGIN > seq[-1]) else \
        max(0, int(np.searchsorted(seq, first - MARGIN)))
    names = [k for k in rt if k in sl and k not in SKIP_CH and k != "seq"]
    assert "act0.disp" in names and "mon2" in names
    for k in names:
        a, b = rt[k][rr][:n], sl[k][sr][:n]
        assert np.array_equal(a, b), (k, n, np.max(np.abs(a - b)) if a.size else 0)
    print(f"\nudp: identical RUNNING samples {n} of {EXPECTED}; replies in time {u['replies']} of "
          f"{u['sent']}, missed {u['missed']} (late {u['late']}); peer turnaround mean/max "
          f"{e['oneway_mean_us']:.1f}/{e['oneway_max_us']:.1f} us, command sent -> seen mean/max "
          f"{e['age_mean_us']:.1f}/{e['age_max_us']:.1f} us; peer watchdog trips {e['watchdog_trips']}")
    if n < EXPECTED:
        # after a missed reply the run is a different (still valid) RTHS: a held reading
        # per missed reply.  Measured on this VM (load ~9 on 2 cores): 300-800 missed of
        # ~6000 enabled replies (the peer process woken > 1 ms late), tracking RMS 7 % vs
        # the SIL's 0.3 %; a sanity bound only: it stayed a tracking test (no divergence)
        from rths import indices as ix
        e_rt = ix.rms(rt["act0.target"][rr], rt["act0.disp"][rr])
        e_sl = ix.rms(sl["act0.target"][sr], sl["act0.disp"][sr])
        print(f"tracking RMS {e_rt:.2f} % (SIL {e_sl:.2f} %)")
        assert e_rt < 25.0, (e_rt, e_sl)


def test_udp_injected_reply_loss_and_io_errors_counted_exactly(udp_runs):
    from rths import sil
    c = udp_runs["lossy"]
    f = _complete(c["h5"])                     # 0 telemetry samples lost, the run completes
    u, e = c["udp"], c["emu"]
    last = u["last_seq"]
    dropped = [t for t, k in e["events"] if k == "d" and t < last]   # the last reply is never read
    corrupted = [t for t, k in e["events"] if k == "c"]
    assert not e["events_truncated"]
    assert len(dropped) == e["dropped"] - sum(1 for t, k in e["events"] if k == "d" and t >= last)
    assert len(dropped) >= int(DURATION * RATE / DROP_EVERY) - 1      # the injection happened
    assert all(t % DROP_EVERY == 0 for t in dropped)
    assert len(corrupted) == e["corrupted"] == IO_TICKS
    assert u["bad"] == IO_TICKS                                        # every malformed reply seen
    assert u["lost"] == len(dropped) + IO_TICKS, (u, len(dropped))     # exactly: missed - late
    ts = f["summary"]["target_status"]
    ref = sil.run_blob(udp_runs["faulty"].read_bytes(), duration_hint=DURATION)["io"]
    assert ref["hal_errors"] == IO_TICKS
    assert ts["hal_errors"] <= IO_TICKS and (u["late"] > 0 or ts["hal_errors"] == IO_TICKS), (ts, u)
    print(f"\nudp injected: dropped {len(dropped)}, malformed {IO_TICKS}; target lost {u['lost']} "
          f"(missed {u['missed']} - late {u['late']}), hal errors {ts['hal_errors']}")


def test_udp_watchdog_holds_on_a_silent_target(netns, tmp_path):
    """The target dies while RUNNING: the controller side notices within the watchdog."""
    from rths.link import Target
    sys_path = ROOT / "tests" / "link"
    import sys
    sys.path.insert(0, str(sys_path))
    from test_soak import soak_blob
    blob = soak_blob(30.0)
    cfg = tmp_path / "soak.blob"
    cfg.write_bytes(blob)
    port = free_port()
    spec = f"udp:127.0.0.1:{port}"
    emu = subprocess.Popen([str(EMU_BIN), "--io", spec, "--config", str(cfg), "--stats",
                            str(tmp_path / "emu.json")], stdout=open(tmp_path / "emu.log", "w"),
                           stderr=subprocess.STDOUT)
    tp = subprocess.Popen([str(TARGET_BIN), "--rate", "4096", "--lcm-url", URL, "--io",
                           f"{spec},watchdog_ms=20"], stdout=open(tmp_path / "t.log", "w"),
                          stderr=subprocess.STDOUT)
    try:
        with Target(URL) as t:
            t.status(timeout=3.0)
            t.upload(blob)
            t.load()
            t.arm_and_start()
            t.wait_state("RUNNING", timeout=5.0)
            time.sleep(0.3)
            tp.kill()                            # silent, mid-run
            tp.wait()
            t_kill = time.monotonic()
            log = tmp_path / "emu.log"
            while "holding" not in log.read_text() and time.monotonic() - t_kill < 5:
                time.sleep(0.005)
            detected = time.monotonic() - t_kill
    finally:
        _stop(tp)
        _stop(emu)
    e = json.loads((tmp_path / "emu.json").read_text())
    log = (tmp_path / "emu.log").read_text()
    # the kill is the last silence: the last event is a watchdog trip at the last command,
    # and the hold was never released (earlier trips: this VM stalls the target > 20 ms
    # now and then; each of those was released when commands resumed)
    assert e["watchdog_trips"] >= 1 and e["events"][-1][1] == "w", e
    assert e["events"][-1][0] == e["exchanges"] + e["skipped"], e
    assert log.count("holding") == log.count("commands resumed") + 1, log
    assert "watchdog: no command for 20.0 ms while enabled: holding" in log
    print(f"\nwatchdog: silent target detected after {detected * 1e3:.0f} ms (watchdog 20 ms; "
          "includes this test's polling of the log)")


def test_udp_interlock_holds_and_refuses_reset(netns, tmp_path):
    """The lab's E-stop chain opens during a run (emulator fault kind interlock, held for
    the rest of the run, sent as measurement flag bit 0): HOLD with reason INTERLOCK (14),
    RESET refused with 704 while it is set, the target stays in HOLD."""
    import sys
    import tomllib
    from rths import testdesc
    from rths.link import CommandError, Target
    sys.path.insert(0, str(ROOT / "tests" / "link"))
    from test_soak import SOAK_TOML
    text = SOAK_TOML.format(seconds=30.0, cycles=61, budget=1_000_000_000)
    text += '\n[[emulator.fault]]\nkind = "interlock"\nat = "4 s"\nticks = 10000000\n'
    blob = testdesc.compile_blob(testdesc.parse(tomllib.loads(text)))
    cfg = tmp_path / "estop.blob"
    cfg.write_bytes(blob)
    spec = f"udp:127.0.0.1:{free_port()}"
    emu = subprocess.Popen([str(EMU_BIN), "--io", spec, "--config", str(cfg), "--stats",
                            str(tmp_path / "emu.json")], stdout=open(tmp_path / "emu.log", "w"),
                           stderr=subprocess.STDOUT)
    tp = subprocess.Popen([str(TARGET_BIN), "--rate", "4096", "--lcm-url", URL, "--io", spec],
                          stdout=open(tmp_path / "t.log", "w"), stderr=subprocess.STDOUT)
    try:
        with Target(URL) as t:
            t.status(timeout=3.0)
            t.upload(blob)
            t.load()
            t.arm_and_start()     # well before the peer's tick 4 s x 4096 (it counts from the target's start)
            st = t.wait_state("HOLD", "DONE", "ABORTED", timeout=20.0)
            assert st.state_name == "HOLD" and st.fault == 14, (st.state_name, st.fault)
            with pytest.raises(CommandError) as e:
                t.reset()
            assert e.value.code == 704
            time.sleep(0.2)
            assert t.status().state_name == "HOLD"
    finally:
        _stop(tp)
        _stop(emu)
    u = udp_stats((tmp_path / "t.log").read_text())
    e = json.loads((tmp_path / "emu.json").read_text())
    assert e["interlock"] > 0 and u["interlock"] > 0


def test_udp_zeroing_measures_the_load_cell_offset(netns, tmp_path):
    """Zeroing over UDP: the controller's load cell reads 500 N at rest (emulated sensor
    offset); with [actuator.calibration] zero_force the target's ARM measures it before the
    ramp (act0.force_zero = 500 N within the held-position noise: 16 um rms x 100 kN/m),
    subtracts it, and the run completes."""
    import sys
    import tomllib
    from rths import testdesc
    from rths.link import Target
    sys.path.insert(0, str(ROOT / "tests" / "link"))
    from test_soak import SOAK_TOML
    text = SOAK_TOML.format(seconds=2.0, cycles=5, budget=1_000_000_000)
    text += ('\n[emulator.actuator.sensors]\nforce_offset = "500 N"\n'
             '\n[actuator.calibration]\nzero_force = true\nzero_ticks = 1024\n')
    blob = testdesc.compile_blob(testdesc.parse(tomllib.loads(text)))
    cfg = tmp_path / "zero.blob"
    cfg.write_bytes(blob)
    spec = f"udp:127.0.0.1:{free_port()}"
    emu = subprocess.Popen([str(EMU_BIN), "--io", spec, "--config", str(cfg)],
                           stdout=open(tmp_path / "emu.log", "w"), stderr=subprocess.STDOUT)
    tp = subprocess.Popen([str(TARGET_BIN), "--rate", "4096", "--lcm-url", URL, "--io", spec],
                          stdout=open(tmp_path / "t.log", "w"), stderr=subprocess.STDOUT)
    try:
        with Target(URL) as t:
            t.status(timeout=3.0)
            t.upload(blob)
            t.load()
            t.start_recording()
            t.arm_and_start()
            st = t.wait_state("DONE", "HOLD", "ABORTED", timeout=20.0)
            time.sleep(0.3)
            rec = t.stop_recording()
    finally:
        _stop(tp)
        _stop(emu)
    assert st.state_name == "DONE", (st.state_name, st.fault)
    z = rec.column("act0.force_zero")
    state = rec.column("state")
    assert abs(z[-1] - 500.0) < 5.0, z[-1]
    assert (z[state == 3] == z[-1]).all()                # measured before START, kept
    f = rec.column("act0.force")[state == 3]
    assert abs(np.median(f)) < 100.0                     # the offset is gone from the run
    print(f"\nudp zeroing: measured load-cell offset {z[-1]:.2f} N (true 500 N)")
