"""Commands without a target: rths compile (test -> blob), rths sil (lockstep SIL run),
rths migrate (a test file of an older schema)."""
from __future__ import annotations

import sys
import time
from pathlib import Path

from .common import (EPILOG, EXIT_FAIL, EXIT_OK, check_output, default_out, load_test, overwrite_opt,
                     report_disk_full, set_opt)


def _cmd_compile(a):
    check_output(a.out, a)
    desc, blob, _ = load_test(a.test, a.set)
    from ..runfile import _atomic_write
    _atomic_write(Path(a.out), blob)
    print(f"{a.test}: {desc.n} DOFs, {len(desc.actuators)} actuator(s), {desc.rate_hz:g} Hz, "
          f"{desc.duration:g} s -> {a.out} ({len(blob)} bytes, config id "
          f"{int.from_bytes(blob[16:20], 'little'):08x})")
    return EXIT_OK


def _cmd_sil(a):
    import numpy as np
    from .. import runfile, sil
    from ..runsummary import nan_figures, print_summary, run_plots, run_summary
    runfile.prefetch_git_describe()          # answered while the run goes on
    desc, blob, text = load_test(a.test, a.set)
    path = Path(a.output) if a.output else default_out(a.test, "sil")
    check_output(path, a)
    t0 = time.perf_counter()
    out = sil.run_blob(blob, duration_hint=desc.duration + 60.0)
    secs = time.perf_counter() - t0
    data = {k: v for k, v in out.items() if isinstance(v, np.ndarray)}
    data["seq"] = np.arange(len(data["state"]), dtype=np.int64)
    s = run_summary(desc, data, final_state=out["final_state"],
                    fault=int(data["fault"][-1]) if len(data["fault"]) else 0)
    s["wall_s"] = secs
    print(f"SIL run of {a.test}: {secs:.4g} s wall for {desc.duration:g} s simulated "
          f"({desc.duration / secs:.4g}x real time)")
    print_summary(s)
    try:
        runfile.write_spooled(path, data, columns=["seq"] + [k for k in data if k != "seq"],
                              toml_text=text, blob=blob, summary=s, mat=a.mat, monitor=desc.monitor,
                              attrs={"kind": "sil", "test_name": desc.name, "rate_hz": desc.rate_hz})
    except runfile.DiskFull as e:
        return report_disk_full(e)
    print(f"wrote {path}" + (f" and {path.with_suffix('.mat')}" if a.mat else ""))
    bad = nan_figures(s)
    if bad:
        print(f"rths sil: error: the run's summary holds NaN or Inf ({', '.join(bad)}): the run "
              "diverged or a channel is not finite; the data are in the run file", file=sys.stderr)
        return EXIT_FAIL
    if a.plots:
        for p in run_plots(data, a.plots, desc.name):
            print(f"wrote {p}")
    return EXIT_OK if s["final_state"] == "DONE" and s["samples_received"] == s["samples_expected"] else EXIT_FAIL


def _cmd_migrate(a):
    from ..migrate import migrate_text
    src = Path(a.test)
    if not src.exists():
        from ..testdesc import TestFileError
        raise TestFileError(f"{src}: file not found")
    new, changes = migrate_text(src.read_text())
    out = src if a.in_place else (Path(a.output) if a.output else None)
    if out is None:
        sys.stdout.write(new)
    else:
        if out != src:
            check_output(out, a)
        from ..runfile import _atomic_write
        _atomic_write(out, new.encode())
    for c in changes:
        print(f"rths migrate: {src}: {c}", file=sys.stderr)
    print(f"rths migrate: {len(changes)} change(s)" + (f" -> {out}" if out else ""), file=sys.stderr)
    return EXIT_OK


def register(sub):
    c = sub.add_parser("compile", help="validate a test description and write its blob", epilog=EPILOG,
                       description="Read TEST.toml (units checked, every key validated) and write the "
                                   "configuration blob the target and the SIL runner consume.")
    c.add_argument("test")
    c.add_argument("out")
    set_opt(c)
    overwrite_opt(c)
    c.set_defaults(func=_cmd_compile)

    s = sub.add_parser("sil", help="lockstep SIL run -> run file", epilog=EPILOG,
                       description="Run the test on the lockstep SIL runner (the firmware tick and the "
                                   "emulator of [emulator] in one process, deterministic) and write a run "
                                   "file of the same format as a real run.")
    s.add_argument("test")
    set_opt(s)
    s.add_argument("-o", "--output", help="run file (default runs/<test>-sil-<time>.h5)")
    s.add_argument("--mat", action="store_true", help="also write a MATLAB .mat beside it")
    s.add_argument("--plots", metavar="DIR", help="write PNG plots here")
    overwrite_opt(s)
    s.set_defaults(func=_cmd_sil)

    m = sub.add_parser("migrate", help="rewrite a test file of an older schema for this one",
                       epilog=EPILOG,
                       description="Convert a test description of an older configuration schema: a "
                                   "bare number where schema 2 wants a unit becomes the same value with "
                                   "its SI unit (\"0.4\" -> \"0.4 m/s**2\"), MR max/safe get A or V, "
                                   "[test] schema is written.  Lists every change on stderr; the numbers "
                                   "are unchanged.  Without -o / --in-place the result goes to stdout.")
    m.add_argument("test")
    m.add_argument("-o", "--output", help="write the converted file here")
    m.add_argument("--in-place", action="store_true", help="rewrite TEST itself")
    overwrite_opt(m)
    m.set_defaults(func=_cmd_migrate)
