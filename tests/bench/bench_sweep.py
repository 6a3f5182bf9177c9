"""Benchmark of `rths sweep` (host/rths/sweep/): the per-case overhead over a bare SIL run
and cases per second on 1 and 2 Dask worker processes.  Prints the markdown section
"Sweeps" (make bench collects it into docs/benchmarks.md).  About 40 s on a 2-core VM.

The bare run is `sil.run_blob` of a compiled blob in this process.  The sweep runs on a
LocalCluster of worker processes (1 thread each; rths.sweep.execute.local_cluster): the
plan (rths.sweep.plan: the base compiled once, each case's axis values patched, validated
and encoded), several cases per task, one Parquet part per batch.  Sweeps on 1 and on 2
workers alternate (1, 2, 1, 2, ...; a fresh cluster each, warmed before), each 1-worker
sweep right after REPEAT_BARE bare runs, so that a change of the machine's load hits both
sides of each ratio alike.  Per sweep the table lists the CPU the rest of the machine used
meanwhile ("others": the cores' busy time from /proc/stat less this process's and the
workers'), the measure of how shared the run was.  The best sweep of each counts."""
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "host"))

N_BARE = 15
REPEAT = 4            # sweeps per worker count, alternating: the best wall counts
REPEAT_BARE = 15      # bare runs just before each 1-worker sweep (their median, in a fresh process)

SWEEP = """
[sweep]
name = "bench"
base = "{base}"
[set]
"ground_motion.file" = "{gm}"
[[axis]]
kind = "period"
values = [{periods}]
zeta = 0.02
[[axis]]
kind = "delay"
linspace = ["0 ms", "14 ms", 64]
"""

def load():
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def _busy_s():
    """CPU seconds the machine's cores spent busy so far (/proc/stat; None elsewhere)."""
    try:
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    idle = v[3] + (v[4] if len(v) > 4 else 0)
    return (sum(v[:8]) - idle) / os.sysconf("SC_CLK_TCK")


def _cpu_s(pids):
    """CPU seconds (user + system, children included) of the processes pids."""
    import psutil
    t = 0.0
    for pid in pids:
        try:
            c = psutil.Process(pid).cpu_times()
            t += c.user + c.system + c.children_user + c.children_system
        except psutil.Error:
            pass
    return t


PERIODS_320 = ["0.3 s", "0.5 s", "0.8 s", "1.2 s", "2 s"]
PERIODS_1280 = [f"{0.3 + 0.1 * k:.1f} s" for k in range(20)]   # 0.3-2.2 s


