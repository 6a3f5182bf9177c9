"""Channels with names on the bus (firmware/msg/channel_table.lcm, RTHS_CHANNELS).

  * the target publishes the channel table at ARM, when its configuration changes and every
    second: without a configuration the whole table, with one only the channels it uses
    (rths/telem_select.h; an actuator-only blob: t, tick, state, fault, act0.target/cmd/
    disp/force, tick_ns), and every telemetry batch carries that table's id and width;
  * the Java types (lcm-gen -j, compiled against the wheel's lcm.jar: what `rths spy`
    puts on lcm-spy's classpath) decode a captured telemetry batch and channel table to
    the same numbers and names as the Python types;
  * an lcm-logger log of a run, replayed by lcm-logplayer or by `rths replay` and
    captured by `rths record`, equals the live run file bit for bit (every sample of the
    run from ARM on, same sequence numbers, same channels);
  * `rths replay` of that log (it holds the run's LOAD, ARM and START) leaves a listening
    target IDLE with no configuration; the request channels are dropped unless asked for.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import threading
import time
import zlib
from pathlib import Path

import numpy as np
import pytest

from privnet import ROOT, URL  # (not `conftest`: another folder's may be imported first)
from rths.link import Target

def _lcm_bin() -> Path:
    """The lcm wheel's programs themselves (the .venv/bin entries are Python wrappers that
    start them as children: terminating a wrapper would leave the program running)."""
    import lcm
    return Path(lcm.__file__).resolve().parent.parent / "bin"


BIN = _lcm_bin()
ACT_ONLY = ["t", "tick", "state", "fault", "act0.target", "act0.cmd", "act0.disp", "act0.force", "tick_ns"]


def blob(rate=4096, duration=1.0):
    from rths.schema import actuator_only_blob
    return actuator_only_blob(rate, duration, 0.01, [0.001], stroke=0.1, v_max=1.0, overrun_budget=10 ** 9)


def _env():
    e = dict(os.environ)
    e["PYTHONPATH"] = str(ROOT / "host") + (":" + e["PYTHONPATH"] if e.get("PYTHONPATH") else "")
    return e


def rths(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "rths.cli", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, env=_env(), cwd=ROOT, **kw)


class Capture:
    """Raw messages of some channels (for the Java check)."""

    def __init__(self, channels):
        import lcm
        self.lc = lcm.LCM(URL)
        self.got = {c: [] for c in channels}
        for c in channels:
            self.lc.subscribe(c, lambda ch, data: self.got[ch].append(bytes(data)))
        self.stop = threading.Event()
        self.th = threading.Thread(target=self._pump, daemon=True)
        self.th.start()

    def _pump(self):
        while not self.stop.is_set():
            self.lc.handle_timeout(20)

    def close(self):
        self.stop.set()
        self.th.join(2)


def test_channel_table_names_the_telemetry(link):
    from rths import channels
    from rths.link import ChannelTable
    tp, t = link
    whole = t.wait_table(timeout=3.0)                       # no configuration: the whole table
    assert list(whole.names) == channels.names() and whole.config_id == 0
    assert whole.table_id == ChannelTable.table_id_of(range(len(channels.names())))
    t.upload(blob())
    t.load()
    tab = t.wait_table(timeout=3.0)
    t0 = time.monotonic()
    while tab.config_id == 0 and time.monotonic() - t0 < 3:
        tab = t.wait_table(timeout=3.0)
    assert list(tab.names) == ACT_ONLY
    assert list(tab.units) == ["s", "1", "1", "1", "m", "m", "m", "N", "ns"]
    assert tab.index == tuple(channels.names().index(n) for n in ACT_ONLY)
    assert tab.table_id == zlib.crc32(b"".join(i.to_bytes(2, "little") for i in tab.index))
    assert tab.config_id == t.status().config_id and tab.n_table == len(channels.names())
    t.start_recording()
    t.arm_and_start()
    rec = t.record(timeout=30)
    assert rec.channels == ACT_ONLY and rec.units[7] == "N" and rec.lost == 0
    assert rec.table.table_id == tab.table_id
    run = rec.column("state") == 3
    assert run.sum() == 4096 - 1                             # 1 s at 4096 Hz, every sample
    assert np.allclose(np.diff(rec.column("t")[run]), 1 / 4096, rtol=0, atol=1e-12)


def test_java_types_decode_a_captured_telemetry_batch(link, tmp_path):
    jar = ROOT / "build" / "gen" / "java" / "rths_lcm.jar"
    if shutil.which("javac") is None or not jar.exists():
        pytest.skip("no JDK / build/gen/java/rths_lcm.jar (make setup; make build)")
    from rths.monitor.spy import classpath
    tp, t = link
    cap = Capture(["RTHS_TELEM", "RTHS_CHANNELS"])
    try:
        t.upload(blob())
        t.load()
        time.sleep(1.3)                                      # a table of the configuration + batches
    finally:
        cap.close()
    tid = t.channel_table.table_id
    tel = next(m for m in reversed(cap.got["RTHS_TELEM"]) if int.from_bytes(m[16:20], "big") == tid)
    ctab = next(m for m in reversed(cap.got["RTHS_CHANNELS"]) if int.from_bytes(m[16:20], "big") == tid)
    (tmp_path / "telem.bin").write_bytes(tel)
    (tmp_path / "table.bin").write_bytes(ctab)
    cp = classpath()
    subprocess.run(["javac", "-nowarn", "-cp", cp, "-d", str(tmp_path),
                    str(Path(__file__).parent / "java" / "DecodeCaptured.java")], check=True)
    out = subprocess.run(["java", "-cp", f"{tmp_path}:{cp}", "DecodeCaptured", str(tmp_path / "telem.bin"),
                          str(tmp_path / "table.bin")], capture_output=True, text=True, check=True).stdout
    jt, jc = out.splitlines()
    m = t.msg.telemetry.decode(tel)
    assert jt.startswith(f"telemetry first_seq={m.first_seq} table_id={m.table_id} n_samples={m.n_samples} "
                         f"n_channels={len(ACT_ONLY)} row0=")
    row = [float(x) for x in jt.split("row0=")[1].split(",")]
    assert row == list(m.data[0])                            # bit for bit (shortest repr round trip)
    assert jc == (f"channel_table table_id={m.table_id} n={len(ACT_ONLY)} names={','.join(ACT_ONLY)} "
                  "units=s,1,1,1,m,m,m,N,ns")


def _record(out, *extra):
    return rths("record", "-o", out, "--lcm-url", URL, "--until", "DONE,HOLD,ABORTED", "--max-seconds", "60",
                *extra)


def _channels(path):
    from rths import runfile
    return runfile.read(path)["channels"]


def _bit_equal_on(live, other):
    """Every sample of the run (ARMED on) in the live file is in the other with the same
    bits, same channels (the recorders start at their first heartbeat: the IDLE/CONFIGURED
    samples before the run may start at different places)."""
    assert set(live) == set(other), (set(live) ^ set(other))
    first = int(np.argmax(live["state"] >= 2))
    live = {k: np.asarray(v)[first:] for k, v in live.items()}
    pos = np.searchsorted(other["seq"], live["seq"])
    assert np.all(pos < len(other["seq"])) and np.array_equal(other["seq"][pos], live["seq"])
    for k, v in live.items():
        a, b = np.asarray(v), np.asarray(other[k])[pos]
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), k


@pytest.fixture(scope="module")
def logged_run(netns_holder, tmp_path_factory):
    """A 1 s run at 4096 Hz logged by lcm-logger and recorded live (a Target client's
    recording written with rths.runfile, as `rths run` writes it)."""
    import privnet
    TARGET = Path(os.environ.get("RTHS_TARGET_BIN", ROOT / "build" / "bin" / "rths-target"))
    tmp = tmp_path_factory.mktemp("logged")
    log = tmp / "run.lcmlog"
    with privnet.inside(netns_holder):
        tp = subprocess.Popen([str(TARGET), "--rate", "4096", "--lcm-url", URL, "--io", "loopback"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            with Target(URL) as t:
                t.status(timeout=3)
                logger = subprocess.Popen([str(BIN / "lcm-logger"), "-f", "--lcm-url", URL, str(log)],
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                time.sleep(1.0)                               # the log holds the upload and LOAD too
                t.upload(blob())
                t.load()
                t.start_recording()                           # the live recording (as rths run keeps it)
                time.sleep(1.0)
                t.arm_and_start()
                rec = t.record(until=("DONE",), timeout=30)
                time.sleep(0.5)
                logger.terminate()
                logger.wait(timeout=10)
            from rths import runfile
            data = {name: rec.column(name) for name in rec.channels}
            data["seq"] = rec.seq
            runfile.write(tmp / "live.h5", data, summary={"samples_lost": rec.lost},
                          attrs={"kind": "record", "rate_hz": 4096.0})
        finally:
            tp.terminate()
            tp.wait(timeout=15)
    assert rec.lost == 0
    return {"tmp": tmp, "log": log, "live": _channels(tmp / "live.h5")}


@pytest.mark.parametrize("player", ["lcm-logplayer", "rths replay"])
def test_replayed_log_equals_the_live_recording_bit_for_bit(logged_run, netns, player, tmp_path):
    live = logged_run["live"]
    assert (live["state"] == 3).sum() == 4095 and sorted(k for k in live if k != "seq") == sorted(ACT_ONLY)
    rec = _record(tmp_path / "replayed.h5")
    time.sleep(3.0)                                          # the recorder is up (it then waits for a heartbeat)
    if player == "lcm-logplayer":      # it does not exit at the end of the log: stopped once recorded
        lp = subprocess.Popen([str(BIN / "lcm-logplayer"), "--lcm-url", URL, str(logged_run["log"])],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        out = rec.communicate(timeout=60)[0]
        lp.terminate()
        lp.wait(timeout=10)
        assert rec.returncode in (0, 1), out
        _bit_equal_on(live, _channels(tmp_path / "replayed.h5"))
        return
    else:
        p = subprocess.run([sys.executable, "-m", "rths.cli", "replay", str(logged_run["log"]), "--lcm-url", URL],
                           capture_output=True, text=True, timeout=120, env=_env(), cwd=ROOT)
    assert p.returncode == 0, p.stdout + p.stderr
    out = rec.communicate(timeout=60)[0]
    assert rec.returncode in (0, 1), out
    _bit_equal_on(live, _channels(tmp_path / "replayed.h5"))


def test_rths_replay_never_rearms_a_listening_target(logged_run, target_proc, tmp_path):
    import lcm
    ev = [e.channel for e in lcm.EventLog(str(logged_run["log"]), "r")]
    assert "RTHS_COMMAND" in ev and "RTHS_CONFIG" in ev     # the run's upload, LOAD, ARM and START
    tp = target_proc(rate=4096, key=None)     # unauthenticated: only the replay's dropping protects it
    with Target(URL, keepalive=False) as t:
        st0 = t.status(timeout=3)
        assert st0.state_name == "IDLE" and st0.config_id == 0
        p = subprocess.run([sys.executable, "-m", "rths.cli", "replay", str(logged_run["log"]), "--lcm-url", URL,
                            "--speed", "2"], capture_output=True, text=True, timeout=120, env=_env(), cwd=ROOT)
        time.sleep(0.5)                                      # the replayed heartbeats are over
        st = t.status()
    assert p.returncode == 0, p.stdout + p.stderr
    assert "dropped" in p.stdout and "RTHS_COMMAND" in p.stdout
    assert st.state_name == "IDLE" and st.uptime_us > st0.uptime_us   # the listening target's own heartbeat
    assert st.config_id == 0 and st.staged_id == 0 and st.upload_id == 0
    assert st.uptime_us > st0.uptime_us


def test_rths_replay_with_commands_does_rearm(logged_run, target_proc):
    """The control of the test above: with --with-commands the same log uploads, loads,
    arms and starts the listening target when it is unauthenticated (a keyed target refuses
    the replayed messages on its own: stale counters and boot, docs/security.md)."""
    tp = target_proc(rate=4096, key=None)     # unauthenticated: only the replay's dropping protects it
    with Target(URL, keepalive=False) as t:
        assert t.status(timeout=3).config_id == 0
        p = subprocess.run([sys.executable, "-m", "rths.cli", "replay", str(logged_run["log"]), "--lcm-url", URL,
                            "--with-commands", "--quiet"], capture_output=True, text=True, timeout=120,
                           env=_env(), cwd=ROOT)
        time.sleep(0.5)
        st = t.status()
    assert p.returncode == 0, p.stdout + p.stderr
    assert st.config_id != 0 and st.state_name in ("RUNNING", "DONE"), st.state_name
