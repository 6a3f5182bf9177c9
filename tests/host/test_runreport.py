"""`rths report` of a run file: the facts a lab log needs, in stated units, every figure,
one self-contained HTML file (no external reference), PNG and PDF."""
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def report(tmp_path_factory, gm_dir):
    tmp = tmp_path_factory.mktemp("rep")
    run = tmp / "wall.h5"
    r = subprocess.run([sys.executable, "-m", "rths.cli", "sil", str(ROOT / "hil/scenarios/seed001_damped.toml"),
                        "--set", 'test.duration="2 s"', "-o", str(run)], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stdout + r.stderr
    r = subprocess.run([sys.executable, "-m", "rths.cli", "report", str(run), "--out", str(tmp / "rep"), "--pdf"],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stdout + r.stderr
    return tmp / "rep", r.stdout


def test_facts_with_units(report):
    out, text = report
    for line in ("test: seed001_damped", "kind: sil", "final state: DONE", "samples lost: 0",
                 "tick rate: 1024 Hz", "rths version: ", "configuration schema: 2",
                 "sensor noise configured (act 1, emulator): displacement 16 um RMS, force 20 N RMS",
                 "wake-up latency: not recorded (lockstep SIL: no clock)"):
        assert line in text, line
    assert re.search(r"^NPE \(act 1, RUNNING\): [\d.]+ %$", text, re.M)
    assert re.search(r"^peak drift story 1 \(DOF 1\): [\d.]+ mm$", text, re.M)


def test_figures_and_files(report):
    out, _ = report
    names = sorted(p.name for p in out.glob("report-*.png"))
    assert names == sorted(f"report-{k}.png" for k in ("displacement", "tracking_error", "error_fft", "synchronization",
                                                       "hysteresis_act1", "story_drifts", "tick_timing"))
    assert all(p.stat().st_size > 10000 for p in out.glob("report*.png"))
    assert (out / "report.pdf").read_bytes()[:5] == b"%PDF-"
    page = (out / "report.html").read_text()
    # one self-contained file: every image inline, nothing fetched
    assert page.count('src="data:image/png;base64,') == len(names)
    assert not re.search(r'(src|href)="(?!data:)', page)
    assert "seed001_damped" in page and "DONE" in page


def test_hysteresis_title_names_the_actuator_location(report):
    import json
    from rths import testdesc
    from rths.labels import actuator_location
    out, _ = report
    d = testdesc.load(ROOT / "hil/scenarios/seed001_damped.toml")
    a = d.actuators[0]
    loc = actuator_location(a["dof_i"], a["dof_j"])
    assert "DOF" in loc
    # the title is drawn into the PNG; the same text is what the page says under the figure's key
    src = (ROOT / "host/rths/runreport.py").read_text()
    assert "Hysteresis of the experimental substructure, {locs[k]}" in src
    from rths.runreport import _test_layout
    locs, mon, _ = _test_layout((ROOT / "hil/scenarios/seed001_damped.toml").read_text(), 1, len(d.monitor))
    assert locs[0] == f"actuator 1 at {loc}" and mon == list(d.monitor)
    assert json.loads((out / "report.json").read_text())["final state"] == "DONE"
