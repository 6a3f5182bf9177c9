"""Sweep execution: run the cases on Dask (or serially), write the Parquet parts and
the results table as cases finish, resume from the parts already written."""
from __future__ import annotations

import json
import os
import pickle
import time
from dataclasses import dataclass
from pathlib import Path

from ..progress import bar_for
from .figures import FIGURES, _blank_figures, key_figures, key_figures_many
from .plan import build as build_plan, pack
from .plots import summary_plots
from ..schema import ConfigError as ConfigErrorT
from .spec import Sweep, SweepError, case_blob


def run_case(base_data: dict, base_path: str, ops, case: str = "", trace_dir: str | None = None) -> dict:
    """Run one case compiled whole (in a worker process): overrides -> parse -> blob -> SIL
    -> key figures.  The reference path of the plan (run_cases) and its fallback.

    A configuration the SIL runner rejects gives final_state REJECTED, any other Python
    exception ERROR (with the message in 'error'); a dying process is Dask's to retry."""
    def prepare():
        return case_blob(base_data, Path(base_path), ops)
    return _run_batch([(case, prepare)], trace_dir)[0]


def run_cases(packed_plan: bytes, token: str, items, base_data: dict, base_path: str,
              trace_dir: str | None = None) -> list:
    """One Dask task: several cases in this worker process.  items: (case id, axis ops,
    ops) per case.  With a patching plan (rths.sweep.plan) a case is the base records
    with its axis values' patches, validated and encoded; without one (Plan.full) it is
    compiled whole like run_case.  Returns the key figures of every case, in order."""
    from . import plan as P
    pl = P.cached(token, packed_plan)
    jobs = []
    for cid, axis_ops, ops in items:
        if pl.full:
            def prepare(ops=ops):
                return case_blob(base_data, Path(base_path), ops)
        else:
            def prepare(axis_ops=axis_ops):
                try:
                    blob, info = P.case_config(pl, axis_ops)
                except ConfigErrorT as e:   # what the whole compile says: TestFileError
                    raise SweepError(f"case: {e}") from None
                return info, blob
        jobs.append((cid, prepare))
    return _run_batch(jobs, trace_dir)


HOLD_BYTES = 32 << 20   # SIL outputs held for their figures at once (run_cases' phases)


def _run_batch(jobs, trace_dir) -> list:
    """Cases in three phases: every blob (patch or compile: Python), the SIL runs back to
    back, then the key figures of the runs held (at most HOLD_BYTES of channels at once:
    more waits for its figures).  Each phase runs warm in the caches; run after run, a
    case's Python part interleaved with the runs it was ~1.8x slower (every run sweeps the
    caches).  Per case: sil_s the run, case_s the sum of its own three parts; the trace
    (--trace) has "start" before its run and "end" once its figures are done."""
    from .. import sil
    _tune_malloc()
    figs, ready = [], []
    for case, prepare in jobs:
        t0 = time.perf_counter()
        fig = _blank_figures()
        try:
            desc, blob = prepare()
        except Exception as e:  # a bug or bad input of this case: recorded, the sweep goes on
            fig.update(final_state="ERROR", error=f"{type(e).__name__}: {e}")
            desc = blob = None
        fig["case_s"] = time.perf_counter() - t0
        fig["worker"] = _worker_name()
        figs.append(fig)
        ready.append((case, desc, blob))
    held, nbytes = [], 0
    for k, (case, desc, blob) in enumerate(ready):
        if blob is None:
            continue
        fig = figs[k]
        _trace(trace_dir, "start", case)
        t1 = time.perf_counter()
        try:
            out = sil.run_blob(blob, duration_hint=desc.duration + 60.0)
        except sil.SilError as e:
            fig.update(final_state="REJECTED", error=str(e))
            out = None
        except Exception as e:
            fig.update(final_state="ERROR", error=f"{type(e).__name__}: {e}")
            out = None
        t2 = time.perf_counter()
        fig["case_s"] += t2 - t1
        if out is None:
            _trace(trace_dir, "end", case)
            continue
        fig["sil_s"] = t2 - t1
        held.append((fig, out, desc, case))
        nbytes += sum(v.nbytes for v in out.values() if hasattr(v, "nbytes"))
        if nbytes > HOLD_BYTES:
            _figures(held, trace_dir)
            held, nbytes = [], 0
    _figures(held, trace_dir)
    return figs


