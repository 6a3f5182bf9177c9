"""rths-target --io emu:BLOB: the emulated laboratory in-process, driven by the target's
real-time loop (rths/loop.h with the POSIX clock) -- the very backend (hil/include/
rths_lab.h) and loop the lockstep SIL runner uses, so the hal-error, stale and timing
paths are one code.  `rths run` uploads, arms, starts and gathers over LCM inside a
private network namespace.

Scenario: the seed 001 damped wall (hil/scenarios/seed001_damped.toml) at its 1024 Hz,
6 s, noise-free sensors (the lab is stepped from the LOAD tick in both runners, but on
the target the host's LOAD -> ARM -> START takes many more ticks than the runner's one
tick per command, so the noise draws would be offset; the physics at rest is not).

Assertions:
  * every RUNNING sample (6 s x 1024 Hz - 1 = 6143) arrives, 0 lost, and they are
    bit-identical to the lockstep SIL run (`rths sil`): in-process the exchange is
    lockstep by construction (write() steps the lab, the next read() returns its
    readings), so unlike shared memory no exchange can be missed, whatever the wake-ups;
  * an I/O fault ([[emulator.fault]] kind = "io_error", 7 ticks, 2 s after LOAD) makes the
    backend's read fail: counted as 7 hal errors (7 read errors) and 7 stale periods by
    the SIL runner (rths_sil_io) and by rths-target (status hal_errors, stale_reads) alike.
"""
from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from rtchain import ROOT, TARGET_BIN, URL, inside, rths

RATE, DURATION = 1024, 6
EXPECTED = DURATION * RATE - 1                 # RUNNING samples (the last run tick's sample is DONE)
SKIP_CH = ("tick", "tick_ns")                  # ticks since ARM and tick execution time differ by nature
IO_TICKS, IO_AT_S = 7, 2.0                     # the io_error fault: ticks, start after LOAD


def scenario(tmp_path, gm_dir):
    text = (ROOT / "hil" / "scenarios" / "seed001_damped.toml").read_text()
    rep = {'duration = "15 s"': f'duration = "{DURATION} s"',
           'file = "../../../shared/data/ground-motions/RSN6_IMPVALL.I_I-ELC180.AT2"':
               f'file = "{gm_dir / "RSN6_IMPVALL.I_I-ELC180.AT2"}"',
           'disp_noise = "16 um"': 'disp_noise = "0 m"',
           'force_noise = "20 N"': 'force_noise = "0 N"'}
    for a, b in rep.items():
        assert a in text, a
        text = text.replace(a, b)
    assert f'tick = "{RATE} Hz"' in text
    assert "[safety]" not in text
    text += "\n[safety]\noverrun_budget = 2000\n"   # this shared VM misses periods (docs/target-pc.md)
    p = tmp_path / "wall.toml"
    p.write_text(text)
    return p


def with_io_error(toml: Path) -> Path:
    """The scenario plus one I/O fault of the emulated lab: kind io_error, 7 ticks, 2 s after
    LOAD (emulator ticks: the lab's first step is the LOAD tick)."""
    p = toml.with_name(toml.stem + "_io_error.toml")
    p.write_text(toml.read_text() + f'\n[[emulator.fault]]\nkind = "io_error"\nat = "{IO_AT_S} s"\n'
                 f"ticks = {IO_TICKS}\n")
    return p


def run_target(netns_holder, tmp, toml, lab_blob, tag):
    """rths-target --io emu:lab_blob + `rths run toml`: (CompletedProcess, run file)."""
    out = tmp / f"{tag}.h5"
    with inside(netns_holder):
        log = open(tmp / f"{tag}.target.log", "w")
        tp = subprocess.Popen([str(TARGET_BIN), "--rate", str(RATE), "--lcm-url", URL,
                               "--io", f"emu:{lab_blob}"], stdout=log, stderr=subprocess.STDOUT)
        try:
            time.sleep(0.3)
            run = rths("run", toml, "--lcm-url", URL, "-o", out, "--quiet", timeout=90)
        finally:
            tp.send_signal(signal.SIGTERM)
            try:
                tp.wait(timeout=15)
            except subprocess.TimeoutExpired:
                tp.kill()
                tp.wait()
    text = (tmp / f"{tag}.target.log").read_text()
    assert "AddressSanitizer" not in text and "runtime error" not in text, text
    assert run.returncode == 0, run.stdout + run.stderr + text
    return run, out


