"""The private network namespace of every LCM test (one implementation, used by the
fixtures of tests/link and tests/demo).

Multicast must never leave this machine: a holder process is started with
`unshare --net` (+ `--map-root-user` when not root) running tests/link/netns.sh (lo up,
multicast route, refuses anything but lo), the namespace is checked (not ours, only
`lo`), and the test's main thread joins it with setns(2) for a block, so every socket
and subprocess the test creates lives in it.  udpm URLs use ttl=0.
"""
from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
URL = "udpm://239.255.76.67:7667?ttl=0"


def _session_key() -> Path:
    """The link and chain tests run keyed by default (issue 13): one key per session in
    a private folder (mode 0700), exported as RTHS_KEY so `rths` subprocesses find it;
    rths-target gets --key KEY."""
    import atexit
    import shutil
    import sys
    import tempfile
    sys.path.insert(0, str(ROOT / "host"))
    from rths import keys
    d = Path(tempfile.mkdtemp(prefix="rths-test-key-"))
    p = d / "link.key"
    keys.new_key(p)
    atexit.register(shutil.rmtree, d, True)
    return p


KEY = _session_key()
os.environ["RTHS_KEY"] = str(KEY)
CLONE_NEWNET = 0x40000000
_libc = ctypes.CDLL(None, use_errno=True)


def _setns(fd: int) -> None:
    if _libc.setns(fd, CLONE_NEWNET) != 0:
        e = ctypes.get_errno()
        raise OSError(e, os.strerror(e))


def links(prefix=()) -> list[str]:
    """Network interfaces (ip -br link), optionally through a prefix like nsenter."""
    out = subprocess.run([*prefix, "ip", "-br", "link"], capture_output=True, text=True,
                         check=True).stdout
    return [ln.split()[0] for ln in out.splitlines() if ln.strip()]


@contextlib.contextmanager
def holder(tmp_dir: Path, seconds: int = 900):
    """Start and check a namespace holder; yields its pid (pytest skip/fail otherwise)."""
    ready = Path(tmp_dir) / "ready"
    cmd = ["unshare", "--net"] + ([] if os.geteuid() == 0 else ["--map-root-user"]) + \
          ["bash", str(ROOT / "tests" / "link" / "netns.sh"), "hold", str(ready), str(seconds)]
    p = subprocess.Popen(cmd)
    try:
        t0 = time.monotonic()
        while not ready.exists():
            if p.poll() is not None:
                if p.returncode == 3:  # netns.sh saw links other than lo
                    pytest.fail("refusing: the new namespace is not private")
                pytest.skip(f"cannot create a private network namespace "
                            f"(unshare/netns.sh exit {p.returncode})")
            if time.monotonic() - t0 > 5:
                pytest.fail("namespace holder not ready after 5 s")
            time.sleep(0.01)
        if os.readlink(f"/proc/{p.pid}/ns/net") == os.readlink("/proc/self/ns/net"):
            pytest.fail("refusing: the holder shares our network namespace")
        found = links(["nsenter", f"--net=/proc/{p.pid}/ns/net"])
        if found != ["lo"]:
            pytest.fail(f"refusing: namespace has links {found}, not only lo")
        yield p.pid
    finally:
        p.send_signal(signal.SIGTERM)
        p.wait(timeout=5)


@contextlib.contextmanager
def inside(holder_pid: int):
    """Join the holder's network namespace (this thread) for the block."""
    own = os.open("/proc/thread-self/ns/net", os.O_RDONLY)
    theirs = os.open(f"/proc/{holder_pid}/ns/net", os.O_RDONLY)
    try:
        try:
            _setns(theirs)
        except OSError as e:
            pytest.skip(f"cannot join the private network namespace ({e}); run as root")
        if links() != ["lo"]:
            _setns(own)
            pytest.fail("refusing: after setns the namespace is not private")
        yield holder_pid
    finally:
        _setns(own)
        os.close(own)
        os.close(theirs)
