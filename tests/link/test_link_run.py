"""rths-target over LCM (loopback I/O) in a private network namespace: the whole
chain, wrong-state commands, upload faults, validation, a silent target, SIGTERM."""
from __future__ import annotations

import os
import signal
import struct
import time

import numpy as np
import pytest

from rths import blob as B
from rths.schema import actuator_only_blob
from rths.link import Target, TargetTimeout, UploadError

from privnet import KEY  # noqa: E402  the session key: the link tests run keyed

URL = "udpm://239.255.76.67:7667?ttl=0"

RATE = 4096.0
E_RANGE, E_EXEC_STATE, E_EXEC_CONFIG, E_NO_CONFIG = 104, 701, 702, 703
E_CHECKSUM, E_UNSUPPORTED, E_CTL_KIND = 803, 807, 503
RUNNING, DONE, HOLD = 3, 4, 5
FILLER_TAG = 0xFFFF          # padding record: ignored by the firmware and the SIL runner
BLOB_MAX = 8 * 1024 * 1024
SILENCE_LIMIT_S = 1.0        # the host must notice a silent target within this
TIMING_SLACK_S = 0.15        # scheduling slack on top of it (shared 2-core VM)


def blob(rate=RATE, duration=10.0, v_arm=0.01, init=0.001, filler_bytes=0, check=True) -> bytes:
    # stroke +-0.1 m, command velocity limit 1 m/s, optional checks off; this shared VM
    # misses deadlines by design: tolerate them (a lab PC would not)
    b = actuator_only_blob(rate, duration, v_arm, [init], stroke=0.1, v_max=1.0,
                           overrun_budget=10 ** 9, check=check)
    if not filler_bytes:
        return b
    w = B.BlobWriter()
    for tag, payload in B.records(b):
        w.add(tag, payload)
    w.add_f64(FILLER_TAG, np.arange(filler_bytes // 8, dtype=float))
    return w.finish()


def header_crc(b: bytes) -> int:
    return struct.unpack_from("<I", b, 16)[0]


def _warm_up(t: Target) -> None:
    """One request on every inbound channel: liblcm allocates once per channel on
    the first message received there (its handler cache); never after."""
    t.ping()
    t.gains("comp_tau", [0.0])
    t.upload(blob(duration=1.0))
    t.load()


def test_full_run_10s_at_4096hz_loses_no_sample(link):
    """upload, load, arm, start, gather: 10 s at 4096 Hz = 40960 RUNNING ticks; and
    not one heap call in the target for any of it after the warm-up."""
    tp, t = link
    _warm_up(t)
    heap0 = t.status().heap_calls
    b = blob(duration=10.0, v_arm=0.01, init=0.001)  # arm ramp 0.1 s = 410 ticks
    t.start_recording()
    up = t.upload(b)
    assert up.config_id == header_crc(b)
    t.load()
    t.arm_and_start()
    rec = t.record(timeout=30.0)
    st = t.status()
    assert st.state_name == "DONE" and st.run_tick == 40960
    assert rec.lost == 0, f"gaps {rec.gaps[:10]}"
    assert rec.duplicates == 0
    state = rec.column("state")
    n_run = int((state == RUNNING).sum())
    # exec counts run_tick 1..40960; the 40960th sample already reports DONE
    assert 40959 <= n_run <= 40960
    # ARMED samples: the ramp 0.001 m at 0.01 m/s / 4096 Hz = 410 ticks (+ START latency)
    n_arm = int((state == 2).sum())
    assert n_arm >= 410
    assert st.telem_dropped == 0
    assert st.publish_errors == 0
    assert st.heap_calls == heap0, f"{st.heap_calls - heap0} heap calls after warm-up"
    # loopback: measured displacement = previous tick's command
    cmd, disp = rec.column("act0.cmd"), rec.column("act0.disp")
    assert np.allclose(disp[1:], cmd[:-1], atol=1e-15)
    print(f"\nrecorded {len(rec)} samples in {rec.batches} batches, overruns {st.overruns}, "
          f"tick mean {st.mean_tick_ns:.0f} ns worst {st.worst_tick_ns} ns, wake mean "
          f"{st.mean_wake_ns / 1e3:.1f} us worst {st.worst_wake_ns / 1e3:.0f} us, "
          f"SCHED_FIFO {st.rt_fifo}, mlockall {st.rt_mlock}")


def _expect(t: Target, cmd: str, code: int, state: str):
    a = t.request(cmd, check=False)
    assert a.code == code, f"{cmd} in {state}: got {a.code} {a.message}"
    assert a.message  # every ack carries a human message
    assert a.state_name == state, f"{cmd} changed the state to {a.state_name}"


def test_commands_in_wrong_state_are_refused_without_effect(link):
    tp, t = link
    for c in ("arm", "start", "stop", "hold", "abort", "reset", "disarm"):
        _expect(t, c, E_EXEC_STATE, "IDLE")
    _expect(t, "load", E_NO_CONFIG, "IDLE")
    _expect(t, 42, E_RANGE, "IDLE")
    assert t.status().config_id == 0

    t.upload(blob(duration=60.0))
    t.load()
    for c in ("start", "stop", "hold", "abort", "reset", "disarm"):
        _expect(t, c, E_EXEC_STATE, "CONFIGURED")
    t.arm_and_start()
    for c in ("arm", "load", "reset", "disarm", "start"):
        _expect(t, c, E_EXEC_STATE, "RUNNING")
    run_tick = t.status().run_tick
    assert run_tick > 0
    t.stop()
    for c in ("arm", "start", "stop", "hold", "abort", "disarm"):
        _expect(t, c, E_EXEC_STATE, "DONE")
    t.reset()
    assert t.status().state_name == "CONFIGURED"
    # gains: validated against the active configuration (it has no compensator)
    g = t.gains("comp_tau", [0.01])
    assert g.code == E_CTL_KIND and g.message
    assert g.state_name == "CONFIGURED"


def test_dropped_chunk_is_retried_and_a_max_size_config_goes_through(link):
    tp, t = link
    # exactly RTHS_BLOB_MAX = 8 MiB: header 24 + RUN record 8 + 48 + filler record 8 + payload
    b = blob(filler_bytes=BLOB_MAX - len(blob()) - 8)  # exactly the maximum size
    assert len(b) == BLOB_MAX                   # 256 chunks of 32 KiB
    dropped = []

    def drop_once(index, attempt):
        if index == 5 and attempt == 0:
            dropped.append(index)
            return "drop"
        return None

    up = t.upload(b, inject=drop_once)
    assert dropped == [5]
    assert up.chunks == -(-len(b) // 32768) and up.resent == 1
    assert up.config_id == header_crc(b)
    st = t.status()
    assert st.staged_id == header_crc(b) and st.config_id == 0
    t.load()
    assert t.status().config_id == header_crc(b)
    print(f"\n{len(b)} bytes in {up.chunks} chunks: {up.seconds:.2f} s")


def test_corrupted_chunk_is_rejected(link):
    tp, t = link
    b = blob(filler_bytes=100_000)              # 4 chunks
    count = -(-len(b) // 32768)
    part = bytearray(b[:32768])
    part[100] ^= 0x55
    ack = t.send_chunk(upload_id=7, index=0, count=count, chunk_size=32768, blob=b,
                       data=bytes(part), timeout=1.0)
    assert ack is not None and ack.code == E_CHECKSUM and not ack.complete
    st = t.status()
    assert st.upload_received == 0 and st.upload_id == 0     # nothing stored
    # through the client: the corrupted copy is refused, the resend is accepted
    up = t.upload(b, inject=lambda i, a: "corrupt" if (i, a) == (2, 0) else None)
    assert up.rejected == [(2, E_CHECKSUM)] and up.resent == 1
    assert up.config_id == header_crc(b)


def test_failed_validation_keeps_the_previous_configuration(link):
    tp, t = link
    good = blob(duration=5.0)
    t.upload(good)
    t.load()
    before = t.status().config_id
    assert before == header_crc(good)
    bad = blob(rate=100.0, check=False)          # rate outside [256, 20000] Hz (the host would refuse)
    with pytest.raises(UploadError) as e:
        t.upload(bad)
    assert e.value.code == E_RANGE
    st = t.status()
    assert st.config_id == before and st.staged_id == 0
    a = t.load(check=False)                      # nothing staged: refused
    assert a.code == E_NO_CONFIG
    assert t.status().config_id == before
    # a valid configuration for another rate: staged and loaded, but ARM is refused
    other = blob(rate=2048.0)
    t.upload(other)
    # a new upload replaces a staged configuration that was not loaded yet
    t.upload(blob(duration=7.0))
    assert t.status().staged_id == header_crc(blob(duration=7.0))
    t.upload(other)
    assert t.status().staged_id == header_crc(other)
    t.load()
    a = t.arm(check=False)
    assert a.code == E_EXEC_CONFIG and "rate" in a.message and a.state_name == "CONFIGURED"


def test_silent_target_is_reported_within_1s(link):
    tp, t = link
    t.status()
    os.kill(tp.p.pid, signal.SIGSTOP)
    try:
        time.sleep(0.05)
        t0 = time.monotonic()
        with pytest.raises(TargetTimeout):
            t.status(timeout=SILENCE_LIMIT_S)
        assert time.monotonic() - t0 <= SILENCE_LIMIT_S + TIMING_SLACK_S
        with pytest.raises(TargetTimeout):
            t.ping(timeout=0.2)
    finally:
        os.kill(tp.p.pid, signal.SIGCONT)
    assert t.status(timeout=2.0).state_name == "IDLE"


def test_run_convenience_short(link):
    tp, t = link
    up, rec = t.run(blob(duration=0.5, init=0.0))
    assert rec.lost == 0
    assert 2047 <= int((rec.column("state") == RUNNING).sum()) <= 2048   # 0.5 s at 4096 Hz
    assert t.status().config_id == up.config_id


def test_sigterm_while_running_holds_then_exits_0(link):
    tp, t = link
    t.upload(blob(duration=60.0, init=0.0))
    t.load()
    t.arm_and_start()
    t.wait_state("RUNNING")
    t.start_recording()
    time.sleep(0.2)
    tp.p.send_signal(signal.SIGTERM)
    assert tp.p.wait(timeout=10) == 0
    time.sleep(0.1)
    rec = t.stop_recording()
    assert rec.lost == 0
    state = rec.column("state")
    assert state[-1] == HOLD and (state == RUNNING).any()


@pytest.mark.skipif(os.geteuid() != 0, reason="needs root to drop privileges")
def test_without_rt_rights_it_runs_warns_and_says_so(target_proc):
    """As an unprivileged user SCHED_FIFO and mlockall are refused: the target still
    runs, warns on stderr and reports rt_fifo = rt_mlock = false."""
    # unkeyed: the session key belongs to root, which this unprivileged target is not
    tp = target_proc(wrap=("setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"), key=None)
    with Target(URL) as t:
        st = t.status(timeout=3.0)
        assert st.rt_fifo is False and st.rt_priority == 0
        assert st.rt_mlock is False
        assert st.tick > 0
    assert tp.stop() == 0
    out = tp.output
    assert "SCHED_FIFO refused" in out and "mlockall failed" in out


@pytest.mark.skipif(os.cpu_count() < 2, reason="needs 2 CPUs")
def test_cpu_pins_the_rt_thread_and_keeps_the_others_off(target_proc):
    tp = target_proc("--cpu", "1")
    with Target(URL, key=KEY) as t:
        assert t.status(timeout=3.0).cpu == 1
    def cpus(text: str) -> set:
        out = set()
        for part in text.split(","):
            a, _, b = part.partition("-")
            out |= set(range(int(a), int(b or a) + 1))
        return out

    allowed = {}
    for tid in os.listdir(f"/proc/{tp.p.pid}/task"):
        txt = open(f"/proc/{tp.p.pid}/task/{tid}/status").read()
        allowed[tid] = cpus(txt.split("Cpus_allowed_list:")[1].split()[0])
    rt = [tid for tid, c in allowed.items() if c == {1}]
    assert len(rt) == 1, allowed                                  # the RT thread
    assert all(1 not in c for tid, c in allowed.items() if tid not in rt), allowed
