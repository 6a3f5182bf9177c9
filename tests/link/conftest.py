"""Fixtures for the LCM link tests.

Every LCM process of these tests runs inside a private network namespace that holds
only `lo` (multicast must never leave this machine): a holder process is started
with `unshare --net` (+ `--map-root-user` when not root) running netns.sh, the
namespace is checked (different from ours, only `lo`), and this test process's main
thread joins it with setns(2) for the duration of each test; the client's LCM socket,
its receive thread and the rths-target subprocess are all created inside it.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "host"))  # this tree's rths package first
sys.path.insert(0, str(Path(__file__).resolve().parent))
import privnet  # noqa: E402  the one implementation of the private namespace

TARGET = Path(os.environ.get("RTHS_TARGET_BIN", ROOT / "build" / "bin" / "rths-target"))
URL = privnet.URL


KEY = privnet.KEY  # the session key (RTHS_KEY is set to it)


@pytest.fixture(scope="session")
def netns_holder(tmp_path_factory):
    if not TARGET.exists():
        pytest.skip("rths-target not built (make build)")
    with privnet.holder(tmp_path_factory.mktemp("netns")) as pid:
        yield pid


@pytest.fixture
def netns(netns_holder):
    """Join the private namespace (main thread) for one test, then return."""
    with privnet.inside(netns_holder):
        yield netns_holder


class TargetProc:
    """rths-target in the namespace, started with --key KEY (the session key) unless the
    arguments name a key or key=None (an unauthenticated target)."""

    def __init__(self, log: Path, *args: str, rate: float = 4096, wrap=(), key=KEY):
        keyed = key is not None and "--key" not in args
        self.args = ["--rate", str(rate), "--lcm-url", URL, "--io", "loopback",
                     *(["--key", str(key)] if keyed else []), *args]
        self.log = log
        with open(log, "w") as f:
            self.p = subprocess.Popen([*wrap, str(TARGET), *self.args], stdout=f,
                                      stderr=subprocess.STDOUT)

    def stop(self, sig=signal.SIGTERM, timeout: float = 15.0) -> int:
        if self.p.poll() is None:
            self.p.send_signal(signal.SIGCONT)
            self.p.send_signal(sig)
        try:
            self.p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.p.kill()
            self.p.wait()
        return self.p.returncode

    @property
    def output(self) -> str:
        return self.log.read_text(errors="replace")


@pytest.fixture
def target_proc(netns, tmp_path):
    procs = []

    def start(*args, rate: float = 4096, wrap=(), key=KEY):
        tp = TargetProc(tmp_path / f"target{len(procs)}.log", *args, rate=rate, wrap=wrap, key=key)
        procs.append(tp)
        return tp

    yield start
    for tp in procs:
        tp.stop(signal.SIGKILL)
        out = tp.output
        # sanitizer builds (RTHS_TARGET_BIN=build/asan/bin/rths-target) report here
        assert "AddressSanitizer" not in out and "runtime error" not in out, out


@pytest.fixture
def plain_link(netns, target_proc):
    """(an unauthenticated target, a client without key)."""
    from rths.link import Target

    tp = target_proc(key=None)
    client = Target(URL)
    try:
        client.status(timeout=3.0)
        yield tp, client
    finally:
        client.close()


@pytest.fixture
def link(netns, target_proc):
    """(target process, connected client) with the first heartbeat received."""
    from rths.link import Target

    tp = target_proc()
    client = Target(URL, key=KEY)
    try:
        client.status(timeout=3.0)
        yield tp, client
    finally:
        client.close()
