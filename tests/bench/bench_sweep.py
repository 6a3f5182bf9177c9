"""Benchmark of `rths sweep` (host/rths/sweep/): the per-case overhead over a bare SIL run
and cases per second on 1 and 2 Dask worker processes.  Prints the markdown section
"Sweeps" (make bench collects it into docs/benchmarks.md).  About 30 s on a 2-core VM.

The bare run is `sil.run_blob` of a compiled blob in this process.  The sweep runs on a
LocalCluster of worker processes (1 thread each): the plan (rths.sweep.plan: the base
compiled once, each case's axis values patched, validated and encoded), several cases
per task, one Parquet part per batch.  Overhead per case = sweep wall / cases - bare run.
The machine is shared: the load average is printed beside the numbers."""
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "host"))

N_BARE = 15
REPEAT = 3            # sweeps per worker count: the best wall counts (the machine is shared)

SWEEP = """
[sweep]
name = "bench"
base = "{base}"
[set]
"ground_motion.file" = "{gm}"
[[axis]]
kind = "period"
values = ["0.3 s", "0.5 s", "0.8 s", "1.2 s", "2 s"]
zeta = 0.02
[[axis]]
kind = "delay"
linspace = ["0 ms", "14 ms", 64]
"""


def load():
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def main():
    from rths import sil, sweep as S
    from rths.groundmotion import find_ground_motion_dir
    from rths.sweep import plan as P
    gm = find_ground_motion_dir(ROOT) or find_ground_motion_dir(Path("/work/main"))
    print("## Sweeps\n")
    print("`rths sweep` (tests/bench/bench_sweep.py).\n")
    if gm is None:
        print("(skipped: shared ground motions not found; set RTHS_GM_DIR)")
        return 0
    from distributed import Client, LocalCluster
    tmp = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    p = tmp / "bench.toml"
    p.write_text(SWEEP.format(base=ROOT / "hil" / "scenarios" / "sweep_base_sdof.toml",
                              gm=gm / "elCentro.AT2"))
    load0 = load()
    t0 = time.perf_counter()
    sw = S.load_sweep(p, out=tmp / "out")
    t_load = time.perf_counter() - t0
    n = len(sw.cases)
    assert not sw.plan.full, sw.plan.reason

    # bare SIL run: a compiled blob, run in this process (no parse, no figures, no Dask)
    desc, blob = S.case_blob(sw.base_data, sw.base_path, sw.cases[n // 2].ops)
    bare = []
    for _ in range(N_BARE):
        t = time.perf_counter()
        sil.run_blob(blob, duration_hint=desc.duration + 60.0)
        bare.append(time.perf_counter() - t)
    t_bare = statistics.median(bare)
    # the cases in this process: whole compile per case vs the plan
    whole = [S.run_case(sw.base_data, str(sw.base_path), c.ops) for c in sw.cases[:10]]
    t_whole = statistics.median(f["case_s"] - f["sil_s"] for f in whole)
    pk = P.pack(sw.plan)
    items = [(c.id, c.axis_ops, c.ops) for c in sw.cases]
    t = time.perf_counter()
    figs = S.run_cases(pk, "bench", items, sw.base_data, str(sw.base_path))
    t_inproc = (time.perf_counter() - t) / n
    t_patch = statistics.median(f["case_s"] - f["sil_s"] for f in figs)
    t_silw = statistics.median(f["sil_s"] for f in figs)

    rows = []
    for nw in (1, 2):
        t = time.perf_counter()
        cluster = LocalCluster(n_workers=nw, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=40)
        client = Client(cluster)
        t_start = time.perf_counter() - t
        try:
            # warm the workers (imports, the SIL library, buffers): once per process
            client.run(S.run_cases, pk, "warm", items[:1], sw.base_data, str(sw.base_path))
            walls = []
            for _ in range(REPEAT):
                r = S.run_sweep(sw, client=client, progress=False, restart=True, plots=False)
                assert r.n_run == n and not r.plan.full
                cs, ss = r.table.column("case_s").to_pylist(), r.table.column("sil_s").to_pylist()
                # the same sweep's own split: worker time around the SIL run + the wall no case used
                own = statistics.median(c - x for c, x in zip(cs, ss)) + max(0.0, r.wall_s - sum(cs) / nw) / n
                walls.append((r.wall_s, own))
            in_worker = statistics.median(r.table.column("sil_s").to_pylist())
            wall, own = min(walls)
        finally:
            client.close()
            cluster.close()
        rows.append((nw, t_start, wall, n / wall, in_worker, own))
    w1 = rows[0][2] / n
    print(f"{n} cases (SDOF, 3 s of El Centro at 1024 Hz, KR-alpha, 5 periods x 64 delays 0-14 ms); "
          f"load average (1, 5, 15 min) {load0} at the start, {load()} at the end, on "
          f"{os.cpu_count()} cores (shared machine: other engineers' builds and tests).\n")
    print("| quantity | value |")
    print("|---|---|")
    print(f"| loading the sweep file: parse, whole compile of every case (validation), the plan | "
          f"{t_load:.2f} s |")
    print(f"| bare SIL run (compiled blob, `sil.run_blob`, median of {N_BARE}) | {1000 * t_bare:.2f} ms |")
    print(f"| case preparation, whole compile (overrides, parse, compile, firmware check; median) | "
          f"{1000 * t_whole:.2f} ms |")
    print(f"| case preparation + figures with the plan (patch, validate, encode; key figures; median) | "
          f"{1000 * t_patch:.2f} ms |")
    print(f"| all {n} cases in this process with the plan (`run_cases`) | {1000 * t_inproc:.2f} ms per case "
          f"(SIL run {1000 * t_silw:.2f} ms) |")
    for nw, ts, wall, cps, iw, _ in rows:
        print(f"| {nw} worker{'s' if nw > 1 else ''}: LocalCluster start | {ts:.2f} s |")
        print(f"| {nw} worker{'s' if nw > 1 else ''}: sweep wall (best of {REPEAT}: submit, run, Parquet parts, "
              f"results table) | {wall:.3f} s = **{cps:.1f} cases/s** (median SIL run in the worker "
              f"{1000 * iw:.2f} ms) |")
    print(f"| **per-case overhead over a bare SIL run** (1 worker: wall / cases - bare run) | "
          f"{1000 * (w1 - t_bare):.2f} ms (the bare run measured before, at another load) |")
    print(f"| **per-case overhead within the 1-worker sweep** (median worker time around the SIL run "
          f"+ sweep wall not spent in cases / cases) | **{1000 * rows[0][5]:.2f} ms** (goal <= 2 ms) |")
    print(f"| **throughput 2 workers / 1 worker** | **{rows[1][3] / rows[0][3]:.2f}** (goal >= 1.7) |")
    print("\nThe overhead of a case is its patch (the base is compiled once per sweep), the generated "
          "validator, the encoder, the key figures, and its share of the Dask task round trip and "
          "of one Parquet write per batch. With two workers on two shared cores the driver, the "
          "scheduler and the other engineers' load compete with the workers, so the speed-up is a "
          "lower bound of what an idle machine gives.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
