"""The control room in a browser: rths-target + rths-emu run the seed 001 wall at 4096 Hz
in the private network namespace, `rths monitor` serves the page, headless Debian
Chromium (Selenium + chromedriver) opens it as a viewer, as the operator and as a second
operator, and `rths run` drives the test.

Checked (no assertion on tracking: the browser shares the 2 cores with the real-time
chain; the run's overruns and missed exchanges are printed):
  * every point the page plots equals the telemetry sample of the same sequence number
    (a Target client records the same bus), and the newest point shown is within one
    decimation interval of the newest sample the server had received;
  * the viewer's page has no command buttons; the operator's has HOLD and ABORT;
  * a second operator session is refused while the first holds the interlock (it is
    shown the refusal and stays a viewer, no buttons); a command sent from a viewer's
    session by hand is refused by the server and the target's state does not change;
  * closing the viewer's tab changes nothing; the operator's HOLD reaches the target (it
    runs keyed: the monitor signs with the session key, $RTHS_KEY, as every rths command):
    its answer says HOLD within 0.5 s of the click, and the heartbeat reports HOLD.
Screenshots go to $RTHS_MONITOR_SHOTS (make demo: runs/demo/) or the test's tmp folder.
"""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from rtchain import EMU_BIN, KEY, ROOT, TARGET_BIN, URL, inside

sys.path.insert(0, str(Path(__file__).resolve().parent))
import browser  # noqa: E402

RATE, DURATION = 4096, 8


def _scenario(tmp_path, gm_dir):
    """The chain tests' seed 001 wall (test_rt_chain.scenario) with a 1 s sensor timeout
    and no overrun limit: the browser shares the 2 cores, and late wake-ups must not end
    the run in HOLD (faults 12, 10) before the operator's HOLD is tried."""
    from test_rt_chain import scenario
    p = scenario(tmp_path, gm_dir, rate=RATE, duration=DURATION)
    text = p.read_text()
    assert "overrun_budget = 2000\n" in text
    text = text.replace("overrun_budget = 2000\n", "overrun_budget = 4294967295\n")
    p.write_text(text + f"sensor_timeout_ticks = {RATE}\n")
    return p


def _env():
    e = dict(os.environ)
    e["PYTHONPATH"] = str(ROOT / "host") + (":" + e["PYTHONPATH"] if e.get("PYTHONPATH") else "")
    return e


def start_monitor(toml, log, extra=()):
    """`rths monitor --port 0`: (process, viewer URL, operator URL)."""
    p = subprocess.Popen([sys.executable, "-m", "rths.cli", "monitor", "--lcm-url", URL, "--port", "0",
                          "--test", str(toml), *extra], stdout=subprocess.PIPE, stderr=open(log, "w"),
                         text=True, env=_env(), cwd=ROOT)
    urls = {}
    t0 = time.monotonic()
    while len(urls) < 2 and time.monotonic() - t0 < 30:
        line = p.stdout.readline()
        if not line:
            break
        m = re.match(r"^(viewer|operator):\s+(\S+)", line)
        if m:
            urls[m.group(1)] = m.group(2)
    assert len(urls) == 2, Path(log).read_text()
    return p, urls["viewer"], urls["operator"]


