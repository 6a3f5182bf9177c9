"""Commands under a flood (issue 13 item 9, docs/faults.md "Commands under a flood").

    python tests/link/flood.py N SECONDS [GROUP PORT]   # a flooder process (inside the netns)
    measure(target_url, key, seconds, n_datagrams)      # HOLD/PING latencies under a flood

The flooder sends N junk datagrams in SECONDS, paced in 1 ms slices, to the LCM group on
the command channel: valid LCM framing (magic "LC02", a sequence number, the channel name
RTHS_COMMAND) around a 76-byte payload (the size of a command message).  Nine in ten are
random bytes (the target's in-kernel filter drops them: wrong fingerprint); one in ten is
a forged command - the right fingerprint, a random request, tail and MAC - that
passes the filter and reaches the target's authentication check: the worst case an
attacker without the key can make.  Only ever
inside the private network namespace of the tests (ttl 0, loopback).
"""
from __future__ import annotations

import os
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path

GROUP, PORT = "239.255.76.67", 7667


def flood(n: int, seconds: float, group: str = GROUP, port: int = PORT) -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
    s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "host"))
    from rths.link import _gen
    fp = _gen.load().command._get_packed_fingerprint()
    junk = [fp + os.urandom(68) if k % 10 == 0 else os.urandom(76) for k in range(640)]
    head = b"RTHS_COMMAND\0"
    t0 = time.monotonic()
    sent = 0
    slices = max(1, int(seconds * 1000))
    per = n / slices
    for k in range(slices):
        want = int((k + 1) * per)
        while sent < want:
            try:
                s.sendto(struct.pack(">II", 0x4C433032, sent & 0xFFFFFFFF) + head + junk[sent % 640],
                         (group, port))
            except (BlockingIOError, OSError):
                pass                                   # the local buffer is full: counted as sent
            sent += 1
        delay = t0 + (k + 1) / 1000.0 - time.monotonic()
        if delay > 0:
            time.sleep(delay)
    return sent


def start_flooder(n: int, seconds: float) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, str(Path(__file__).resolve()), str(n), str(seconds)],
                            stdout=subprocess.PIPE, text=True)


def percentiles(xs, ps=(50, 90, 99, 100)):
    import numpy as np
    a = np.asarray(xs, dtype=float)
    return {f"p{p}": (float(np.percentile(a, p)) if a.size else float("nan")) for p in ps}


def measure(url: str, key, blob: bytes, *, seconds: float = 20.0, n: int = 1_000_000,
            holds: int = 100, pings: int = 10) -> dict:
    """Under a flood of n datagrams in `seconds`: `holds` HOLD commands (urgent path) and
    `pings` PINGs (urgent path; and as many on the flooded main channel, reported only),
each with its ack latency (s, None = no ack within 1 s),
    while the target runs a test and the client records its telemetry."""
    from rths.link import Target
    out = {"n_datagrams": n, "seconds": seconds}
    with Target(url, key=key) as t:
        t.status(timeout=3.0)
        t.upload(blob)
        t.load()
        t.start_recording()
        t.arm_and_start()
        st0 = t.status()
        fl = start_flooder(n, seconds)
        time.sleep(min(1.0, seconds / 10))
        hold_lat, ping_lat, main_lat = [], [], []
        gap = max(0.02, (seconds * 0.8) / (holds + pings))
        for k in range(holds + pings):
            cmd = "ping" if k % max(1, (holds + pings) // max(1, pings)) == 0 and len(ping_lat) < pings \
                else "hold"
            if cmd == "hold" and len(hold_lat) >= holds:
                cmd = "ping"
            t_send = time.perf_counter()
            try:
                t.request(cmd, timeout=1.0, check=False)      # HOLD and PING: the urgent path
                lat = time.perf_counter() - t_send
            except Exception:
                lat = None
            (ping_lat if cmd == "ping" else hold_lat).append(lat)
            if cmd == "ping":                                 # the same on the flooded main channel
                m = t.command_message("ping")
                t_send = time.perf_counter()
                a = t.send_raw("RTHS_COMMAND", t.encode("RTHS_COMMAND", m), m.request_id, timeout=1.0)
                main_lat.append(None if a is None else time.perf_counter() - t_send)
            time.sleep(gap)
        sent = int(fl.communicate(timeout=seconds * 3 + 30)[0].strip() or 0)
        time.sleep(0.5)
        st1 = t.status()
        rec = t.stop_recording()
    ok_h = [x for x in hold_lat if x is not None]
    ok_p = [x for x in ping_lat if x is not None]
    out.update(sent=sent, holds=len(hold_lat), holds_acked=len(ok_h),
               holds_within_100ms=sum(x <= 0.1 for x in ok_h), hold_latency_s=percentiles(ok_h),
               pings=len(ping_lat), pings_acked=len(ok_p), ping_latency_s=percentiles(ok_p),
               main_pings=len(main_lat), main_pings_acked=sum(x is not None for x in main_lat),
               telemetry_samples=len(rec), telemetry_lost=rec.lost,
               telem_dropped=st1.telem_dropped - st0.telem_dropped,
               rejected=st1.auth_rejected - st0.auth_rejected,
               unanswered=st1.auth_unanswered - st0.auth_unanswered,
               urgent_commands=st1.urgent_commands - st0.urgent_commands, final_state=st1.state_name)
    return out


if __name__ == "__main__":
    a = sys.argv[1:]
    print(flood(int(a[0]), float(a[1]), a[2] if len(a) > 2 else GROUP, int(a[3]) if len(a) > 3 else PORT))
