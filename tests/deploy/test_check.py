"""`rths-target --check` (issue 18 item 3) on this machine: the report's form, and each
line checked against what the kernel says (sysfs, /proc, uname), the latency
histogram against its own counts. Timing is never asserted (a shared VM)."""
from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("RTHS_TARGET_BIN", ROOT / "build" / "bin" / "rths-target"))
ITEMS = ["kernel", "machine", "rt-cpu", "isolation", "governor", "c-states", "clocksource",
         "rt-throttle", "sched-fifo", "mlock", "irq-affinity", "latency"]
LINE = re.compile(r"^(PASS|WARN|FAIL)  (\S+)\s+(.*)$")


def check(*args, conf=None, tmp_path=None):
    cmd = [str(BIN), "--check", "--check-seconds", "1", *args]
    if conf is not None:
        p = tmp_path / "rths-target.conf"
        p.write_text(conf)
        cmd += ["--config", str(p)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


def parse(out):
    lines = out.splitlines()
    verdicts, fixes = {}, {}
    for k, ln in enumerate(lines):
        m = LINE.match(ln)
        if m:
            verdicts[m.group(2)] = (m.group(1), m.group(3))
            nxt = lines[k + 1] if k + 1 < len(lines) else ""
            fixes[m.group(2)] = nxt.strip()[5:] if nxt.strip().startswith("fix: ") else None
    return verdicts, fixes


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    if not BIN.exists():
        pytest.fail(f"{BIN} not built (make build)")
    tmp = tmp_path_factory.mktemp("check")
    r = check(conf="# test\nRTHS_RATE=2048\nRTHS_CPU=0\nRTHS_RT_PRIORITY='70'\n", tmp_path=tmp)
    print(r.stdout)
    return r


def test_every_item_once_with_a_fix_when_not_pass(report):
    assert report.returncode in (0, 1), report.stderr
    v, fixes = parse(report.stdout)
    assert sorted(v) == sorted(ITEMS), v.keys()
    for item, (level, _) in v.items():
        assert (fixes[item] is None) == (level == "PASS"), (item, level, fixes[item])
    n = {lv: sum(1 for x, _ in v.values() if x == lv) for lv in ("PASS", "WARN", "FAIL")}
    assert f"summary: {n['PASS']} PASS, {n['WARN']} WARN, {n['FAIL']} FAIL" in report.stdout
    assert report.returncode == (1 if n["FAIL"] else 0)


def test_settings_from_the_configuration_file(report):
    assert "is this PC fit for 2048 Hz (period 488.3 us)?" in report.stdout
    assert "RT CPU 0, SCHED_FIFO priority 70" in report.stdout
    assert "2048 Hz (period 488.3 us) for 1 s" in report.stdout


def test_options_override_the_file(tmp_path):
    r = check("--rate", "4096", conf="RTHS_RATE=2048\n", tmp_path=tmp_path)
    assert "is this PC fit for 4096 Hz" in r.stdout


def test_lines_agree_with_the_kernel(report):
    v, _ = parse(report.stdout)
    uname_v = os.uname().version
    rt = "PREEMPT_RT" in uname_v or Path("/sys/kernel/realtime").exists()
    assert v["kernel"][0] == ("PASS" if rt else "FAIL")
    iso = Path("/sys/devices/system/cpu/isolated").read_text().strip()
    assert (v["isolation"][0] == "WARN") == (not iso or "0" not in re.split(r"[,-]", iso)), v["isolation"]
    cs = Path("/sys/devices/system/clocksource/clocksource0/current_clocksource").read_text().strip()
    assert v["clocksource"][1].startswith(cs)
    assert (v["clocksource"][0] == "PASS") == (cs == "tsc")
    gov = Path("/sys/devices/system/cpu/cpu0/cpufreq/scaling_governor")
    if gov.exists():
        assert gov.read_text().strip() in v["governor"][1]
    hv = "hypervisor" in Path("/proc/cpuinfo").read_text()
    assert v["machine"][0] == ("WARN" if hv else "PASS")
    # IRQs whose (effective) affinity includes CPU 0, counted as the check does
    n_on = 0
    for d in Path("/proc/irq").iterdir():
        if not d.name.isdigit():
            continue
        eff = d / "effective_affinity_list"
        txt = eff.read_text().strip() if eff.exists() else ""
        if not txt:
            txt = (d / "smp_affinity_list").read_text().strip()
        cpus = set()
        for part in txt.split(","):
            a, _, b = part.partition("-")
            cpus |= set(range(int(a), int(b or a) + 1))
        n_on += 0 in cpus
    if n_on == 0:
        assert v["irq-affinity"][0] == "PASS"
    else:
        assert v["irq-affinity"][1].startswith(f"{n_on} of ")
    # SCHED_FIFO and mlock: what this process is allowed, tried the same way
    if os.geteuid() == 0:
        assert v["sched-fifo"][0] == "PASS" and v["mlock"][0] == "PASS"


def test_latency_histogram_counts(report):
    out = report.stdout
    m = re.search(r"for 1 s, .*: (\d+) wake-ups, (\d+) periods missed", out)
    wake, missed = int(m.group(1)), int(m.group(2))
    assert wake + missed == 2048  # exactly seconds * rate periods, each woken or missed
    hist = [int(c) for c in re.findall(r"hist \[[^)]*\) us\s+(\d+)", out)]
    assert len(hist) == 12 and sum(hist) == wake
    p = re.search(r"p50 ([\d.]+)  p99 ([\d.]+)  p99\.9 ([\d.]+)  max ([\d.]+)", out)
    p50, p99, p999, mx = map(float, p.groups())
    assert 0 <= p50 <= p99 <= p999 <= mx + 0.1  # percentiles: 0.1 us bins, upper edge
    v, _ = parse(out)
    period = 1e6 / 2048
    if missed:
        assert v["latency"][0] == "FAIL"
    elif mx < 0.25 * period:
        assert v["latency"][0] == "PASS"


def test_bad_configuration_names_the_key(tmp_path):
    r = check(conf="RTHS_RATE=12\n", tmp_path=tmp_path)
    assert r.returncode == 2 and "RTHS_RATE=12" in r.stderr and "[256, 20000]" in r.stderr
    r = check(conf="RTHS_CPU=x\n", tmp_path=tmp_path)
    assert r.returncode == 2 and "RTHS_CPU=x" in r.stderr
    r = subprocess.run([str(BIN), "--check", "--config", str(tmp_path / "none")], capture_output=True, text=True)
    assert r.returncode == 2 and "none" in r.stderr
    r = subprocess.run([str(BIN), "--check", "--check-seconds", "0"], capture_output=True, text=True)
    assert r.returncode == 2 and "--check-seconds" in r.stderr
    r = subprocess.run([str(BIN), "--check", "--bogus", "1"], capture_output=True, text=True)
    assert r.returncode == 2 and "--bogus" in r.stderr


def test_check_takes_the_service_command_line(tmp_path):
    """--check appended to the service's options: the run options are accepted and
    ignored (no key file is opened, no LCM socket, no I/O backend)."""
    r = check("--io", "shm:none", "--lcm-url", "udpm://239.255.76.67:7667?ttl=0", "--key",
              str(tmp_path / "missing"), "--cpu", "0", "--hold-timeout", "1", conf="", tmp_path=tmp_path)
    assert r.returncode in (0, 1), r.stderr
    assert "summary:" in r.stdout
