"""Soak: a long real-time run through rths-target, recorded by the Python client.

The run (docs/faults.md, "Soak"): a 1-DOF hybrid test at 4096 Hz (mass 1000 kg, a
numerical linear spring 100 kN/m + dashpot 1000 N s/m, one actuator between ground and
DOF 1 with an emulated 100 kN/m specimen, a sine-train load over the whole run), so the
integrator, shaping and safety run every tick; I/O either `--io loopback` (measured
displacement = last command, force 0), `--io shm:NAME` with rths-emu (hil/rt/) as
the lab, or `--io udp:127.0.0.1:PORT` with rths-emu --io udp as the lab's servo
controller (optionally withholding every K-th reply: --drop-every).  Measured: heap calls of the target after initialization (status.heap_calls),
samples lost (telemetry sequence numbers), the target's VmRSS (/proc/PID/status) every
RSS_EVERY_S s, overruns and the worst tick time.

  - test_soak_15s_*: the normal-test version (15 s, loopback and shm + rths-emu): zero
    loss, flat heap, flat RSS.
  - test_overrun_budget_*: OVERRUN at exec level (this shared VM misses deadlines).
  - as a script (make soak -> tests/scripts/soak.sh, inside a private netns):
      python tests/link/test_soak.py --seconds 600 --json out.json
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "host"))

from privnet import KEY  # noqa: E402  the session key: the link tests run keyed

URL = "udpm://239.255.76.67:7667?ttl=0"
RATE = 4096.0
RSS_EVERY_S = 10.0           # RSS sample period of the soak (task: every 10 s)
RSS_FLAT_KB = 512            # allowed RSS growth over the run, kB (page-granular noise)
RUNNING = 3
OVERRUN = 10                 # rths_safe_reason OVERRUN (safety.h)

SOAK_TOML = """
[test]
name = "soak"
duration = "{seconds} s"
[rates]
tick = "4096 Hz"
[structure]
mass = ["1000 kg"]
[[element]]
type = "linear"
between = ["ground", 1]
k = "100 kN/m"
c = "1000 N*s/m"                # 5 % of critical: 2 zeta sqrt(k m)
[[actuator]]
between = ["ground", 1]
k_est = "100 kN/m"
[actuator.limits]
stroke = "0.2 m"
velocity = "2 m/s"
force = "50 kN"
[[load]]
type = "sine_train"
dof = 1
amplitude = "500 N"
period = "0.5 s"
cycles = {cycles}
[safety]
hold_velocity = "0.01 m/s"
overrun_budget = {budget}
# this shared VM stalls a process for up to ~100 ms now and then (measured: 100 ms worst
# wake-up of rths-target and rths-emu alike; SENSOR_LOST after the default 64 ticks =
# 16 ms on main too): bridge up to 1 s of a silent lab; a lab PC keeps the default
sensor_timeout_ticks = 4096
[emulator]                      # the lab of --io shm (rths-emu); ignored on loopback
seed = 1
[[emulator.actuator]]
model = "delay_lag"
delay = "1 ms"
order = 1
lag = "1 ms"
[emulator.actuator.specimen]
model = "msd"
k = "100 kN/m"
"""


def soak_blob(seconds: float, budget: int = 1_000_000_000) -> bytes:
    import tomllib
    from rths import testdesc
    d = testdesc.parse(tomllib.loads(SOAK_TOML.format(
        seconds=seconds, cycles=int(seconds / 0.5) + 1, budget=budget)))
    return testdesc.compile_blob(d)


def rss_kb(pid: int) -> int:
    for ln in open(f"/proc/{pid}/status"):
        if ln.startswith("VmRSS:"):
            return int(ln.split()[1])
    return -1


class SeqTracker:
    """Sequence-number bookkeeping of telemetry batches without keeping the samples."""

    def __init__(self):
        self.ranges = []       # (first, n)
        self.running = 0       # RUNNING samples
        self.batches = 0
        from rths.link.client import telemetry_channels
        self.state_ch = telemetry_channels().index("state")

    def add(self, batches):
        for first, ns, nc, raw in batches:
            self.ranges.append((first, ns))
            a = np.frombuffer(raw, dtype=">f8").reshape(ns, nc)
            self.running += int((a[:, self.state_ch] == RUNNING).sum())
            self.batches += 1

    def lost_dup(self, first_seq=None):
        """(lost, duplicates, span) between the first and the last sample recorded (the
        target streams every tick in every state: the run itself is checked by the
        number of RUNNING samples)."""
        r = sorted(self.ranges)
        if not r:
            return 0, 0, 0
        seen, dup, lost = 0, 0, 0
        nxt = r[0][0] if first_seq is None else first_seq
        for f, n in r:
            if f > nxt:
                lost += f - nxt
            elif f < nxt:
                dup += min(n, nxt - f)
            nxt = max(nxt, f + n)
            seen += n
        return lost, dup, nxt - r[0][0]


def _take(client):
    """Swap the client's recording buffer atomically (no batch can fall between)."""
    with client._cv:
        b, client._rec = client._rec, []
    return b or []


