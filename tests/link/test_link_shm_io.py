"""rths-target with --io shm:NAME: a peer process (here: this test, through mmap of
the same POSIX shared-memory object) publishes measurements that appear in the
target's telemetry, and reads the commands the target writes every tick.  Offsets
mirror rths_shm_region (firmware/include/rths/hal_shm.h) for RTHS_MAX_ACT = 8."""
from __future__ import annotations

import mmap
import os
import struct
import time
from pathlib import Path

from rths.link import Target

from privnet import KEY  # noqa: E402  the session key: the link tests run keyed

URL = "udpm://239.255.76.67:7667?ttl=0"

SIZE, CMD_SEQ, CMD, MEAS_SEQ, MEAS = 512, 64, 72, 256, 264
MAGIC = 0x31304D4853485452  # "RTHSHM01"
MAX_ACT = 8


def read_cmd_tick(m) -> int:
    """The target's command-block tick, read under its seqlock."""
    for _ in range(1000):
        a = struct.unpack_from("<Q", m, CMD_SEQ)[0]
        tick = struct.unpack_from("<Q", m, CMD)[0]
        if a % 2 == 0 and struct.unpack_from("<Q", m, CMD_SEQ)[0] == a:
            return tick
    raise AssertionError("command block never consistent")


def test_shm_backend_exchanges_with_a_peer(target_proc):
    name = f"rths-test-{os.getpid()}"
    path = Path("/dev/shm") / name
    tp = target_proc("--io", f"shm:{name}")
    try:
        t0 = time.monotonic()
        while not (path.exists() and path.stat().st_size == SIZE):
            assert time.monotonic() - t0 < 3, "target did not create the region"
            time.sleep(0.01)
        with open(path, "r+b") as f, Target(URL, key=KEY) as t:
            m = mmap.mmap(f.fileno(), SIZE)
            magic, version, size, max_act = struct.unpack_from("<QIII", m, 0)
            assert (magic, version, size, max_act) == (MAGIC, 1, SIZE, MAX_ACT)
            # peer writes one measurement (seqlock: odd while writing)
            seq = struct.unpack_from("<Q", m, MEAS_SEQ)[0]
            struct.pack_into("<Q", m, MEAS_SEQ, seq + 1)
            disp = [0.0042] + [0.0] * (MAX_ACT - 1)
            force = [123.5] + [0.0] * (MAX_ACT - 1)
            struct.pack_into(f"<Q{3 * MAX_ACT}d", m, MEAS, 7, *disp, *force, *([0.0] * MAX_ACT))
            struct.pack_into("<Q", m, MEAS_SEQ, seq + 2)
            st = t.status(timeout=3.0)
            assert st.io == f"/{name}"
            time.sleep(0.1)  # samples of the first ticks (before the write) are flushed
            t.start_recording()
            time.sleep(0.2)
            rec = t.stop_recording()
            assert len(rec) > 0 and rec.lost == 0
            # the target keeps the last complete measurement while the peer is silent
            assert (rec.column("act0.disp") == 0.0042).all()
            assert (rec.column("act0.force") == 123.5).all()
            assert t.status().stale_reads > 0
            # the target writes one command block per tick
            c1 = read_cmd_tick(m)
            time.sleep(0.05)
            c2 = read_cmd_tick(m)
            assert c2 > c1, (c1, c2)
            m.close()
    finally:
        tp.stop()
        path.unlink(missing_ok=True)
