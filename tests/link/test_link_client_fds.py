"""A host process that opens and closes many target clients keeps its descriptors.

Found with the whole test suite in one process: each `rths.link.Target` kept its two LCM
instances (sockets and pipes, 12 descriptors) after close(), and once the process held
descriptors above 1024 the client's select() loop died: every later client heard no
heartbeat (liblcm's own udpm code uses select() too: a socket numbered above 1024 is
fatal there, so the process must not leak them).  close() now releases the LCM instances,
and the pump polls.  A long-running host (the monitor, a lab's own script) depends on it."""
from __future__ import annotations

import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from privnet import KEY, URL  # noqa: E402  the session key: the link tests run keyed

from rths.link import Target  # noqa: E402

CLIENTS = 60      # 60 x 12 leaked descriptors would be 720


def _fds() -> int:
    return len(os.listdir("/proc/self/fd"))


def test_closed_clients_release_their_descriptors_and_a_later_client_hears(target_proc):
    target_proc()
    with Target(URL, key=KEY) as t:        # warm up: liblcm and the schema loaded once
        t.status(timeout=5.0)
    before = _fds()
    for _ in range(CLIENTS):
        Target(URL, key=KEY).close()
    after = _fds()
    assert after - before <= 2, (before, after)
    with Target(URL, key=KEY) as t:        # and the next client hears the target
        assert t.status(timeout=5.0).state_name == "IDLE"