_OWN = ("sil_s", "case_s", "worker")


def _figures(held, trace_dir=None):
    """Key figures of the runs held, all at once (key_figures_many); a failure falls back
    to one by one, so that only the case at fault is an ERROR.  A case's trace 'end' is
    written here: once its figures are done."""
    t = time.perf_counter()
    try:
        many = key_figures_many([(out, desc) for _, out, desc, _ in held])
    except Exception:
        many = None
    dt = (time.perf_counter() - t) / max(1, len(held))
    for k, (fig, out, desc, case) in enumerate(held):
        t = time.perf_counter()
        try:
            kf = many[k] if many is not None else key_figures(out, desc)
            for key in _OWN:               # this module's columns, not the run's figures
                del kf[key]
            fig.update(kf)
        except Exception as e:
            fig.update(final_state="ERROR", error=f"{type(e).__name__}: {e}")
        fig["case_s"] += time.perf_counter() - t + (dt if many is not None else 0.0)
        _trace(trace_dir, "end", case)


def _task(packed_plan: bytes, token: str, packed_cases: bytes, trace_dir) -> dict:
    """The Dask task: run_cases with its cases pickled into one bytes argument (Dask then
    need not walk thousands of nested override values looking for task keys); returns the
    figures as columns (`_columns`): one numpy array per number column, one list per
    string column, a few hundred bytes per case to pickle instead of a dict each."""
    items, base_data, base_path = pickle.loads(packed_cases)
    return _columns(run_cases(packed_plan, token, items, base_data, base_path, trace_dir))


def _columns(figs: list) -> dict:
    """FIGURES of several cases as columns: float64/int64/bool numpy arrays, string lists."""
    import numpy as np
    out = {}
    for k, (t, _) in FIGURES.items():
        col = [f[k] for f in figs]
        out[k] = col if t == "string" else np.array(col, dtype=_NP[t])
    return out


_NP = {"float64": "float64", "int64": "int64", "bool": "bool"}


_MALLOC_TUNED = False
_WORKER = None


def _worker_name() -> str:
    """host:pid of this process (looked up once per process)."""
    global _WORKER
    if _WORKER is None or not _WORKER.endswith(f":{os.getpid()}"):   # a forked child: anew
        import socket
        _WORKER = f"{socket.gethostname()}:{os.getpid()}"
    return _WORKER


MMAP_THRESHOLD = 4 << 20   # bytes: glibc serves blocks from this size up by mmap


def _tune_malloc():
    """Pin glibc's mmap threshold at MMAP_THRESHOLD, once per process that runs cases.
    Each SIL run callocs its ~24 MiB context (rths_sil_create): from the heap (glibc's
    dynamic threshold rises to that size after the first free; or a raised threshold)
    calloc must clear all of it, 2.3-2.8 ms of a 4.3-4.7 ms run and memory traffic that two
    workers contend for; by mmap it gets zero pages and only the pages the run touches are
    faulted in: the run 2.6-2.8 ms (measured, SDOF 3 s).  The sample buffers of
    rths.sil.run_blob are kept per thread, so nothing big is mapped and unmapped per run
    but the context.  (Dask nannies set MALLOC_TRIM_THRESHOLD_, which also fixes the
    threshold, at 128 KiB; glibc only, no-op elsewhere.)"""
    global _MALLOC_TUNED
    if _MALLOC_TUNED:
        return
    _MALLOC_TUNED = True
    try:
        import ctypes
        ctypes.CDLL("libc.so.6").mallopt(-3, MMAP_THRESHOLD)   # M_MMAP_THRESHOLD
    except (OSError, AttributeError):
        pass


def _trace(trace_dir, what, case):
    """Append 'what case pid' to trace_dir/trace.log (tests count executions with it)."""
    if trace_dir:
        fd = os.open(os.path.join(trace_dir, "trace.log"), os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, f"{what} {case} {os.getpid()}\n".encode())
        finally:
            os.close(fd)


# ---- results table ---------------------------------------------------------------------
def schema(sw: Sweep):
    import pyarrow as pa
    cols = [("case_id", pa.string()), ("case_index", pa.int64())]
    for a in sw.axes:
        v = sw.cases[0].params[a.name] if sw.cases else 0.0
        cols.append((a.name, pa.float64() if isinstance(v, float) else pa.string()))
    types = {"string": pa.string(), "bool": pa.bool_(), "int64": pa.int64(), "float64": pa.float64()}
    cols += [(k, types[t]) for k, (t, _) in FIGURES.items()]
    return pa.schema(cols, metadata={b"rths.sweep": json.dumps({"name": sw.name, "base_sha": sw.base_sha}).encode()})


