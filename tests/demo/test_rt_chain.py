"""The whole real-time chain: rths-emu (the emulated lab, its own fixed-rate process) and
rths-target (--io shm:NAME) exchange over shared memory; `rths run` uploads, arms,
starts and gathers the telemetry over LCM inside a private network namespace.

Scenario: the seed 001 damped wall (hil/scenarios/seed001_damped.toml) at 4096 Hz for 10 s.

Assertions:
  * the run ends DONE with every RUNNING sample: 10 s x 4096 Hz - 1 = 40959 (the last run
    tick's sample is already DONE, exec.c), 0 lost (telemetry sequence numbers, no gap);
  * when no shared-memory exchange was missed in the run window (rths-emu's event log:
    no command held for two periods, none skipped; and no stale read by the target), the
    gathered RUNNING samples are bit-identical to the lockstep SIL run (`rths sil`) of the
    same file: the lockstep runner is exactly "tick n reads the emulator's answer to
    command n-1", which is what a complete exchange gives.  When exchanges were missed
    (this shared 2-core VM wakes a thread late by up to 3-5 ms now and then:
    docs/target-pc.md), the samples before the first affected one must still be
    identical, and only the counts (and a loose RMS bound) are checked after it.
    How often: in every run on this VM (load average ~8 from other jobs) misses fell in
    the run window - about 400-450 missed and 430-500 skipped exchanges with enable set
    per 10 s at 4096 Hz, in ~200 bursts, the first 136-355 samples after START; at
    1024 Hz (3 s runs, 3 of 3) as well.  In those runs the first sample that differs from
    the SIL run was exactly the one after the first logged miss (e.g. event at seq 4854,
    first difference at 4855), so the exchange accounting explains every difference.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from rtchain import EMU_BIN, KEY, ROOT, TARGET_BIN, URL, inside, rths

RATE, DURATION = 4096, 10
EXPECTED = DURATION * RATE - 1                 # RUNNING samples (see docstring)
SKIP_CH = ("tick", "tick_ns")                  # ticks since ARM and tick execution time differ by nature
MARGIN = 2                                     # samples before a logged event treated as affected


def scenario(tmp_path, gm_dir, rate=RATE, duration=DURATION):
    text = (ROOT / "hil" / "scenarios" / "seed001_damped.toml").read_text()
    rep = {'duration = "15 s"': f'duration = "{duration} s"',
           'tick = "1024 Hz"': f'tick = "{rate} Hz"',
           'file = "../../../shared/data/ground-motions/RSN6_IMPVALL.I_I-ELC180.AT2"':
               f'file = "{gm_dir / "RSN6_IMPVALL.I_I-ELC180.AT2"}"',
           # noise-free sensors: rths-emu steps from its own start (before ARM), the SIL
           # runner from LOAD, so their noise draws are offset; the physics is not
           'disp_noise = "16 um"': 'disp_noise = "0 m"',
           'force_noise = "20 N"': 'force_noise = "0 N"'}
    for a, b in rep.items():
        assert a in text, a
        text = text.replace(a, b)
    # this shared VM misses periods: tolerate them (docs/target-pc.md)
    assert "[safety]" not in text
    text += "\n[safety]\noverrun_budget = 2000\n"
    p = tmp_path / f"wall_{rate}.toml"
    p.write_text(text)
    return p


@pytest.fixture(scope="module")
def chain(netns_holder, gm_dir, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("chain")
    toml = scenario(tmp, gm_dir)
    blob = tmp / "wall.blob"
    r = rths("compile", toml, blob)
    assert r.returncode == 0, r.stderr
    name = f"rths-test-demo-{id(tmp) & 0xFFFF:x}"
    procs = []
    with inside(netns_holder):
        try:
            tlog = open(tmp / "target.log", "w")
            procs.append(subprocess.Popen([str(TARGET_BIN), "--key", str(KEY), "--rate", str(RATE), "--lcm-url", URL,
                                           "--io", f"shm:{name}", "--cpu", "0"], stdout=tlog,
                                          stderr=subprocess.STDOUT))
            elog = open(tmp / "emu.log", "w")
            emu = subprocess.Popen([str(EMU_BIN), "--shm", name, "--config", str(blob), "--rate",
                                    str(RATE), "--cpu", "1", "--stats", str(tmp / "emu.json")],
                                   stdout=elog, stderr=subprocess.STDOUT)
            procs.append(emu)
            time.sleep(0.3)
            t0 = time.monotonic()
            run = rths("run", toml, "--lcm-url", URL, "-o", tmp / "run.h5", "--quiet", timeout=90)
            wall = time.monotonic() - t0
            emu.send_signal(signal.SIGTERM)
            emu.wait(timeout=10)
        finally:
            for p in procs:
                if p.poll() is None:
                    p.send_signal(signal.SIGTERM)
                    try:
                        p.wait(timeout=15)
                    except subprocess.TimeoutExpired:
                        p.kill()
                        p.wait()
            Path(f"/dev/shm/{name}").unlink(missing_ok=True)
    sil = rths("sil", toml, "-o", tmp / "sil.h5")
    return {"tmp": tmp, "toml": toml, "run": run, "sil": sil, "wall": wall,
            "emu": json.loads((tmp / "emu.json").read_text()),
            "emu_log": (tmp / "emu.log").read_text(), "target_log": (tmp / "target.log").read_text()}


STALL_US = 20000.0   # a process woken this late was stalled by the platform (VM), not by us


def _skip_if_the_platform_stalled(chain):
    """This VM (kvm-pvm) now and then stops one vCPU for ~100 ms: both processes log it as
    their worst wake-up, and at 4096 Hz the target trips SENSOR_LOST (fault 12) after 64
    stale periods = 16 ms.  That is no verdict on the chain: skip, saying so.  A sensor
    loss without such a stall, or any other failure, still fails."""
    import re
    out = chain["run"].stdout + chain["run"].stderr
    if "fault 12" not in out:
        return
    m = re.search(r"wake-up worst (\d+) us", out)
    worst = max(float(m.group(1)) if m else 0.0, float(chain["emu"].get("wake_max_us", 0.0)))
    if worst > STALL_US:
        pytest.skip(f"the platform stalled a real-time process for {worst / 1e3:.0f} ms (worst "
                    f"wake-up of rths-target / rths-emu): SENSOR_LOST, no verdict on the chain")


def test_run_complete_no_loss(chain):
    from rths import runfile
    r = chain["run"]
    for log in (chain["emu_log"], chain["target_log"]):   # sanitizer builds report here
        assert "AddressSanitizer" not in log and "runtime error" not in log, log
    _skip_if_the_platform_stalled(chain)
    assert r.returncode == 0, r.stdout + r.stderr + chain["target_log"]
    f = runfile.read(chain["tmp"] / "run.h5")
    s = f["summary"]
    assert s["final_state"] == "DONE"
    assert s["samples_expected"] == EXPECTED
    assert s["samples_received"] == EXPECTED
    assert s["samples_lost"] == 0 and s["gaps"] == []
    seq = f["channels"]["seq"]
    assert np.all(np.diff(seq) == 1)             # contiguous: nothing lost, nothing duplicated
    run = f["channels"]["state"] == 3
    t = f["channels"]["t"][run]
    assert np.allclose(np.diff(t), 1.0 / RATE, rtol=0, atol=1e-12)
    # the emulator exchanged with the target during the whole run
    e = chain["emu"]
    assert e["exchanges"] >= EXPECTED and e["emu_errors"] == 0
    print(f"\nrths run wall {chain['wall']:.1f} s; {chain['emu_log']}")


def _first_affected(chain, seq_run) -> int | None:
    """Telemetry seq of the first RUNNING sample a missed/skipped exchange may have
    changed; None when the run window is clean.  An event at command tick c (written by
    the target's tick c-1, telemetry seq c-1) can change the samples from seq c-1 on.
    Events before the run (IDLE/CONFIGURED/ARMED) cannot: the commands are exactly 0 there
    (init_cmd 0, ramp from the measured 0) and the emulated lab is at rest, so an extra or
    a missing step changes nothing."""
    from rths import runfile
    f = runfile.read(chain["tmp"] / "run.h5")
    ts = f["summary"]["target_status"]
    lo, hi = int(seq_run[0]) - MARGIN, int(seq_run[-1]) + 1
    ev = [int(t) - 1 for t, _ in chain["emu"]["events"] if lo <= int(t) - 1 <= hi]
    assert not chain["emu"]["events_truncated"]
    first = min(ev) - MARGIN if ev else None
    if ts.get("stale_reads_during_run", 0) != 0 and first is None:
        first = int(seq_run[0])                  # the target read a stale block: no identity claim
    return first


def test_identical_to_lockstep_sil_when_no_exchange_missed(chain):
    from rths import runfile
    _skip_if_the_platform_stalled(chain)
    assert chain["sil"].returncode == 0, chain["sil"].stderr
    rt = runfile.read(chain["tmp"] / "run.h5")["channels"]
    sl = runfile.read(chain["tmp"] / "sil.h5")["channels"]
    rr, sr = rt["state"] == 3, sl["state"] == 3
    assert rr.sum() == sr.sum() == EXPECTED
    first = _first_affected(chain, rt["seq"][rr])
    n = EXPECTED if first is None else max(0, int(np.searchsorted(rt["seq"][rr], first)))
    names = [k for k in rt if k in sl and k not in SKIP_CH and k != "seq"]
    assert "act0.disp" in names and "mon2" in names
    for k in names:
        a, b = rt[k][rr][:n], sl[k][sr][:n]
        assert np.array_equal(a, b), (k, n, np.max(np.abs(a - b)) if a.size else 0)
    e = chain["emu"]
    print(f"\nidentical RUNNING samples: {n} of {EXPECTED} "
          f"({'no exchange missed in the run window' if first is None else 'exchange missed: prefix compared'}); "
          f"emu missed {e['missed']} skipped {e['skipped']} (enabled: {e['missed_enabled']}/{e['skipped_enabled']})")
    if first is not None:
        # after a miss the run is a different (still valid) RTHS: counts only, plus a sanity
        # bound: the tracking error stays that of the SIL run within a few percent points
        from rths import indices as ix
        e_rt = ix.rms(rt["act0.target"][rr], rt["act0.disp"][rr])
        e_sl = ix.rms(sl["act0.target"][sr], sl["act0.disp"][sr])
        assert abs(e_rt - e_sl) < 2.0, (e_rt, e_sl)


def test_run_file_round_trip_and_report(chain, tmp_path):
    from rths import runfile
    from rths.report import report_from_h5
    f = runfile.read(chain["tmp"] / "run.h5")
    assert f["toml"] == chain["toml"].read_text()
    assert f["blob"] == (chain["tmp"] / "wall.blob").read_bytes()
    assert f["units"]["act0.force"] == "N" and f["units"]["act0.disp"] == "m" and f["units"]["t"] == "s"
    assert f["attrs"]["kind"] == "run" and f["attrs"]["rate_hz"] == RATE
    # write it again from what was read: identical content
    p = runfile.write(tmp_path / "copy.h5", f["channels"], toml_text=f["toml"], blob=f["blob"],
                      summary=f["summary"], attrs={"kind": "run", "rate_hz": RATE}, mat=True)
    g = runfile.read(p)
    for k, v in f["channels"].items():
        assert np.array_equal(v, g["channels"][k]), k
    assert g["summary"]["samples_lost"] == 0 and g["summary"]["gaps"] == []
    from scipy.io import loadmat
    m = loadmat(str(p.with_suffix(".mat")))
    assert np.array_equal(m["channels"]["act0_disp"][0, 0].ravel(), f["channels"]["act0.disp"])
    # report.py reads the run file with its default channel names (soft links)
    rep = report_from_h5(chain["tmp"] / "run.h5", tmp_path / "rep")
    assert rep["png"].exists() if hasattr(rep["png"], "exists") else True
    s = f["summary"]
    assert abs(rep["indices"]["NPE_pct"] - s["NPE_pct"]) < 1.0   # report uses every sample, run the RUNNING ones


def test_target_lost_mid_run_exits_3_and_keeps_the_samples(netns_holder, gm_dir, tmp_path):
    """The target freezes (SIGSTOP) 1 s into a 4 s run: `rths run` reports a target
    timeout (exit 3) within its heartbeat timeout and still writes the run file with the
    samples that arrived, the shortfall visible in the summary (never hidden)."""
    from rths import runfile
    toml = scenario(tmp_path, gm_dir, rate=1024, duration=4)
    blob = tmp_path / "w.blob"
    assert rths("compile", toml, blob).returncode == 0
    name = f"rths-test-stop-{id(tmp_path) & 0xFFFF:x}"
    with inside(netns_holder):
        tp = subprocess.Popen([str(TARGET_BIN), "--key", str(KEY), "--rate", "1024", "--lcm-url", URL, "--io", f"shm:{name}"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        ep = subprocess.Popen([str(EMU_BIN), "--shm", name, "--config", str(blob)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            time.sleep(0.3)
            env = dict(os.environ, PYTHONPATH=str(ROOT / "host"))
            run = subprocess.Popen([sys.executable, "-m", "rths.cli", "run", str(toml),
                                    "--lcm-url", URL, "-o", str(tmp_path / "r.h5"), "--quiet"],
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
            head = []
            t0 = time.monotonic()
            while time.monotonic() - t0 < 30:  # "running ..." once START was accepted
                line = run.stderr.readline()
                head.append(line)
                if not line or line.startswith("running"):
                    break
            time.sleep(1.0)                    # ~1 s of the run
            tp.send_signal(signal.SIGSTOP)
            out, err = run.communicate(timeout=30)
            err = "".join(head) + err
        finally:
            for p in (tp, ep):
                p.send_signal(signal.SIGCONT)
                p.kill()
                p.wait()
            Path(f"/dev/shm/{name}").unlink(missing_ok=True)
    assert run.returncode == 3, out + err
    assert "target timeout" in err
    s = runfile.read(tmp_path / "r.h5")["summary"]
    assert s["final_state"] == "TARGET_TIMEOUT"
    assert 0 < s["samples_received"] < s["samples_expected"] == 4 * 1024 - 1
