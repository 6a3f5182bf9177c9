"""A full disk does not crash the run-file writer (issue 13 item 3, docs/faults.md "A
full disk").  Each case runs `rths` in a private mount namespace (unshare -m) whose
output folder is a tiny tmpfs: `rths sil` and `rths record` hit ENOSPC, exit with the
documented code 5, print no traceback, leave no partial run file, and keep the spool,
which holds every sample written before the disk filled (rths.runfile.read_spool):
compared sample by sample with the same run recorded elsewhere."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from rths.schema import actuator_only_blob
from rths.link import Target

from privnet import KEY  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
URL = "udpm://239.255.76.67:7667?ttl=0"
EXIT_DISK = 5

SDOF = """
[test]
duration = "2 s"
[rates]
tick = "1024 Hz"
[structure]
mass = ["1000 kg"]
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
amplitude = "1 kN"
period = "0.5 s"
cycles = 2
[integrator]
kind = "cr"
[emulator]
seed = 1
[[emulator.actuator]]
model = "delay_lag"
delay = "2 ms"
order = 0
[emulator.actuator.specimen]
model = "msd"
k = "100 kN/m"
"""

# inside the mount namespace: mount the tmpfs, run rths, read back what is there
INNER = textwrap.dedent("""
    set -u
    mount -t tmpfs -o size=$SIZE tmpfs "$MNT" || exit 90
    "$PY" -m rths.cli "$@" > "$OUTDIR/stdout" 2> "$OUTDIR/stderr"
    echo $? > "$OUTDIR/rc"
    ls -a "$MNT" > "$OUTDIR/ls"
    for f in "$MNT"/*.spool; do [ -e "$f" ] && cp "$f" "$OUTDIR/"; done
    true
""")


def _unshared(tmp_path, size, *args, env=None):
    """Run `rths ARGS` with tmp_path/mnt a tmpfs of `size` in a private mount namespace;
    returns (rc, stdout, stderr, files in the tmpfs, {spool name: path copy})."""
    if shutil.which("unshare") is None:
        pytest.skip("unshare not found")
    mnt, out = tmp_path / "mnt", tmp_path / "out"
    mnt.mkdir()
    out.mkdir()
    e = dict(os.environ, SIZE=size, MNT=str(mnt), OUTDIR=str(out), PY=sys.executable,
             PYTHONPATH=str(ROOT / "host"), **(env or {}))
    cmd = ["unshare", "-m", "--propagation", "private"] + ([] if os.geteuid() == 0 else ["--map-root-user"])
    r = subprocess.run([*cmd, "bash", "-c", INNER, "inner", *map(str, args)], env=e, cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    if r.returncode == 90 or not (out / "rc").exists():
        pytest.skip(f"cannot mount a tmpfs in a private mount namespace: {r.stderr}")
    return (int((out / "rc").read_text()), (out / "stdout").read_text(), (out / "stderr").read_text(),
            (out / "ls").read_text().split(), {p.name: p for p in out.glob("*.spool")})


@pytest.mark.parametrize("size", ["200k", "320k"])   # the spool fills / the run file does not fit
# (the run holds only the configured channels, 15 columns: spool ~246 KB, run file ~160 KB compressed)
def test_sil_on_a_full_disk_exits_5_and_keeps_every_sample_written(tmp_path, size):
    from rths import runfile, sil, testdesc
    test = tmp_path / "t.toml"
    test.write_text(SDOF)
    rc, out, err, files, spools = _unshared(tmp_path, size, "sil", test, "-o", tmp_path / "mnt" / "run.h5")
    assert rc == EXIT_DISK, (rc, out, err)
    assert "Traceback" not in err and "DISK FULL" in err and "run.h5.spool" in err, err
    assert "run.h5" not in files and not any(f.endswith(".partial") for f in files), files
    sp = runfile.read_spool(spools["run.h5.spool"])
    # the same run, computed here (the SIL is deterministic): the spool is its first rows
    full = sil.run_blob(testdesc.compile_blob(testdesc.load(test)), duration_hint=62.0)
    n_total = len(full["state"])
    assert 0 < sp["rows"] <= n_total
    if size == "320k":
        assert sp["rows"] == n_total                   # the spool fit: every sample is there
    assert f"{sp['rows']} samples" in err
    np.testing.assert_array_equal(sp["columns"]["seq"], np.arange(sp["rows"]))
    for name in ("t", "state", "act0.target", "act0.disp", "act0.force", "truth.act0.disp"):
        np.testing.assert_array_equal(sp["columns"][name], full[name][:sp["rows"]], err_msg=name)


def _blob(duration):
    b = actuator_only_blob(4096.0, duration, 0.01, [0.001], stroke=0.1, v_max=1.0, overrun_budget=10 ** 9)
    return b


def test_record_on_a_full_disk_exits_5_and_keeps_every_sample_written(target_proc, tmp_path):
    """`rths record` (keyed, RTHS_KEY) while a 3 s run goes on: the 300 KiB tmpfs fills
    after ~0.3 s of telemetry; the spool's samples are exactly the ones this test's own
    client received for the same sequence numbers."""
    target_proc()
    res = {}
    with Target(URL, key=KEY) as t:
        t.status(timeout=3.0)
        t.upload(_blob(3.0))
        t.load()
        t.start_recording()

        def rec():
            res["r"] = _unshared(tmp_path, "300k", "record", "-o", tmp_path / "mnt" / "rec.h5",
                                 "--until", "DONE", "--max-seconds", "30", "--lcm-url", URL)
        th = threading.Thread(target=rec)
        th.start()
        time.sleep(2.0)                                  # `rths record` is listening
        t.arm_and_start()
        t.wait_state("DONE", timeout=20.0)
        th.join(60)
        time.sleep(0.3)
        mine = t.stop_recording()
    rc, out, err, files, spools = res["r"]
    assert rc == EXIT_DISK, (rc, out, err)
    assert "Traceback" not in err and "DISK FULL" in err, err
    assert "rec.h5" not in files and not any(f.endswith(".partial") for f in files), files
    from rths import runfile
    sp = runfile.read_spool(spools["rec.h5.spool"])
    seq = sp["columns"]["seq"].astype(np.int64)
    # 300 KiB of 8-byte values: at least a third of it holds samples of every channel
    from rths import channels
    assert sp["rows"] > 300 * 1024 / 3 / (8 * (channels.N_CHANNELS + 1)), sp["rows"]
    assert np.all(np.diff(seq) == 1), "a gap in the spool"
    idx = {int(s): k for k, s in enumerate(mine.seq)}
    assert all(int(s) in idx for s in seq)
    rows = [idx[int(s)] for s in seq]
    for name in ("t", "tick", "state", "act0.cmd", "act0.disp"):
        np.testing.assert_array_equal(sp["columns"][name], mine.column(name)[rows], err_msg=name)
    json.dumps({"spool_rows": sp["rows"]})


def test_second_ctrl_c_does_not_lose_the_run(target_proc, tmp_path):
    """Ctrl-C during `rths run` asks for HOLD; a second Ctrl-C 0.3 s later used to kill
    the writer before the file existed.  Now the run file is written (state HOLD, the
    samples received, exit 1 for an interrupted run)."""
    import signal
    from rths import runfile
    target_proc(rate=1024)
    test = tmp_path / "t.toml"
    test.write_text(SDOF.replace("duration = \"2 s\"", "duration = \"20 s\"").replace("cycles = 2", "cycles = 40")
                    .replace("delay = \"2 ms\"", "delay = \"0 ms\"")
                    + "[safety]\noverrun_budget = 1000000\n")   # this shared VM overruns
    out = tmp_path / "r.h5"
    env = dict(os.environ, PYTHONPATH=str(ROOT / "host"))
    run = subprocess.Popen([sys.executable, "-m", "rths.cli", "run", str(test), "--lcm-url", URL,
                            "-o", str(out), "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True, env=env, cwd=ROOT)
    head, t0 = [], time.monotonic()
    while time.monotonic() - t0 < 30:
        line = run.stderr.readline()
        head.append(line)
        if not line or line.startswith("running"):
            break
    time.sleep(1.0)
    run.send_signal(signal.SIGINT)
    time.sleep(0.3)
    run.send_signal(signal.SIGINT)
    o, e = run.communicate(timeout=60)
    e = "".join(head) + e
    assert run.returncode == 1, o + e
    assert "Traceback" not in e and "interrupted: HOLD" in e and "still writing" in e, o + e
    f = runfile.read(out)
    s = f["summary"]
    assert s["final_state"] in ("HOLD", "DONE") and s["samples_received"] > 500, s
    assert not runfile.spool_path(out).exists()