def _part_table(sch, sw: Sweep, done):
    """The Arrow table of finished cases from their figure columns: done = [(cases,
    columns)] (columns as `_columns` returns them).  Equal to pa.Table.from_pylist of the
    rows {case_id, case_index, params..., figures...} with the same schema."""
    import numpy as np
    import pyarrow as pa
    cases = [c for chunk, _ in done for c in chunk]
    cols = {"case_id": [c.id for c in cases], "case_index": [c.index for c in cases]}
    for ax in sw.axes:
        cols[ax.name] = [c.params[ax.name] for c in cases]
    for k, (t, _) in FIGURES.items():
        parts = [cl[k] for _, cl in done]
        cols[k] = [x for p in parts for x in p] if t == "string" else np.concatenate(parts)
    return pa.Table.from_arrays([pa.array(cols[f.name], type=f.type) for f in sch], schema=sch)


def _write_part(sw: Sweep, tbl):
    """One part file (atomic: temporary name, fsync, rename) of a table of finished cases."""
    import pyarrow.parquet as pq
    parts = sw.out / "parts"
    parts.mkdir(parents=True, exist_ok=True)
    name = f"part-{time.time_ns():020d}-{os.getpid()}-{tbl.column('case_id')[0].as_py()}.parquet"
    tmp = parts / f".{name}.tmp"
    pq.write_table(tbl, tmp)
    with open(tmp, "rb") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, parts / name)          # a part file is either whole or absent


