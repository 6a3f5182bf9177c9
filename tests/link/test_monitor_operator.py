"""The monitor's operator and the target's host-lost watch (docs/user-guide.md "The
control room"), with WebSocket clients standing in for the pages (the browser test is
tests/demo/test_monitor.py).

The target runs keyed (the link tests' session key, $RTHS_KEY: the monitor finds it as
every rths command does and signs its pings).  A target with --host-timeout 1 s is armed by a client that then goes away (as `rths arm`
does: no keep-alive after it exits).  While the operator's session sends its heartbeat,
the monitor pings the target and the target stays ARMED well past its timeout; when the
operator's connection closes, the pings stop and the target reports host lost (fault
event, EXTERNAL) and holds.  Without an operator (viewers only) the monitor never pings:
the target's watch fires as if no monitor were there.  A viewer that leaves changes
nothing; a viewer's command is refused and the target's state is unchanged.
"""
from __future__ import annotations

import asyncio
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from privnet import ROOT, URL  # (not `conftest`: another folder's may be imported first)
from rths.link import Target
from rths.schema import actuator_only_blob

HOST_TIMEOUT_S = 1.0
SLACK_S = 1.0                # scheduling slack on the shared 2-core VM
SAFE_EXTERNAL = 11


def _monitor(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "host"))
    p = subprocess.Popen([sys.executable, "-m", "rths.cli", "monitor", "--lcm-url", URL, "--port", "0"],
                         stdout=subprocess.PIPE, stderr=open(tmp_path / "monitor.log", "w"), text=True,
                         env=env, cwd=ROOT)
    urls = {}
    while len(urls) < 2:
        line = p.stdout.readline()
        assert line, (tmp_path / "monitor.log").read_text()
        m = re.match(r"^(viewer|operator):\s+(\S+)", line)
        if m:
            urls[m.group(1)] = m.group(2).replace("http://", "ws://").replace("/?", "/ws?")
    return p, urls


def _arm_and_leave():
    """ARM from a client that closes right after (no keep-alive from it any more)."""
    from privnet import KEY                  # the session key: the target runs keyed
    with Target(URL, key=KEY, keepalive=False) as t:
        t.status(timeout=3)
        t.upload(actuator_only_blob(4096, 60.0, 0.01, [0.001], stroke=0.1, v_max=1.0, overrun_budget=10 ** 9))
        t.load()
        t.arm()


async def _session(url, seconds, alive=True, command=None, hello=None):
    import aiohttp
    got = []
    async with aiohttp.ClientSession() as s:
        async with s.ws_connect(url) as ws:
            first = json.loads((await ws.receive()).data)
            got.append(first)
            if hello is not None:
                hello.set()
            t0 = time.monotonic()
            sent = False
            while time.monotonic() - t0 < seconds:
                if alive:
                    await ws.send_str('{"type": "alive"}')
                if command and not sent and got:
                    await ws.send_str(json.dumps({"type": "command", "cmd": command}))
                    sent = True
                try:
                    m = await asyncio.wait_for(ws.receive(), timeout=0.25)
                except asyncio.TimeoutError:
                    continue
                if m.type == aiohttp.WSMsgType.TEXT:
                    got.append(json.loads(m.data))
                elif m.type in (aiohttp.WSMsgType.CLOSED, aiohttp.WSMsgType.ERROR):
                    break
    return got


def test_operator_keeps_the_target_and_its_loss_is_host_lost(target_proc, tmp_path):
    target_proc("--host-timeout", str(HOST_TIMEOUT_S), rate=4096)
    mon, urls = _monitor(tmp_path)
    try:
        with Target(URL, keepalive=False) as watch:
            watch.status(timeout=3)
            # the operator's page is open before the ARM (as at a console), and stays 3 x
            # the timeout after it: the target stays ARMED
            import threading
            hello, box = threading.Event(), {}
            th = threading.Thread(target=lambda: box.update(
                got=asyncio.run(_session(urls["operator"], 3 * HOST_TIMEOUT_S + 1.0, hello=hello))))
            th.start()
            assert hello.wait(15)
            _arm_and_leave()
            th.join(30)
            got = box["got"]
            assert got[0]["type"] == "hello" and got[0]["role"] == "operator"
            st = watch.status()
            assert st.state_name == "ARMED" and st.fault == 0, (st.state_name, st.fault)
            assert not [f for f in watch.faults if "host lost" in f.message]
            # the operator's connection is gone: host lost within the timeout (+ slack)
            t0 = time.monotonic()
            st = watch.wait_state("HOLD", timeout=HOST_TIMEOUT_S + SLACK_S + 1.0)
            lost_after = time.monotonic() - t0
            time.sleep(0.2)
            lost = [f for f in watch.faults if "host lost" in f.message]
            assert lost and lost[0].fault == SAFE_EXTERNAL   # the event; the HOLD is the policy's command
            print(f"\nhost lost {lost_after:.2f} s after the operator's session closed "
                  f"(--host-timeout {HOST_TIMEOUT_S} s)")
    finally:
        mon.terminate()
        mon.wait(timeout=10)
    assert "operator session 1" in (tmp_path / "monitor.log").read_text()


def test_viewers_neither_keep_alive_nor_command(target_proc, tmp_path):
    target_proc("--host-timeout", str(HOST_TIMEOUT_S), rate=4096)
    mon, urls = _monitor(tmp_path)
    try:
        with Target(URL, keepalive=False) as watch:
            watch.status(timeout=3)
            _arm_and_leave()
            t0 = time.monotonic()
            got = asyncio.run(_session(urls["viewer"], HOST_TIMEOUT_S + SLACK_S + 1.0, command="abort"))
            assert got[0]["role"] == "viewer" and got[0]["commands"] == []
            ack = [m for m in got if m["type"] == "ack"]
            assert ack and ack[0]["ok"] is False and "viewers cannot command" in ack[0]["message"]
            st = watch.wait_state("HOLD", "ABORTED", timeout=max(0.1, HOST_TIMEOUT_S + SLACK_S + 1.0 - (time.monotonic() - t0)))
            assert st.state_name == "HOLD"                   # host lost's HOLD, not the viewer's ABORT
            time.sleep(0.2)
            lost = [f for f in watch.faults if "host lost" in f.message]
            assert lost and lost[0].fault == SAFE_EXTERNAL
    finally:
        mon.terminate()
        mon.wait(timeout=10)