def _free_udp_port() -> int:
    import socket
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def soak(seconds: float, target_bin: Path, log: Path, io: str = "loopback",
         progress=None, drop_every: int = 0) -> dict:
    """Run the soak (the caller is inside a private network namespace)."""
    from rths.link import Target

    emu, shm, emu_stats, emu_io = None, None, None, None
    if io == "shm":
        shm = f"rths-soak-{os.getpid()}"
        io = emu_io = f"shm:{shm}"
    elif io == "udp":
        io = emu_io = f"udp:127.0.0.1:{_free_udp_port()}"
    if emu_io:   # the lab first: a udp peer must listen before the target sends
        cfg = log.with_suffix(".blob")
        cfg.write_bytes(soak_blob(seconds))
        emu_stats = log.with_suffix(".emu.json")
        cmd = [str(target_bin.parent / "rths-emu"), "--io", emu_io, "--config", str(cfg),
               "--rate", str(RATE), "--stats", str(emu_stats)]
        if drop_every:
            cmd += ["--drop-every", str(drop_every)]
        with open(log.with_suffix(".emu.log"), "w") as f:
            emu = subprocess.Popen(cmd, stdout=f, stderr=subprocess.STDOUT)
    with open(log, "w") as f:
        p = subprocess.Popen([str(target_bin), "--key", str(KEY), "--rate", str(RATE), "--lcm-url", URL,
                              "--io", io],
                             stdout=f, stderr=subprocess.STDOUT)
    try:
        if emu_io:
            time.sleep(0.3)
        with Target(URL, key=KEY) as t:
            t.status(timeout=3.0)
            # initialization: one request on every inbound channel and a short run
            # (liblcm allocates its handler cache on the first message of a channel)
            t.ping()
            t.gains("comp_tau", [0.0])
            t.upload(soak_blob(0.25))
            t.load()
            t.run(timeout=10.0)
            t.reset()
            b = soak_blob(seconds)
            t.upload(b)
            t.load()
            st0 = t.status()
            heap0 = st0.heap_calls
            rss, heap, emu_rss = [], [], []
            tr = SeqTracker()
            t.start_recording()
            t.arm_and_start()
            t0 = time.monotonic()
            next_rss = t0
            first_seq = None
            while True:
                now = time.monotonic()
                if now >= next_rss:
                    st = t.status()
                    rss.append((round(now - t0, 1), rss_kb(p.pid)))
                    if emu:
                        emu_rss.append((round(now - t0, 1), rss_kb(emu.pid)))
                    heap.append((round(now - t0, 1), st.heap_calls - heap0))
                    next_rss += min(RSS_EVERY_S, max(1.0, seconds / 6))
                    if progress:
                        progress(f"t={now - t0:6.1f} s state {st.state_name} run_tick {st.run_tick} "
                                 f"rss {rss[-1][1]} kB heap +{heap[-1][1]} overruns {st.overruns}")
                batches = _take(t)
                if batches and first_seq is None:
                    first_seq = min(x[0] for x in batches)
                tr.add(batches)
                st = t.last_status
                if st is not None and st.state_name in ("DONE", "HOLD", "ABORTED") and now - t0 > 1.0:
                    break
                if now - t0 > seconds + 60:
                    raise RuntimeError("soak did not finish")
                time.sleep(0.05)
            time.sleep(0.5)                           # the tail
            tr.add(_take(t))
            t.stop_recording()
            st = t.status()
            rss.append((round(time.monotonic() - t0, 1), rss_kb(p.pid)))
            heap.append((round(time.monotonic() - t0, 1), st.heap_calls - heap0))
            lost, dup, span = tr.lost_dup(first_seq)
            res = dict(
                seconds=seconds, rate_hz=RATE, io=io, final_state=st.state_name,
                run_tick=st.run_tick, expected_ticks=int(round(seconds * RATE)),
                samples=span, running_samples=tr.running, batches=tr.batches,
                lost=lost, duplicates=dup, telem_dropped=st.telem_dropped,
                publish_errors=st.publish_errors, heap_calls_after_init=st.heap_calls - heap0,
                heap=heap, rss_kb=rss, rss_first_kb=rss[0][1], rss_last_kb=rss[-1][1],
                rss_max_kb=max(r[1] for r in rss), overruns=st.overruns - st0.overruns,
                overruns_total=st.overruns, worst_tick_ns=st.worst_tick_ns,
                mean_tick_ns=st.mean_tick_ns, worst_wake_ns=st.worst_wake_ns,
                mean_wake_ns=st.mean_wake_ns, fault=st.fault, rt_fifo=st.rt_fifo,
                rt_mlock=st.rt_mlock, stale_reads=st.stale_reads, hal_errors=st.hal_errors,
                emu_rss_kb=emu_rss)
    finally:
        # the target first: every command it sent reaches the lab (udp loss accounting)
        p.send_signal(signal.SIGTERM)
        try:
            p.wait(timeout=15)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
        if emu is not None:
            emu.send_signal(signal.SIGTERM)
            try:
                emu.wait(timeout=10)
            except subprocess.TimeoutExpired:
                emu.kill()
                emu.wait()
        if shm:
            Path(f"/dev/shm/{shm}").unlink(missing_ok=True)
    if emu_stats is not None and emu_stats.exists():
        e = json.loads(emu_stats.read_text())
        res["emu"] = {k: v for k, v in e.items() if k not in ("events",)}
        if io.startswith("udp:"):
            import re
            m = re.search(r"rths-target: udp stats (\{.*\})", log.read_text())
            res["udp"] = json.loads(m.group(1)) if m else None
            last = res["udp"]["last_seq"] if res["udp"] else 0
            # injected drops whose deadline the target saw (the very last reply is never read)
            res["udp_dropped_read"] = sum(1 for s, k in e["events"] if k == "d" and s < last)
            res["udp_events_truncated"] = e["events_truncated"]
    return res