def read_results(out) -> "pyarrow.Table":
    """The results table of a sweep folder (parts/, last row per case id, sorted by case)."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    parts = sorted(Path(out, "parts").glob("part-*.parquet"))
    if not parts:
        return None
    return _last_rows(pa.concat_tables([pq.read_table(p) for p in parts], promote_options="default"))


def _last_rows(tbl):
    """The last row of each case id of `tbl` (rows in write order), sorted by case index."""
    import pyarrow as pa
    ids = tbl.column("case_id").to_pylist()
    last = {cid: i for i, cid in enumerate(ids)}
    index = tbl.column("case_index").to_pylist()
    keep = sorted(last.values(), key=index.__getitem__)
    return tbl.take(pa.array(keep, type=pa.int64()))


def _manifest(sw: Sweep, write: bool = True):
    """Refuse a results folder of another base file; write sweep.json (write=False: only
    the check)."""
    sw.out.mkdir(parents=True, exist_ok=True)
    m = sw.out / "sweep.json"
    if m.exists() and not write:
        old = json.loads(m.read_text())
        if old.get("base_sha") != sw.base_sha and any(sw.out.glob("parts/part-*.parquet")):
            raise SweepError(f"{sw.out}: results of a different base test ({old.get('base')}, sha "
                             f"{old.get('base_sha', '?')[:12]}): the base file changed since; use another "
                             "--out or --restart")
    if not write:
        return
    doc = {"name": sw.name, "sweep": str(sw.path), "base": str(sw.base_path), "base_sha": sw.base_sha,
           "mode": sw.mode, "axes": [{"name": a.name, "kind": a.kind} for a in sw.axes]}
    # one case per line, each by json's C encoder (indent= takes the pure-Python one: 0.2 ms a case)
    enc = json.JSONEncoder(default=str).encode
    cases = ",\n".join(enc({"id": c.id, "index": c.index, "params": c.params, "ops": c.ops}) for c in sw.cases)
    tmp = m.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(doc, indent=1, default=str)[:-2] + ',\n "cases": [\n' + cases + "\n ]\n}\n")
    os.replace(tmp, m)


def _discard(out: Path, restart: bool):
    """--restart: the earlier parts/ and results.parquet renamed out of the way at once
    (.discarded-*), deleted by a background thread while the sweep runs (a few ms per
    file on some file systems); what an interrupted deletion left is deleted at the next
    run."""
    import shutil
    import threading
    if restart:
        t = out / f".discarded-{time.time_ns()}-{os.getpid()}"
        t.mkdir()
        for f in ("parts", "results.parquet"):
            if (out / f).exists():
                os.replace(out / f, t / f)
    trash = list(out.glob(".discarded-*"))
    if trash:
        threading.Thread(target=lambda: [shutil.rmtree(x, ignore_errors=True) for x in trash],
                         name="rths-sweep-discard", daemon=True).start()


@dataclass
class SweepResult:
    out: Path
    table: object            # pyarrow.Table (all finished cases)
    n_cases: int
    n_run: int               # cases computed by this call
    n_skipped: int           # cases found finished (resume)
    wall_s: float
    plots: list
    plan: object = None      # the rths.sweep.plan.Plan the cases ran with (None: nothing to run)


def run_sweep(sw: Sweep, scheduler: str | None = None, n_workers: int | None = None,
              progress: bool = True, restart: bool = False, plots: bool = True,
              trace_dir: str | None = None, client=None, plan=None) -> SweepResult:
    """Run every unfinished case of `sw` on Dask and write the table.

    scheduler: address of a running Dask scheduler ("tcp://host:8786"); default: a
    LocalCluster of n_workers (default: this machine's cores) processes, 1 thread each.
    client: an existing distributed.Client (overrides scheduler).  plan: a
    rths.sweep.plan.Plan (default: the one load_sweep built, else built here)."""
    t0 = time.perf_counter()
    if sw.out.exists():
        _discard(sw.out, restart)
    _manifest(sw, write=False)     # the check now; sweep.json once the tasks are out
    prev = read_results(sw.out)
    done = set()
    if prev is not None:
        for cid, st in zip(prev.column("case_id").to_pylist(), prev.column("final_state").to_pylist()):
            if st != "ERROR":
                done.add(cid)
    todo = [c for c in sw.cases if c.id not in done]
    n_run = 0
    new = []                 # tables of the parts written by this call
    pl = None
    if todo:
        pl = plan or sw.plan or build_plan(sw, proof=sw.validated)
        from distributed import Client, as_completed
        cluster = own = None
        if client is None:
            if scheduler:
                client = own = Client(scheduler, timeout="20s")
            else:
                cluster = local_cluster(n_workers)
                client = own = Client(cluster)
        try:
            bar = bar_for(len(sw.cases), initial=len(sw.cases) - len(todo), unit="case",
                          enabled=progress)
            # the plan (a few kB to a few MB) goes inline with every task as bytes, pickled
            # once here and unpickled once per worker process: scattered data would die
            # with the worker holding it, an inline argument is resent with a retried task
            packed = pack(pl)
            token = os.urandom(4).hex()  # fresh keys: never attach to a dead driver's tasks
            nw = max(1, len(client.scheduler_info().get("workers", {})) or 1)
            futs = {}
            k = 0
            for per in batch_sizes(len(todo), nw):
                chunk = todo[k:k + per]
                k += per
                items = [(c.id, c.axis_ops, c.ops) for c in chunk]
                cases = pickle.dumps((items, sw.base_data, str(sw.base_path)), protocol=pickle.HIGHEST_PROTOCOL)
                f = client.submit(_task, packed, token, cases, trace_dir, key=f"rths-cases-{chunk[0].id}-{len(chunk)}-{token}",
                                  pure=False)
                futs[f.key] = (chunk, f)
            _manifest(sw)                # while the first tasks start; before any part
            sch = schema(sw)
            # one Parquet part per batch of finished tasks, batches merged up to PART_SHARE of
            # the sweep while they come faster than FLUSH_S's worth of cases (a driver lost
            # loses at most the cases running and about FLUSH_S of finished ones)
            share = -(-len(todo) // PART_SHARE)
            fin, pending, t_run = [], 0, time.perf_counter()
            for batch in as_completed([f for _, f in futs.values()]).batches():
                for fut in batch:
                    chunk = futs.pop(fut.key)[0]
                    try:
                        cols = fut.result()
                    except Exception as e:   # e.g. KilledWorker: the cases crashed their workers
                        fig = _blank_figures()
                        fig.update(final_state="ERROR", error=f"{type(e).__name__}: {e}")
                        cols = _columns([fig] * len(chunk))
                    fin.append((chunk, cols))
                    pending += len(chunk)
                rate = (n_run + pending) / max(1e-9, time.perf_counter() - t_run)   # cases/s so far
                if futs and pending < min(share, rate * FLUSH_S):
                    continue
                tbl = _part_table(sch, sw, fin)
                _write_part(sw, tbl)
                new.append(tbl)
                n_run += tbl.num_rows
                bar.update(tbl.num_rows)
                fin, pending = [], 0
            bar.close()
        finally:
            if own is not None:
                own.close()
            if cluster is not None:
                cluster.close()
    else:
        _manifest(sw)
    # the whole table: the parts found at the start and those written here, as read_results
    # would read them back (last row per case id, in case order)
    tabs = ([prev] if prev is not None else []) + new
    table = None
    if tabs:
        import pyarrow as pa
        import pyarrow.parquet as pq
        table = _last_rows(tabs[0] if len(tabs) == 1 else pa.concat_tables(tabs, promote_options="default"))
        tmp = sw.out / ".results.parquet.tmp"
        pq.write_table(table, tmp)
        os.replace(tmp, sw.out / "results.parquet")
    figs = summary_plots(sw, table) if plots and table is not None else []
    return SweepResult(out=sw.out, table=table, n_cases=len(sw.cases), n_run=n_run,
                       n_skipped=len(sw.cases) - len(todo), wall_s=time.perf_counter() - t0, plots=figs,
                       plan=pl)


# worker processes of a LocalCluster: one thread each, and no BLAS / OpenMP thread pools
# (the SIL run is serial; numpy's few vector operations per case gain nothing from them)
WORKER_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}

# Dask's housekeeping in a LocalCluster of `rths sweep` (idle: ~9 % of a core over the
# driver and two workers, 2 % with these): no statistical profiler sampling the worker's
# thread every 10 ms (it feeds only the dashboard's profile page), the event-loop tick
# monitor and the system monitor less often.  A cluster of the user's (--scheduler) keeps
# its own configuration.
LOCAL_DASK_CONFIG = {"distributed.worker.profile.enabled": False,
                     "distributed.admin.tick.interval": "1s",
                     "distributed.admin.system-monitor.interval": "2s",
                     "distributed.worker.memory.monitor-interval": "500ms"}


def local_cluster(n_workers: int | None = None):
    """The LocalCluster of `rths sweep` without --scheduler: n_workers (default: the
    cores) worker processes, one thread each, WORKER_ENV set in each, LOCAL_DASK_CONFIG."""
    import dask
    from distributed import LocalCluster
    with dask.config.set(LOCAL_DASK_CONFIG):
        return LocalCluster(n_workers=n_workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                            dashboard_address=":0", silence_logs=40, env=dict(WORKER_ENV))


PART_SHARE = 8     # a Parquet part holds up to 1/PART_SHARE of the sweep's cases ...
FLUSH_S = 1.0      # ... and about this many seconds of finished cases
BATCH_MAX = 32     # cases per Dask task at most
BATCH_MIN = 2      # ... and at least (the last tasks of a large sweep)
TASKS_PER_WORKER = 2   # the next task's size: the cases left / (this x workers)


def batch_sizes(n_cases: int, n_workers: int) -> list:
    """Cases per task, in submission order: decreasing (guided self-scheduling), each the
    cases left / (TASKS_PER_WORKER x workers) within [BATCH_MIN, BATCH_MAX] (BATCH_MIN 1 for
    a sweep of fewer than BATCH_MIN tasks per share: every worker gets one).  Large tasks
    first keep Dask's per-task cost and the number of Parquet parts small; small tasks
    last leave little for one worker to finish while the others idle (a lost worker costs
    at most its task: BATCH_MAX cases).  Sums to n_cases."""
    out, left = [], n_cases
    d = TASKS_PER_WORKER * max(1, n_workers)
    lo = BATCH_MIN if n_cases >= BATCH_MIN * d else 1
    while left > 0:
        k = min(left, max(lo, min(BATCH_MAX, -(-left // d))))
        out.append(k)
        left -= k
    return out


def batch_size(n_cases: int, n_workers: int) -> int:
    """The largest task of a sweep of n_cases on n_workers (batch_sizes)."""
    return max(batch_sizes(n_cases, n_workers), default=1)


def run_serial(sw: Sweep, trace_dir=None):
    """Every case one by one in this process, each compiled whole (the reference for the
    plan and the Dask path): list of rows."""
    return [{"case_id": c.id, "case_index": c.index, **c.params,
             **run_case(sw.base_data, str(sw.base_path), c.ops, c.id, trace_dir)} for c in sw.cases]
