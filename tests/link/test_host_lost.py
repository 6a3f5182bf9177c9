"""Host lost (docs/faults.md): rths-target watches the host while ARMED/RUNNING.

Every authenticated host message refreshes the watch; the client pings every
KEEPALIVE_S s while its run is in progress.  After --host-timeout s of silence the
target publishes a fault event "host lost" and, with --host-policy hold (default),
ramps to hold (state HOLD, fault reason EXTERNAL); with continue the run goes on to
DONE and telemetry keeps flowing.  All in the private network namespace (conftest).
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np

from rths.schema import actuator_only_blob
from rths.link import Target
from rths.link.client import KEEPALIVE_S

ROOT = Path(__file__).resolve().parents[2]
from privnet import KEY  # noqa: E402  the session key: the link tests run keyed
URL = "udpm://239.255.76.67:7667?ttl=0"      # as tests/link/conftest.py (ttl=0, private netns)

RATE = 4096.0
RUNNING, DONE, HOLD = 3, 4, 5
SAFE_EXTERNAL = 11           # fault code of the "host lost" event (rths_safe_reason EXTERNAL)
HOST_TIMEOUT_S = 0.5         # --host-timeout of these tests
V_HOLD = 0.01                # m/s: [safety] hold velocity of the blob
SLACK_S = 0.5                # scheduling slack on the shared 2-core VM
TOL_RAMP = 1e-12             # m: rounding of the per-tick ramp bound


def blob(duration: float) -> bytes:
    # stroke +-0.1 m, 1 m/s; this VM overruns: tolerate them
    return actuator_only_blob(RATE, duration, V_HOLD, [0.001], stroke=0.1, v_max=1.0,
                              v_hold=V_HOLD, overrun_budget=10 ** 9)


# the host as its own process (so it can be frozen with SIGSTOP): upload, arm, start,
# then idle with the client's keep-alive running
CLIENT = textwrap.dedent("""
    import os, sys, time
    sys.path.insert(0, sys.argv[1])
    from rths.link import Target
    t = Target(sys.argv[2], key=os.environ.get("RTHS_KEY"))
    t.status(timeout=3.0)
    t.upload(open(sys.argv[3], "rb").read())
    t.load()
    t.arm_and_start()
    print("started", flush=True)
    time.sleep(60)
""")


def _start_client(tmp_path, duration: float) -> subprocess.Popen:
    bp = tmp_path / "run.blob"
    bp.write_bytes(blob(duration))
    p = subprocess.Popen([sys.executable, "-c", CLIENT, str(ROOT / "host"), URL, str(bp)],
                         stdout=subprocess.PIPE, text=True)
    line = p.stdout.readline()
    assert line.strip() == "started", line
    return p


def _host_lost_events(obs: Target) -> list:
    return [f for f in obs.faults if "host lost" in f.message]


def test_host_frozen_with_sigstop_hold_policy_ramps_to_hold(target_proc, tmp_path):
    target_proc("--host-timeout", str(HOST_TIMEOUT_S), "--host-policy", "hold")
    with Target(URL) as obs:                      # observer: never arms, sends nothing
        obs.status(timeout=3.0)
        obs.start_recording()
        host = _start_client(tmp_path, duration=30.0)
        try:
            obs.wait_state("RUNNING", timeout=5.0)
            time.sleep(1.0)                       # keep-alives hold the run beyond the timeout
            assert obs.status().state_name == "RUNNING"
            os.kill(host.pid, signal.SIGSTOP)
            t_stop = time.monotonic()
            obs.wait_state("HOLD", timeout=HOST_TIMEOUT_S + KEEPALIVE_S + SLACK_S + 2.0)
            dt_hold = time.monotonic() - t_stop
            time.sleep(0.3)
            rec = obs.stop_recording()
        finally:
            os.kill(host.pid, signal.SIGKILL)
            host.wait()
        st = obs.status()
    # the silence seen by the target is between timeout - keep-alive period and timeout + slack
    assert HOST_TIMEOUT_S - KEEPALIVE_S <= dt_hold <= HOST_TIMEOUT_S + KEEPALIVE_S + SLACK_S, dt_hold
    ev = _host_lost_events(obs)
    assert len(ev) == 1 and "policy hold" in ev[0].message, [f.message for f in obs.faults]
    assert ev[0].fault == SAFE_EXTERNAL and ev[0].state == RUNNING
    # the target holds as for an operator HOLD: exec's fault stays 0 (it records trips of
    # the filter's own checks); the event above is the record of why
    assert st.state_name == "HOLD" and st.fault == 0
    assert st.run_tick < 30.0 * RATE
    assert rec.lost == 0
    state, fault, cmd = rec.column("state"), rec.column("fault"), rec.column("act0.cmd")
    k = int(np.argmax(state == HOLD))            # first HOLD sample
    assert state[k] == HOLD and (state[:k] == RUNNING).any()
    assert (fault == 0).all()
    assert np.max(np.abs(np.diff(cmd[k - 1:]))) <= V_HOLD / RATE + TOL_RAMP


def test_host_frozen_continue_policy_runs_to_done_with_telemetry(target_proc, tmp_path):
    duration = 2.0
    target_proc("--host-timeout", str(HOST_TIMEOUT_S), "--host-policy", "continue")
    with Target(URL) as obs:
        obs.status(timeout=3.0)
        obs.start_recording()
        host = _start_client(tmp_path, duration=duration)
        try:
            os.kill(host.pid, signal.SIGSTOP)     # frozen right after START
            obs.wait_state("DONE", "HOLD", "ABORTED", timeout=duration + 5.0)
            time.sleep(0.3)
            rec = obs.stop_recording()
        finally:
            os.kill(host.pid, signal.SIGKILL)
            host.wait()
        st = obs.status()
    assert st.state_name == "DONE" and st.fault == 0
    assert st.run_tick == int(duration * RATE)
    ev = _host_lost_events(obs)
    assert len(ev) == 1 and "policy continue" in ev[0].message
    assert rec.lost == 0
    state = rec.column("state")
    assert not (state == HOLD).any()
    # every RUNNING tick was published although the host was gone (the last one reports DONE)
    assert int(duration * RATE) - 1 <= int((state == RUNNING).sum()) <= int(duration * RATE)


def test_keepalive_keeps_a_run_and_its_absence_holds_it(target_proc):
    target_proc("--host-timeout", str(HOST_TIMEOUT_S))      # default policy: hold
    with Target(URL, key=KEY) as t:                                  # keep-alive on (default)
        t.status(timeout=3.0)
        _, rec = t.run(blob(duration=3 * HOST_TIMEOUT_S), timeout=10.0)
        assert t.status().state_name == "DONE"
        assert not _host_lost_events(t)
        assert rec.lost == 0
    with Target(URL, key=KEY, keepalive=False) as t:                 # a host that stops talking
        t.status(timeout=3.0)
        t.reset()
        t.arm_and_start()
        st = t.wait_state("HOLD", "DONE", timeout=5.0)
        assert st.state_name == "HOLD"
        time.sleep(0.2)
        assert len(_host_lost_events(t)) == 1