def wait_js(b, tab, expr, timeout=20.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        v = b.js(tab, f"return {expr};")
        if v:
            return v
        time.sleep(0.1)
    raise AssertionError(f"{tab}: {expr} not true after {timeout} s")


@pytest.fixture(scope="module")
def room(netns_holder, gm_dir, tmp_path_factory):
    why = browser.available()
    if why:
        pytest.skip(why)
    from rths.link import Target
    tmp = tmp_path_factory.mktemp("room")
    shots = Path(os.environ.get("RTHS_MONITOR_SHOTS", tmp / "shots"))
    toml = _scenario(tmp, gm_dir)
    blob = tmp / "wall.blob"
    subprocess.run([sys.executable, "-m", "rths.cli", "compile", str(toml), str(blob)], check=True,
                   env=_env(), cwd=ROOT, capture_output=True)
    name = f"rths-test-room-{os.getpid() & 0xFFFF:x}"
    procs, out = [], {"tmp": tmp, "shots": shots}
    with inside(netns_holder):
        b = None
        try:
            procs.append(subprocess.Popen([str(TARGET_BIN), "--key", str(KEY), "--rate", str(RATE), "--lcm-url", URL, "--io",
                                           f"shm:{name}", "--cpu", "0"], stdout=open(tmp / "target.log", "w"),
                                          stderr=subprocess.STDOUT))
            emu = subprocess.Popen([str(EMU_BIN), "--shm", name, "--config", str(blob), "--rate", str(RATE),
                                    "--cpu", "1", "--stats", str(tmp / "emu.json")],
                                   stdout=open(tmp / "emu.log", "w"), stderr=subprocess.STDOUT)
            procs.append(emu)
            mon, viewer, operator = start_monitor(toml, tmp / "monitor.log")
            procs.append(mon)
            out["urls"] = (viewer, operator)
            ref = Target(URL, key=KEY, keepalive=False)  # the telemetry reference
            ref.status(timeout=5)
            ref.start_recording()
            b = browser.Browser()
            b.open("viewer", viewer)
            b.open("operator", operator)
            wait_js(b, "viewer", "window.rthsMonitor && window.rthsMonitor.role")
            wait_js(b, "operator", "window.rthsMonitor && window.rthsMonitor.role")
            b.open("operator2", operator)                 # a second operator while the first holds
            wait_js(b, "operator2", "window.rthsMonitor && window.rthsMonitor.role")
            out["roles"] = {k: b.js(k, "return [rthsMonitor.role, rthsMonitor.refused];") for k in b.tabs}
            out["buttons"] = {k: b.buttons(k) for k in b.tabs}
            run = subprocess.Popen([sys.executable, "-m", "rths.cli", "run", str(toml), "--lcm-url", URL,
                                    "-o", str(tmp / "run.h5"), "--quiet"], stdout=subprocess.PIPE,
                                   stderr=subprocess.STDOUT, text=True, env=_env(), cwd=ROOT)
            ref.wait_state("RUNNING", timeout=40)
            time.sleep(1.0)                               # ~1 s of the run on the page
            st = ref.status()
            out["state_before_viewer_cmd"] = st.state_name
            # a command typed into a viewer's page by hand: the server refuses it
            out["viewer_ack"] = _viewer_command(b)
            out["state_after_viewer_cmd"] = ref.status().state_name
            b.shot("viewer", shots / "monitor-viewer.png")
            b.shot("operator2", shots / "monitor-second-operator.png")
            # a viewer's connection loss affects nothing
            b.tab("viewer").close()
            del b.tabs["viewer"]
            time.sleep(0.5)
            st = ref.status()
            out["state_after_viewer_left"] = st.state_name
            out["fault_before_hold"] = st.fault
            b.shot("operator", shots / "monitor-operator.png")
            def hold():
                n0 = b.js("operator", "return rthsMonitor.acks.length;")
                b.click("operator", "btn-hold")
                wait_js(b, "operator", f"rthsMonitor.acks.length > {n0}", timeout=10)
                return b.js("operator", "return rthsMonitor.acks[rthsMonitor.acks.length - 1];")

            out["hold_from"] = "RUNNING"
            a = hold() if st.state_name == "RUNNING" else None
            if a is None or (not a["ok"] and a.get("state") in ("HOLD", "DONE", "ABORTED")):
                # the loaded VM ended the run first (a safety trip): HOLD from ARMED instead
                # (RESET, ARM; the operator's page keeps the target's host-lost watch fed)
                st = ref.status()
                out["hold_from"] = f"ARMED (the run had ended {st.state_name}, fault {st.fault})"
                ref.request("reset", check=False)
                ref.arm()
                a = hold()
            out["hold_ack"] = a
            t0 = time.monotonic()
            ref.wait_state("HOLD", timeout=5)
            out["hold_heartbeat_s"] = time.monotonic() - t0
            time.sleep(1.5)                               # the tail reaches the page
            out["page_last"] = b.js("operator", "return [rthsMonitor.lastShown, rthsMonitor.figures];")
            out["page_buffer"] = b.js("operator", "return {seq: rthsMonitor.buffer.seq, "
                                      "xd: rthsMonitor.buffer.series['act0.target'], "
                                      "xm: rthsMonitor.buffer.series['act0.disp'], "
                                      "f: rthsMonitor.buffer.series['act0.force']};")
            b.shot("operator", shots / "monitor-operator-hold.png")
            rec = ref.stop_recording()
            out["rec"] = rec
            out["status_end"] = ref.status()
            ref.close()
            out["run_out"] = run.communicate(timeout=60)[0]
            out["run_rc"] = run.returncode
            emu.send_signal(signal.SIGTERM)
            emu.wait(timeout=10)
        finally:
            if b is not None:
                b.close()
            for p in procs:
                if p.poll() is None:
                    p.send_signal(signal.SIGTERM)
                    try:
                        p.wait(timeout=15)
                    except subprocess.TimeoutExpired:
                        p.kill()
                        p.wait()
            Path(f"/dev/shm/{name}").unlink(missing_ok=True)
    out["emu"] = json.loads((tmp / "emu.json").read_text()) if (tmp / "emu.json").exists() else {}
    out["monitor_log"] = (tmp / "monitor.log").read_text()
    return out


def _viewer_command(b):
    """Send HOLD from the viewer's session (its page has no button: by hand, through its
    own WebSocket) and return the server's answer."""
    b.js("viewer", """
      window.__ack = null;
      const q = new URLSearchParams(location.search);
      const w = new WebSocket(`ws://${location.host}/ws?token=${q.get('token')}`);
      w.onmessage = (e) => { const m = JSON.parse(e.data);
        if (m.type === 'hello') w.send(JSON.stringify({type: 'command', cmd: 'hold'}));
        if (m.type === 'ack') { window.__ack = m; w.close(); } };""")
    t0 = time.monotonic()
    while time.monotonic() - t0 < 10:
        a = b.js("viewer", "return window.__ack;")
        if a:
            return a
        time.sleep(0.1)
    return None


def test_roles_buttons_and_second_operator(room):
    assert room["roles"]["viewer"] == ["viewer", None]
    assert room["roles"]["operator"] == ["operator", None]
    role, refused = room["roles"]["operator2"]
    assert role == "viewer" and refused and "refused" in refused and "interlock" in refused, refused
    assert room["buttons"]["viewer"] == [] and room["buttons"]["operator2"] == []
    assert room["buttons"]["operator"] == ["HOLD", "ABORT"]
    a = room["viewer_ack"]
    assert a is not None and a["ok"] is False and "viewers cannot command" in a["message"], a
    assert room["state_before_viewer_cmd"] == room["state_after_viewer_cmd"] == "RUNNING" or \
        room["fault_before_hold"] != 0


def test_plotted_values_are_the_telemetry(room):
    rec = room["rec"]
    pb = room["page_buffer"]
    seq = np.asarray(pb["seq"], dtype=np.int64)
    pos = np.searchsorted(rec.seq, seq)
    ok = (pos < len(rec.seq)) & (rec.seq[np.minimum(pos, len(rec.seq) - 1)] == seq)
    assert ok.sum() >= 100, f"only {ok.sum()} plotted points are in the reference recording"
    for key, ch in (("xd", "act0.target"), ("xm", "act0.disp"), ("f", "act0.force")):
        page = np.asarray([np.nan if v is None else v for v in pb[key]], dtype=float)[ok]
        ref = rec.column(ch)[pos[ok]]
        assert np.array_equal(page, ref), (ch, np.max(np.abs(page - ref)))
    last, fig = room["page_last"]
    factor = fig["factor"]
    assert factor == 32 and abs(fig["display_hz"] - 128.0) < 1e-9     # 4096 Hz / 128 Hz
    assert last["seq"] % factor == 0
    assert 0 <= fig["last_seq"] - last["seq"] < factor, (last["seq"], fig["last_seq"])
    # the running figures count every sample
    assert fig["samples_lost"] == 0 or rec.lost > 0


def test_operator_hold_reaches_the_target(room):
    a = room["hold_ack"]
    print(f"\nHOLD from {room['hold_from']}: click -> target's answer {a['pageMs']:.0f} ms (server round trip {a.get('ms')} ms); "
          f"heartbeat HOLD after {room['hold_heartbeat_s']:.2f} s; "
          f"overruns {room['status_end'].overruns}, stale reads {room['status_end'].stale_reads}; "
          f"emu missed {room['emu'].get('missed')} skipped {room['emu'].get('skipped')} exchanges")
    assert a["ok"] is True and a["state"] == "HOLD", a
    assert a["pageMs"] < 500.0, a
    assert room["status_end"].state_name == "HOLD"
    assert "HOLD" in room["monitor_log"]


def test_screenshots_written(room):
    for n in ("monitor-viewer.png", "monitor-operator.png", "monitor-second-operator.png"):
        p = room["shots"] / n
        assert p.exists() and p.stat().st_size > 10000 and p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", p