def main(periods=PERIODS_320):
    from rths import sil, sweep as S
    from rths.groundmotion import find_ground_motion_dir
    from rths.sweep import plan as P
    gm = find_ground_motion_dir(ROOT) or find_ground_motion_dir(Path("/work/main"))
    np_ = len(periods)
    if periods is PERIODS_320:
        print("## Sweeps\n")
        print("`rths sweep` (tests/bench/bench_sweep.py).\n")
    else:
        print(f"\n### The same sweep with {64 * np_} cases ({np_} periods 0.3-2.2 s x 64 delays): throughput "
              "with the fixed costs of a sweep (cluster warm-up aside: submit, the first and last "
              "tasks, the results table, ~40 ms) spread over more cases\n")
    if gm is None:
        print("(skipped: shared ground motions not found; set RTHS_GM_DIR)")
        return 0
    from distributed import Client
    tmp = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    p = tmp / "bench.toml"
    p.write_text(SWEEP.format(base=ROOT / "hil" / "scenarios" / "sweep_base_sdof.toml",
                              gm=gm / "elCentro.AT2", periods=", ".join(f'"{x}"' for x in periods)))
    load0 = load()
    t0 = time.perf_counter()
    sw = S.load_sweep(p, out=tmp / "out")
    t_load = time.perf_counter() - t0
    n = len(sw.cases)
    assert not sw.plan.full, sw.plan.reason

    # bare SIL run: a compiled blob, each time in a fresh process (no parse, no figures, no
    # Dask): with the workers' allocator setting (rths.sweep.execute._tune_malloc: the SIL
    # context by mmap) made before its first run, as in a worker, and in a plain process
    # (glibc's default: the context from the heap after the first run, cleared by calloc)
    from rths.sweep import execute as E
    desc, blob = S.case_blob(sw.base_data, sw.base_path, sw.cases[n // 2].ops)
    (tmp / "blob.bin").write_bytes(blob)

    def bare_run(tuned: bool, runs: int = N_BARE) -> float:
        code = ("import sys, time, statistics; sys.path.insert(0, sys.argv[3]); from rths import sil\n"
                "if sys.argv[4] == '1':\n from rths.sweep import execute; execute._tune_malloc()\n"
                "b = open(sys.argv[1], 'rb').read(); d = float(sys.argv[2]); ts = []\n"
                "for _ in range(%d):\n t = time.perf_counter(); sil.run_blob(b, duration_hint=d); "
                "ts.append(time.perf_counter() - t)\nprint(statistics.median(ts))" % runs)
        import subprocess
        return float(subprocess.run([sys.executable, "-c", code, str(tmp / "blob.bin"), str(desc.duration + 60.0),
                                     str(ROOT / "host"), "1" if tuned else "0"],
                                    capture_output=True, text=True, check=True).stdout)

    t_bare_plain = bare_run(False)
    t_bare = bare_run(True)
    E._tune_malloc()          # this process too, from here on (the in-process cases below)
    # ... of which the creation of the SIL context (rths_sil_create: allocate and configure
    # the firmware + emulator state), in this process
    import ctypes as C
    lib = sil.library()
    cr = []
    for _ in range(N_BARE):
        err, code = C.c_char_p(), C.c_int(0)
        t = time.perf_counter()
        h = lib.rths_sil_create(blob, len(blob), C.byref(err), C.byref(code))
        cr.append(time.perf_counter() - t)
        lib.rths_sil_destroy(h)
    t_create = statistics.median(cr)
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

    # one cluster at a time: a second LocalCluster in this process delays the first one's
    # results (measured: 0.1-0.2 s at the end of every sweep)
    runs = {1: [], 2: []}
    starts = {1: [], 2: []}
    info = {}
    for _ in range(REPEAT):
        for nw in (1, 2):
            t = time.perf_counter()
            cluster = S.local_cluster(nw)
            client = Client(cluster)
            starts[nw].append(time.perf_counter() - t)
            try:
                # warm the workers (imports, the SIL library, buffers): once per process
                client.run(S.run_cases, pk, "warm", items[:2], sw.base_data, str(sw.base_path))
                pids = list(client.run(os.getpid).values()) + [os.getpid()]
                env = client.run(lambda: (os.environ.get("OPENBLAS_NUM_THREADS"), os.environ.get("OMP_NUM_THREADS")))
                info[nw] = (set(env.values()), {w["nthreads"] for w in client.scheduler_info()["workers"].values()})
                bare_now = bare_run(True, REPEAT_BARE) if nw == 1 else None
                la, b0, c0 = os.getloadavg()[0], _busy_s(), _cpu_s(pids)
                r = S.run_sweep(sw, client=client, progress=False, restart=True, plots=False)
                b1, c1 = _busy_s(), _cpu_s(pids)
            finally:
                client.close()
                cluster.close()
            assert r.n_run == n and not r.plan.full
            cs, ss = r.table.column("case_s").to_pylist(), r.table.column("sil_s").to_pylist()
            # the same sweep's own split: worker time around the SIL run + the wall no case used
            own = statistics.median(c - x for c, x in zip(cs, ss)) + max(0.0, r.wall_s - sum(cs) / nw) / n
            others = (max(0.0, (b1 - b0) - (c1 - c0)) / (r.wall_s * (os.cpu_count() or 1))
                      if b0 is not None else float("nan"))
            runs[nw].append(dict(wall=r.wall_s, own=own, sil=statistics.median(ss), bare=bare_now,
                                 others=others, load=la, ours=(c1 - c0) / r.wall_s))
    best = {nw: min(runs[nw], key=lambda x: x["wall"]) for nw in (1, 2)}
    w1 = best[1]["wall"] / n
    print(f"{n} cases (SDOF, 3 s of El Centro at 1024 Hz, KR-alpha, {np_} periods x 64 delays 0-14 ms); "
          f"load average (1, 5, 15 min) {load0} at the start, {load()} at the end, on "
          f"{os.cpu_count()} cores (shared machine: other engineers' builds and tests); "
          f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.\n")
    print("| quantity | value |")
    print("|---|---|")
    print(f"| loading the sweep file: parse, whole compile of every case (validation), the plan | "
          f"{t_load:.2f} s |")
    print(f"| bare SIL run (compiled blob, `sil.run_blob`, median of {N_BARE}), in a plain process | "
          f"{1000 * t_bare_plain:.2f} ms |")
    print(f"| bare SIL run with the workers' allocator setting (mmap threshold {E.MMAP_THRESHOLD >> 20} MiB: "
          f"the SIL context by mmap; median of {N_BARE}) | {1000 * t_bare:.2f} ms "
          f"(of which {1000 * t_create:.2f} ms creating the SIL context, `rths_sil_create`) |")
    print(f"| case preparation, whole compile (overrides, parse, compile, firmware check; median) | "
          f"{1000 * t_whole:.2f} ms |")
    print(f"| case preparation + figures with the plan (patch, validate, encode; key figures; median) | "
          f"{1000 * t_patch:.2f} ms |")
    print(f"| all {n} cases in this process with the plan (`run_cases`) | {1000 * t_inproc:.2f} ms per case "
          f"(SIL run {1000 * t_silw:.2f} ms) |")
    for nw in (1, 2):
        env, threads = info[nw]
        b = best[nw]
        print(f"| {nw} worker{'s' if nw > 1 else ''}: LocalCluster start, median of {REPEAT} (threads per worker "
              f"{'/'.join(map(str, sorted(threads)))}; OPENBLAS/OMP_NUM_THREADS {sorted(env)}) | "
              f"{statistics.median(starts[nw]):.2f} s |")
        print(f"| {nw} worker{'s' if nw > 1 else ''}: sweep wall (best of {REPEAT}: submit, run, Parquet parts, "
              f"results table) | {b['wall']:.3f} s = **{n / b['wall']:.1f} cases/s** (median SIL run in the worker "
              f"{1000 * b['sil']:.2f} ms; the rest of the machine used {100 * b['others']:.0f} % of the cores meanwhile) |")
    print(f"| **per-case overhead over a bare SIL run** (best 1-worker sweep: wall / cases - the median of "
          f"{REPEAT_BARE} bare runs just before it, in a fresh process with the workers' allocator setting) | **{1000 * (w1 - best[1]['bare']):.2f} ms** (goal <= 2 ms; "
          f"bare run then {1000 * best[1]['bare']:.2f} ms) |")
    print(f"| per-case overhead over the same sweep's SIL runs (best 1-worker sweep: wall / cases - "
          f"its median SIL run in the worker; no bare run measured at another moment) | "
          f"{1000 * (w1 - best[1]['sil']):.2f} ms |")
    print(f"| **per-case overhead within the 1-worker sweep** (median worker time around the SIL run "
          f"+ sweep wall not spent in cases / cases) | **{1000 * best[1]['own']:.2f} ms** (goal <= 2 ms) |")
    print(f"| **throughput 2 workers / 1 worker** (best / best) | **{best[1]['wall'] / best[2]['wall']:.2f}** "
          f"(goal >= 1.7) |")
    pairs = [a["wall"] / b["wall"] for a, b in zip(runs[1], runs[2])]
    print(f"| throughput 2 / 1 of each adjacent pair of sweeps | {', '.join(f'{x:.2f}' for x in pairs)} |")
    print("\nEvery sweep, in the order run (others: CPU the rest of the machine used meanwhile, "
          "% of the cores; ours: this process and the workers, cores busy on average):\n")
    print("| # | workers | load (1 min) | wall s | cases/s | median SIL run ms | overhead over bare ms "
          "| overhead within ms | others % | ours (cores) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    k = 0
    for i in range(REPEAT):
        for nw in (1, 2):
            x = runs[nw][i]
            k += 1
            ob = f"{1000 * (x['wall'] / n - x['bare']):.2f}" if x["bare"] is not None else ""
            ow = f"{1000 * x['own']:.2f}" if nw == 1 else ""
            print(f"| {k} | {nw} | {x['load']:.2f} | {x['wall']:.3f} | {n / x['wall']:.1f} | {1000 * x['sil']:.2f} "
                  f"| {ob} | {ow} | {100 * x['others']:.0f} | {x['ours']:.2f} |")
    if periods is not PERIODS_320:
        return 0
    print("\nThe overhead of a case is its patch (the base is compiled once per sweep), the generated "
          "validator, the encoder, the key figures (a task's cases in three phases: every blob, the "
          "runs back to back, the figures), and its share of the Dask task round trip (tasks of 32 "
          "cases down to 2, rths.sweep.batch_sizes) and of one Parquet write per batch of finished "
          "tasks. With two workers on two cores the driver, the scheduler and the rest of the "
          "machine compete with the workers (\"others\" above), so the speed-up is a lower bound "
          "of what an idle machine gives.")
    return 0


if __name__ == "__main__":
    # 320 cases (the sweep of earlier runs of this bench), then 1280 (steady-state throughput)
    sys.exit(main(PERIODS_320) or main(PERIODS_1280))