def check(res: dict) -> list[str]:
    """The soak's pass criteria; returns the failures."""
    bad = []
    if res["final_state"] != "DONE" or res["run_tick"] != res["expected_ticks"]:
        bad.append(f"run ended {res['final_state']} at run_tick {res['run_tick']} "
                   f"(expected DONE at {res['expected_ticks']})")
    if res["lost"] or res["duplicates"] or res["telem_dropped"]:
        bad.append(f"lost {res['lost']}, duplicates {res['duplicates']}, "
                   f"dropped in the ring {res['telem_dropped']}")
    if not res["expected_ticks"] - 1 <= res["running_samples"] <= res["expected_ticks"]:
        bad.append(f"{res['running_samples']} RUNNING samples recorded")
    if res["heap_calls_after_init"] != 0:
        bad.append(f"{res['heap_calls_after_init']} heap calls after initialization")
    if res["rss_max_kb"] - res["rss_first_kb"] > RSS_FLAT_KB:
        bad.append(f"RSS grew {res['rss_first_kb']} -> max {res['rss_max_kb']} kB")
    return bad


# ---------------------------------------------------------------- tests (netns: conftest)
@pytest.mark.parametrize("io", ["loopback", "shm"])
def test_soak_15s_zero_loss_flat_heap(netns, tmp_path, io):
    target = Path(os.environ.get("RTHS_TARGET_BIN", ROOT / "build" / "bin" / "rths-target"))
    if io == "shm" and not (target.parent / "rths-emu").exists():
        pytest.skip("rths-emu not built (hil/rt)")
    res = soak(15.0, target, tmp_path / "target.log", io=io)
    print("\n" + json.dumps({k: v for k, v in res.items() if k not in ("heap", "rss_kb", "emu_rss_kb")}))
    assert check(res) == []
    assert all(h == 0 for _, h in res["heap"])          # flat at every sample, not just the end


