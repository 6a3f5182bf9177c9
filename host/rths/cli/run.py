"""rths run: the whole real-time run on rths-target (check, upload, load, arm, start,
gather with a progress bar, summary, run file)."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .common import (EPILOG, EXIT_FAIL, EXIT_OK, EXIT_TIMEOUT, EXIT_USAGE, DeferInterrupts, SpoolPump,
                     check_output, default_out, link_opts, load_test, overwrite_opt, report_disk_full,
                     set_opt, target)


def _gather(t, desc, expected, quiet=False, timeout=None):
    """Progress until a heartbeat reports DONE/HOLD/ABORTED; then wait for the tail."""
    from ..link import TargetTimeout
    from ..progress import LiveTelemetry, RunProgress
    live = LiveTelemetry(t)
    bar = None if quiet else RunProgress(expected)
    deadline = time.monotonic() + (timeout if timeout else desc.duration * 3 + 60)
    st = None
    try:
        while True:
            st = t.status()  # TargetTimeout after heartbeat_timeout without a heartbeat
            live.poll()
            if bar:
                bar.update(live.running, live.rms_pct, st.state_name)
            if st.state_name in ("DONE", "HOLD", "ABORTED"):
                break
            if time.monotonic() > deadline:
                raise TargetTimeout(f"run not finished after {deadline:.0f} s (state {st.state_name})")
        # the tail: wait until every sample produced so far arrived (bounded)
        end_seq = st.telem_seq
        t_end = time.monotonic() + 3.0
        while time.monotonic() < t_end:
            time.sleep(0.05)
            live.poll()
            with t._cv:
                last = max((b[0] + b[1] for b in (t._rec or [])), default=0)
            if last >= end_seq:
                break
        time.sleep(0.1)
        live.poll()
        if bar:
            bar.update(live.running, live.rms_pct, st.state_name, force=True)
    finally:
        if bar:
            bar.close()
    return st


def _cmd_run(a):
    from ..preflight import stability_check
    from ..runsummary import expected_running
    from ..link import TargetTimeout
    if a.force:
        print("rths run: --force is gone: the stability override is --run-unstable", file=sys.stderr)
        return EXIT_USAGE
    desc, blob, text = load_test(a.test, a.set, real_target=True)
    path = Path(a.output) if a.output else default_out(a.test, "run")
    check_output(path, a)
    verdict, msg = stability_check(desc)
    print(msg)
    if verdict is False and not a.run_unstable:
        print("rths run: refusing a test predicted unstable (--run-unstable to run it anyway)",
              file=sys.stderr)
        return EXIT_FAIL
    t = target(a)
    try:
        st = t.status()
        if abs(st.rate_hz - desc.rate_hz) > 1e-6 * desc.rate_hz:
            print(f"rths run: the target ticks at {st.rate_hz:g} Hz, the test needs {desc.rate_hz:g} Hz "
                  f"(rths-target --rate {desc.rate_hz:g})", file=sys.stderr)
            return EXIT_FAIL
        if st.state_name in ("ARMED", "RUNNING"):
            print(f"rths run: the target is {st.state_name}: stop it first (rths stop / rths hold)",
                  file=sys.stderr)
            return EXIT_FAIL
        up = t.upload(blob)
        print(f"uploaded {len(blob)} bytes in {up.chunks} chunk(s), {up.seconds:.2f} s "
              f"(config id {up.config_id:08x}), resent {up.resent}")
        t.load()
        st0 = t.status()
        t.start_recording()
        pump = SpoolPump(t, path, attrs={"kind": "run", "test_name": desc.name,
                                         "rate_hz": desc.rate_hz})
        interrupted = False
        lost_target = None
        defer = DeferInterrupts("rths run")
        try:
            t.arm_and_start()
            print(f"running {desc.name}: {desc.duration:g} s at {desc.rate_hz:g} Hz", file=sys.stderr)
            try:
                st = _gather(t, desc, expected_running(desc), quiet=a.quiet)
            except KeyboardInterrupt:
                interrupted = True
                defer.__enter__()             # from here on the run is saved whatever comes
                print("\nrths run: interrupted: HOLD", file=sys.stderr)
                t.request("hold", check=False)
                st = t.wait_state("HOLD", "DONE", "ABORTED", timeout=5.0)
                time.sleep(0.5)
            except TargetTimeout as e:       # the target went silent mid-run: keep what arrived
                lost_target = e
                st = t.last_status
        finally:
            spool = pump.stop()
            rec = t.stop_recording()
        st1 = t.last_status
    finally:
        t.close()
    if not interrupted:
        defer.__enter__()
    try:
        return _finish(a, desc, blob, text, path, spool, rec, st, st0, st1, lost_target, interrupted)
    finally:
        defer.__exit__(None, None, None)


def _finish(a, desc, blob, text, path, spool, rec, st, st0, st1, lost_target, interrupted):
    from .. import runfile
    from ..runsummary import nan_figures, print_summary, run_plots, run_summary
    if lost_target is not None:
        print(f"rths run: target timeout during the run ({lost_target}); writing what was received",
              file=sys.stderr)
    data = {name: rec.column(name) for name in rec.channels}
    data["seq"] = rec.seq
    fault = max((int(x) for x in data["fault"]), default=0) if len(rec) else 0
    s = run_summary(desc, data, lost=rec.lost, gaps=rec.gaps, duplicates=rec.duplicates,
                    final_state=("TARGET_TIMEOUT" if lost_target is not None else st.state_name),
                    fault=fault)
    keys = ("overruns", "worst_wake_ns", "mean_wake_ns", "worst_tick_ns", "mean_tick_ns",
            "stale_reads", "telem_dropped", "hal_errors", "rt_fifo", "rt_mlock", "io")
    s["target_status"] = {k: getattr(st1, k) for k in keys} if st1 else {}
    if st1 and st0:
        s["target_status"]["overruns_during_run"] = st1.overruns - st0.overruns
        s["target_status"]["stale_reads_during_run"] = st1.stale_reads - st0.stale_reads
    print_summary(s)
    if st1:
        print(f"target: overruns {st1.overruns}, wake-up worst {st1.worst_wake_ns / 1000:.0f} us "
              f"mean {st1.mean_wake_ns / 1000:.1f} us, tick worst {st1.worst_tick_ns / 1000:.1f} us, "
              f"stale reads {st1.stale_reads}, telemetry dropped {st1.telem_dropped}")
    try:
        runfile.finish(spool, data, toml_text=text, blob=blob, summary=s, mat=a.mat, monitor=desc.monitor,
                       attrs={"kind": "run", "test_name": desc.name, "rate_hz": desc.rate_hz,
                              "lcm_url": a.lcm_url})
    except runfile.DiskFull as e:
        return report_disk_full(e)
    print(f"wrote {path}" + (f" and {path.with_suffix('.mat')}" if a.mat else ""))
    bad = nan_figures(s)
    if bad:
        print(f"rths run: error: the run's summary holds NaN or Inf ({', '.join(bad)}): the run "
              "diverged or a channel is not finite; the data are in the run file", file=sys.stderr)
        return EXIT_FAIL
    if a.plots and s["samples_received"] > 1:
        for p in run_plots(data, a.plots, desc.name):
            print(f"wrote {p}")
    if lost_target is not None:
        return EXIT_TIMEOUT
    ok = (not interrupted and st.state_name == "DONE" and s["samples_lost"] == 0
          and s["samples_received"] == s["samples_expected"])
    return EXIT_OK if ok else EXIT_FAIL


def register(sub):
    r = sub.add_parser("run", help="run a test on rths-target (real time)", epilog=EPILOG,
                       description="Validate, check stability (refuses a test predicted unstable unless "
                                   "--run-unstable), upload, load, arm, start, gather the telemetry with a progress "
                                   "bar on stderr, report NPE/RMS, peak drifts and samples expected/received/"
                                   "lost, write the run file.  Exit 1 when the run did not end DONE with "
                                   "every sample.")
    r.add_argument("test")
    set_opt(r)
    link_opts(r)
    r.add_argument("-o", "--output", help="run file (default runs/<test>-run-<time>.h5)")
    r.add_argument("--mat", action="store_true", help="also write a MATLAB .mat beside it")
    r.add_argument("--plots", metavar="DIR", help="write PNG plots here")
    r.add_argument("--run-unstable", action="store_true",
                   help="run a test that the stability check predicts unstable (the actuator may "
                        "go unstable: be ready to HOLD)")
    r.add_argument("--force", action="store_true", help=argparse.SUPPRESS)  # gone: named clearly
    overwrite_opt(r)
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=_cmd_run)
