"""`rths sweep SWEEP.toml`: run a parameter sweep of SIL cases on Dask (rths.sweep)."""
from __future__ import annotations

import sys


def _cmd_sweep(a):
    from .. import sweep as S
    try:
        sw = S.load_sweep(a.file, out=a.out, validate=True)
    except S.SweepError as e:
        print(f"rths sweep: {e}", file=sys.stderr)
        return 2
    print(f"sweep {sw.name}: {len(sw.cases)} cases ({sw.mode}; axes "
          f"{', '.join(f'{x.name} [{x.kind}]' for x in sw.axes)}), base {sw.base_path}")
    if a.list:
        for c in sw.cases:
            print(f"  {c.index:5d} {c.id}  {S._params_str(c.params)}")
        return 0
    where = a.scheduler or f"LocalCluster ({a.workers or 'all cores'} worker processes, 1 thread each)"
    print(f"running on {where}; results in {sw.out}")
    try:
        r = S.run_sweep(sw, scheduler=a.scheduler, n_workers=a.workers, progress=not a.quiet,
                        restart=a.restart, plots=not a.no_plots, trace_dir=a.trace)
    except S.SweepError as e:
        print(f"rths sweep: {e}", file=sys.stderr)
        return 2
    t = r.table.to_pydict() if r.table is not None else {"final_state": [], "stable": []}
    states = {}
    for s in t["final_state"]:
        states[s] = states.get(s, 0) + 1
    if r.plan is not None:
        print(f"cases: {'compiled whole (' + r.plan.reason + ')' if r.plan.full else 'base compiled once, values patched'}")
    print(f"{r.n_run} cases run, {r.n_skipped} already done, {r.wall_s:.1f} s; "
          f"final states: {', '.join(f'{k} {v}' for k, v in sorted(states.items()))}; "
          f"stable {sum(bool(x) for x in t['stable'])}/{len(t['stable'])}")
    print(f"wrote {sw.out / 'results.parquet'}")
    for p in r.plots:
        print(f"wrote {p}")
    return 0 if "ERROR" not in states else 1


def register(subparsers):
    """Register `rths sweep` on an argparse subparsers object."""
    s = subparsers.add_parser(
        "sweep", help="parameter sweep of SIL runs on Dask (Parquet table + summary plots)",
        description="Run every case of a sweep file (a base test TOML and axes overriding its keys: "
                    "ground motions, PGA, delay, estimation errors, integrator, compensator, any key path) "
                    "as a lockstep SIL test on Dask workers. Finished cases are appended to "
                    "OUT/parts/*.parquet as they finish; rerunning skips them. docs/user-guide.md 'Sweeps'.")
    s.add_argument("file", help="sweep file (TOML)")
    s.add_argument("--scheduler", help="address of a running Dask scheduler (tcp://HOST:8786); "
                                       "default: a LocalCluster on this machine")
    s.add_argument("--workers", type=int, help="LocalCluster worker processes (default: the core count)")
    s.add_argument("--out", help="results folder (default: [sweep] out, or <sweep stem>.results beside the file)")
    s.add_argument("--restart", action="store_true", help="discard earlier results of this folder")
    s.add_argument("--list", action="store_true", help="list the cases (id, parameters) and exit")
    s.add_argument("--no-plots", action="store_true", help="skip the summary PNGs")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.add_argument("--trace", metavar="DIR",
                   help="append 'start|end CASE_ID PID' per case execution to DIR/trace.log "
                        "(which worker process ran what, reruns after a lost worker); DIR must be "
                        "reachable by the workers")
    s.set_defaults(func=_cmd_sweep)
    return s