def _overrun_run(target_proc, budget: int, seconds: float = 2.0):
    from rths.link import Target
    target_proc()
    with Target(URL, key=KEY) as t:
        t.status(timeout=3.0)
        t.upload(soak_blob(seconds, budget=budget))
        t.load()
        t.arm_and_start()
        st = t.wait_state("DONE", "HOLD", "ABORTED", timeout=seconds + 10.0)
        return st


def test_overrun_budget_small_trips_overrun(target_proc):
    """This shared 2-core VM misses 4096 Hz deadlines (tens per second in the link tests);
    a budget of 0 trips on the first overrun during the run: HOLD, reason OVERRUN."""
    st = _overrun_run(target_proc, budget=0, seconds=20.0)
    if st.state_name == "DONE" and st.fault == 0:
        pytest.skip("no overrun in 20 s: this machine met every deadline")
    assert st.state_name == "HOLD" and st.fault == OVERRUN


def test_overrun_budget_huge_does_not_trip(target_proc):
    st = _overrun_run(target_proc, budget=1_000_000_000, seconds=2.0)
    assert st.state_name == "DONE" and st.fault == 0


SOAK_UDP_DROP_EVERY = 997  # a prime: drops fall on every phase of the load cycle


def test_soak_udp_reply_loss_counted_exactly(netns, tmp_path):
    """The soak, shortened (10 s), over UDP with rths-emu as the servo controller, every
    997th reply withheld while enabled: 0 telemetry samples lost, flat heap, the run
    completes, and the target counts exactly the withheld replies as lost (missed - late,
    whatever the wake-up latencies of this VM)."""
    target = Path(os.environ.get("RTHS_TARGET_BIN", ROOT / "build" / "bin" / "rths-target"))
    if not (target.parent / "rths-emu").exists():
        pytest.skip("rths-emu not built (hil/rt)")
    res = soak(10.0, target, tmp_path / "target.log", io="udp", drop_every=SOAK_UDP_DROP_EVERY)
    u, e = res["udp"], res["emu"]
    print("\n" + json.dumps({"udp": u, "emu": e, "lost": res["lost"], "final": res["final_state"]}))
    assert check(res) == []
    assert not res["udp_events_truncated"]
    assert res["udp_dropped_read"] >= int(10.0 * RATE / SOAK_UDP_DROP_EVERY)
    assert u["lost"] == res["udp_dropped_read"], (u, res["udp_dropped_read"])
    assert u["bad"] == 0 and u["foreign"] == 0 and u["send_errors"] == 0 and res["hal_errors"] == 0
    assert e["exchanges"] == u["sent"] and e["skipped"] == 0       # every command reached the lab


# ---------------------------------------------------------------- script (make soak)
def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=600.0)
    ap.add_argument("--target", default=str(ROOT / "build" / "bin" / "rths-target"))
    ap.add_argument("--io", default="loopback", choices=("loopback", "shm", "udp"),
                    help="shm / udp: rths-emu (next to --target) as the lab over shared memory "
                         "or as a UDP servo controller")
    ap.add_argument("--drop-every", type=int, default=0,
                    help="udp: rths-emu withholds every K-th reply while enabled")
    ap.add_argument("--log", default="/tmp/rths-soak-target.log")
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    res = soak(a.seconds, Path(a.target), Path(a.log), io=a.io,
               progress=lambda s: print(s, file=sys.stderr, flush=True), drop_every=a.drop_every)
    res["failures"] = check(res)
    txt = json.dumps(res, indent=1)
    if a.json:
        Path(a.json).write_text(txt)
    print(txt)
    return 1 if res["failures"] else 0


if __name__ == "__main__":
    sys.exit(main())
