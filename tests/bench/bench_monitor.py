"""Benchmark: CPU use of `rths monitor` while the target streams 4096 Hz telemetry
(make bench -> docs/benchmarks.md).

Inside a private network namespace (tests/link/privnet.py): rths-target at 4096 Hz
(--io loopback), `rths monitor` subscribed to it, and 5 WebSocket viewers (this process:
not counted) receiving every push.  Two cases: the whole channel table (67 channels: a
target without a configuration streams every channel) and an actuator-only
configuration armed and running (9 channels).  The monitor's CPU time (utime + stime of
its process, /proc) over the window, as a share of one core.  Requirement: < 25 %."""
from __future__ import annotations

import asyncio
import os
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "host"))
sys.path.insert(0, str(ROOT / "tests" / "link"))
WINDOW_S = float(os.environ.get("RTHS_BENCH_MONITOR_S", "20"))
VIEWERS = 5


def cpu_s(pid: int) -> float:
    f = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(f[11]) + int(f[12])) / os.sysconf("SC_CLK_TCK")


async def viewers(url: str, seconds: float) -> int:
    import aiohttp
    n = 0

    async def one():
        nonlocal n
        async with aiohttp.ClientSession() as s:
            async with s.ws_connect(url.replace("http://", "ws://").replace("/?", "/ws?")) as ws:
                t0 = time.monotonic()
                while time.monotonic() - t0 < seconds:
                    try:
                        m = await asyncio.wait_for(ws.receive(), timeout=1.0)
                    except asyncio.TimeoutError:
                        continue
                    if m.type == aiohttp.WSMsgType.TEXT:
                        n += 1
    await asyncio.gather(*(one() for _ in range(VIEWERS)))
    return n


def measure(url_lcm: str, case: str, setup) -> dict:
    from rths.link import Target
    env = dict(os.environ, PYTHONPATH=str(ROOT / "host"))
    mon = subprocess.Popen([sys.executable, "-m", "rths.cli", "monitor", "--lcm-url", url_lcm, "--port", "0"],
                           stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env, cwd=ROOT)
    try:
        viewer = None
        while viewer is None:
            line = mon.stdout.readline()
            if not line:
                raise RuntimeError("monitor did not start")
            m = re.match(r"^viewer:\s+(\S+)", line)
            viewer = m.group(1) if m else None
        with Target(url_lcm) as t:
            t.status(timeout=5)
            setup(t)
            time.sleep(2.0)                               # the monitor has seen the channel table
            c0, w0 = cpu_s(mon.pid), time.monotonic()
            s0 = t.status()
            msgs = asyncio.run(viewers(viewer, WINDOW_S))
            c1, w1 = cpu_s(mon.pid), time.monotonic()
            s1 = t.status()
            tab = t.channel_table
        return {"case": case, "cpu_pct": 100.0 * (c1 - c0) / (w1 - w0), "window_s": w1 - w0,
                "samples": s1.telem_seq - s0.telem_seq, "channels": len(tab.names) if tab else 0,
                "pushes": msgs / VIEWERS}
    finally:
        mon.terminate()
        mon.wait(timeout=10)


def main() -> int:
    import privnet
    from privnet import URL
    tgt = ROOT / "build" / "bin" / "rths-target"
    if not tgt.exists():
        print("## Monitor CPU\n\n(rths-target not built)")
        return 0
    rows = []
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        try:
            holder = privnet.holder(Path(d))
            pid = holder.__enter__()
        except BaseException as e:  # noqa: BLE001 -- pytest.skip/fail outside pytest
            print(f"## Monitor CPU\n\n(no private network namespace: {e})")
            return 0
        try:
            with privnet.inside(pid):
                tp = subprocess.Popen([str(tgt), "--rate", "4096", "--lcm-url", URL, "--io", "loopback",
                                       "--host-policy", "continue"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                try:
                    rows.append(measure(URL, "IDLE, whole table", lambda t: None))

                    def run(t):
                        from rths.schema import actuator_only_blob
                        t.upload(actuator_only_blob(4096, WINDOW_S + 30, 0.01, [0.0], stroke=0.1, v_max=1.0,
                                                    overrun_budget=10 ** 9))
                        t.load()
                        t.arm_and_start()
                    rows.append(measure(URL, "RUNNING, actuator-only configuration", run))
                finally:
                    tp.terminate()
                    tp.wait(timeout=15)
        finally:
            holder.__exit__(None, None, None)
    print("## Monitor CPU (`rths monitor` at 4096 Hz telemetry, bench_monitor.py)\n")
    print(f"rths-target --rate 4096 (loopback I/O) in a private network namespace; `rths monitor` "
          f"(display 128 Hz: every 32nd sample, pushed at 10 Hz) with {VIEWERS} WebSocket viewers; CPU time "
          f"of the monitor process over {WINDOW_S:.0f} s as a share of one core. Requirement < 25 %. "
          "Shared VM: indicative.\n")
    print("| case | channels | samples/s | pushes/s per viewer | monitor CPU (% of one core) |")
    print("|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['case']} | {r['channels']} | {r['samples'] / r['window_s']:.0f} | "
              f"{r['pushes'] / r['window_s']:.1f} | {r['cpu_pct']:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