@pytest.fixture(scope="module")
def emu_runs(netns_holder, gm_dir, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("io_emu")
    toml = scenario(tmp, gm_dir)
    blob = tmp / "wall.blob"
    r = rths("compile", toml, blob)
    assert r.returncode == 0, r.stderr
    faulty = tmp / "wall_io_error.blob"
    r = rths("compile", with_io_error(toml), faulty)
    assert r.returncode == 0, r.stderr
    _, clean = run_target(netns_holder, tmp, toml, blob, "clean")
    _, fault = run_target(netns_holder, tmp, toml, faulty, "fault")
    sil = rths("sil", toml, "-o", tmp / "sil.h5")
    assert sil.returncode == 0, sil.stderr
    return {"tmp": tmp, "toml": toml, "blob": blob, "faulty": faulty, "clean": clean, "fault": fault}


def test_io_emu_identical_to_lockstep_sil(emu_runs):
    from rths import runfile
    f = runfile.read(emu_runs["clean"])
    s = f["summary"]
    assert s["final_state"] == "DONE"
    assert s["samples_received"] == s["samples_expected"] == EXPECTED
    assert s["samples_lost"] == 0 and s["gaps"] == []
    assert s["target_status"]["io"] == f"emu:{emu_runs['blob']}"
    assert s["target_status"]["hal_errors"] == 0 and s["target_status"]["stale_reads"] == 0
    rt = f["channels"]
    sl = runfile.read(emu_runs["tmp"] / "sil.h5")["channels"]
    rr, sr = rt["state"] == 3, sl["state"] == 3
    assert rr.sum() == sr.sum() == EXPECTED
    names = [k for k in rt if k in sl and k not in SKIP_CH and k != "seq"]
    assert "act0.disp" in names and "act0.force" in names and "mon2" in names
    for k in names:
        a, b = rt[k][rr], sl[k][sr]
        assert np.array_equal(a, b), (k, np.max(np.abs(a - b)))
    # the real-time loop really ran on the clock: wake-ups measured, ticks timed
    assert s["target_status"]["mean_tick_ns"] > 0 and s["target_status"]["worst_wake_ns"] > 0


def test_io_error_counted_identically_in_sil_and_target(emu_runs):
    from rths import runfile, sil
    out = sil.run_blob(emu_runs["faulty"].read_bytes(), duration_hint=DURATION)
    assert out["final_state"] == "DONE"      # 7 stale periods are bridged (sensor timeout 64)
    io = out["io"]
    assert (io["hal_errors"], io["read_errors"], io["write_errors"], io["stale"]) == \
        (IO_TICKS, IO_TICKS, 0, IO_TICKS)
    # the same blob without the fault: nothing counted
    ref = sil.run_blob(emu_runs["blob"].read_bytes(), duration_hint=DURATION)["io"]
    assert ref["hal_errors"] == 0 and ref["stale"] == 0
    ts = runfile.read(emu_runs["fault"])["summary"]["target_status"]
    assert ts["hal_errors"] == IO_TICKS and ts["stale_reads"] == IO_TICKS, ts
    assert runfile.read(emu_runs["fault"])["summary"]["final_state"] == "DONE"


def test_io_emu_refuses_bad_files(tmp_path):
    """A TOML (not compiled), a missing file, a rate mismatch: a clear message, exit 2."""
    toml = tmp_path / "t.toml"
    toml.write_text("[test]\nname = 'x'\n")
    blob = tmp_path / "sdof_1000hz.blob"
    r = rths("compile", ROOT / "hil" / "scenarios" / "seed002_sdof_delay.toml", blob)
    assert r.returncode == 0, r.stderr
    for spec, needle in ((f"emu:{toml}", "rths compile TEST.toml BLOB"),
                         (f"emu:{tmp_path / 'missing.blob'}", "cannot read"),
                         (f"emu:{blob}", "rate 1000 Hz differs from --rate 4096"),
                         ("emu:", "needs a configuration blob")):
        r = subprocess.run([str(TARGET_BIN), "--io", spec, "--lcm-url", URL], capture_output=True,
                           text=True, timeout=10)
        assert r.returncode == 2 and needle in r.stderr, (spec, r.returncode, r.stderr)
