"""`rths sweep`: SIL parameter sweeps on Dask (host/rths/sweep.py).

Cases are the example base test (hil/scenarios/sweep_base_sdof.toml: SDOF, the specimen
is the whole stiffness, El Centro, pure-delay actuator, KR-alpha at 1024 Hz) shortened to
2-4 s of record so the whole file stays well inside its time budget.

Theory used in the assertions: with a pure transport delay tau the measured displacement
is the target delayed by tau + one tick (the measurement of a tick is read at the next
one), so benchmark J1 (integer-lag cross-correlation, ALGORITHMS.md 9.1) is the
round-up of (tau + dt) to the tick; for a response dominated by the natural frequency
w_n, x_d - x_m ~ w_n (tau + dt) x_d' / w_n and the normalized RMS error is about
100 w_n (tau + dt) % (first order in w_n tau, seed 002 Sect. 3).
"""
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from rths.units import si
from rths import sweep as S
from rths import testdesc
from rths.groundmotion import find_ground_motion_dir, read_at2

ROOT = Path(__file__).resolve().parents[2]
BASE = ROOT / "hil" / "scenarios" / "sweep_base_sdof.toml"
GM_DIR = find_ground_motion_dir(ROOT) or find_ground_motion_dir(Path("/work/main"))
pytestmark = pytest.mark.skipif(GM_DIR is None, reason="shared ground motions not found (RTHS_GM_DIR)")

DT = 1.0 / 1024
TOL_J1_MS = 1000 * DT + 1e-9      # J1 resolution: one tick
TOL_RMS_REL = 0.20                # first-order RMS estimate vs SIL (response not single-frequency)
VOLATILE = {"sil_s", "case_s", "worker"}   # wall times and worker names differ run to run

SWEEP20 = """
[sweep]
name = "t20"
base = "{base}"
[set]
"ground_motion.file" = "{gm}"
"test.duration" = "{dur}"
[[axis]]
kind = "period"
values = ["0.4 s", "0.6 s", "0.9 s", "1.2 s"]
zeta = 0.02
[[axis]]
kind = "delay"
values = ["0 ms", "2 ms", "4 ms", "6 ms", "8 ms"]
"""


def write_sweep(tmp, text=SWEEP20, dur="2 s", name="s.toml"):
    p = Path(tmp) / name
    p.write_text(text.format(base=BASE, gm=GM_DIR / "elCentro.AT2", dur=dur))
    return p


def rows_of(table):
    d = table.to_pydict()
    return {d["case_id"][i]: {k: d[k][i] for k in d if k not in VOLATILE} for i in range(len(d["case_id"]))}


def same(a, b):
    for k in a:
        x, y = a[k], b[k]
        if isinstance(x, float) and math.isnan(x):
            assert isinstance(y, float) and math.isnan(y), k
        else:
            assert x == y, (k, x, y)


def trace(tmp):
    f = Path(tmp) / "trace.log"
    return [ln.split() for ln in f.read_text().splitlines()] if f.exists() else []


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A real distributed cluster on loopback, as a lab runs one on several machines: a
    `dask scheduler` process and two `dask worker` processes (each a nanny and one worker
    process with one thread), started separately and talking TCP on 127.0.0.1 only."""
    d = tmp_path_factory.mktemp("dask")
    sf = d / "scheduler.json"
    env = dict(os.environ, PYTHONPATH=str(ROOT / "host"), RTHS_GM_DIR=str(GM_DIR))
    bindir = Path(sys.executable).parent
    procs = [subprocess.Popen([str(bindir / "dask"), "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--no-dashboard", "--scheduler-file", str(sf)], env=env, cwd=d,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)]
    t0 = time.time()
    while not sf.exists() and time.time() - t0 < 30:
        time.sleep(0.05)
    addr = json.loads(sf.read_text())["address"]
    assert addr.startswith("tcp://127.0.0.1:"), addr
    for k in range(2):
        procs.append(subprocess.Popen([str(bindir / "dask"), "worker", addr, "--nthreads", "1",
                                       "--host", "127.0.0.1", "--no-dashboard", "--name", f"w{k}"],
                                      env=env, cwd=d, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                      start_new_session=True))
    from distributed import Client
    with Client(addr, timeout="30s") as c:
        c.wait_for_workers(2, timeout=60)
        assert all(w.startswith("tcp://127.0.0.1:") for w in c.scheduler_info()["workers"])
    yield addr
    for p in reversed(procs):      # each started in its own session: its group is ours
        os.killpg(p.pid, signal.SIGKILL)
        p.wait(10)


@pytest.fixture(scope="module")
def local20(tmp_path_factory):
    """The 20-case sweep on a LocalCluster (2 processes) and the same cases one by one."""
    d = tmp_path_factory.mktemp("local20")
    sw = S.load_sweep(write_sweep(d), out=d / "out")
    r = S.run_sweep(sw, n_workers=2, progress=False, trace_dir=str(d))
    serial = S.run_serial(sw)
    return sw, r, serial, d


def test_ground_motion_reaches_the_description():
    # testdesc._ground read rec.accel (no such attribute): the record must arrive scaled
    import tomllib
    data = tomllib.loads(BASE.read_text())
    data["ground_motion"]["file"] = str(GM_DIR / "elCentro.AT2")
    g = testdesc.parse(data, BASE).ground
    rec = read_at2(GM_DIR / "elCentro.AT2")
    assert np.array_equal(g["accel"], rec.acc)
    assert g["scale"] * rec.pga == pytest.approx(0.1 * 9.80665, rel=1e-12)  # pga = "0.1 g"


def test_local_cluster_equals_one_by_one(local20):
    sw, r, serial, d = local20
    assert r.n_cases == 20 and r.n_run == 20 and r.n_skipped == 0
    got = rows_of(r.table)
    assert len(got) == 20 and [c.id for c in sw.cases] == r.table.column("case_id").to_pylist()
    for row in serial:
        same({k: v for k, v in row.items() if k not in VOLATILE}, got[row["case_id"]])
    # both workers took part, in processes other than this one
    workers = set(r.table.column("worker").to_pylist())
    assert len(workers) == 2 and all(not w.endswith(f":{os.getpid()}") for w in workers)
    assert len([t for t in trace(d) if t[0] == "start"]) == 20
    assert (d / "out" / "results.parquet").exists() and (d / "out" / "rms_vs_delay.png").exists()


def test_table_schema_and_manifest(local20):
    """The table built from the workers' columns has the sweep's schema (axis columns,
    FIGURES, metadata) and equals what a row-by-row build gives; sweep.json is JSON with
    every case (id, index, params, ops) in order."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    sw, r, serial, d = local20
    def eq(a, b):               # schema with metadata, then every value (NaN = NaN)
        assert a.schema.equals(b.schema, check_metadata=True) and a.num_rows == b.num_rows
        for x, y in zip(a.to_pylist(), b.to_pylist()):
            same(x, y)
    assert r.table.schema.equals(S.schema(sw), check_metadata=True)
    eq(pq.read_table(d / "out" / "results.parquet"), r.table)
    eq(S.read_results(d / "out"), r.table)
    eq(pa.Table.from_pylist(r.table.to_pylist(), schema=S.schema(sw)), r.table)
    m = json.loads((d / "out" / "sweep.json").read_text())
    assert m["base_sha"] == sw.base_sha and [a["name"] for a in m["axes"]] == ["period", "delay"]
    assert [c["id"] for c in m["cases"]] == [c.id for c in sw.cases]
    assert m["cases"][7] == json.loads(json.dumps({"id": sw.cases[7].id, "index": 7, "params": sw.cases[7].params,
                                                   "ops": sw.cases[7].ops}, default=str))


def test_local_cluster_workers_one_thread_no_blas_pools():
    """`rths sweep` without --scheduler: worker processes of one thread, OpenBLAS / OpenMP /
    MKL pools of 1, Dask's stack-sampling profiler off (rths.sweep.execute.local_cluster)."""
    from distributed import Client
    with S.local_cluster(2) as cluster, Client(cluster) as c:
        info = c.scheduler_info()["workers"]
        assert len(info) == 2 and all(w["nthreads"] == 1 for w in info.values())
        env = c.run(lambda: {k: os.environ.get(k) for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                                                             "MKL_NUM_THREADS")})
        assert all(v == {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
                   for v in env.values())
        prof = c.run(lambda: __import__("dask").config.get("distributed.worker.profile.enabled"))
        assert set(prof.values()) == {False}
        assert len(set(c.run(os.getpid).values())) == 2 and os.getpid() not in c.run(os.getpid).values()


def test_key_figures_follow_delay_theory(local20):
    _, r, _, _ = local20
    t = r.table.to_pydict()
    for i in range(20):
        tau, T = t["delay"][i], t["period"][i]
        assert t["final_state"][i] == "DONE" and t["stable"][i] and t["fault"][i] == 0
        assert t["n_running"][i] in (2 * 1024 - 1, 2 * 1024)
        lag = math.ceil(round((tau + DT) / DT, 6)) * DT
        assert abs(t["J1"][i] - 1000 * lag) <= TOL_J1_MS
        if T >= 0.6:  # long periods: the response is near-harmonic at w_n within 2 s
            est = 100 * (2 * math.pi / T) * (tau + DT)
            assert abs(t["rms"][i] - est) <= TOL_RMS_REL * est, (T, tau, t["rms"][i], est)
        assert t["peak_drift_1"][i] == t["peak_u_1"][i] == t["max_drift"][i]  # SDOF: drift = u
    # the error grows with delay at every period (seed 002 Figs. 5-6)
    for T in sorted(set(t["period"])):
        e = [t["rms"][i] for i in np.argsort(t["delay"]) if t["period"][i] == T]
        assert all(b > a for a, b in zip(e, e[1:]))


def test_resume_recomputes_nothing(local20, cluster, tmp_path):
    sw, r, _, d = local20
    n0 = len(trace(d))
    r2 = S.run_sweep(S.load_sweep(sw.path, out=sw.out), progress=False, trace_dir=str(d))
    assert r2.n_run == 0 and r2.n_skipped == 20 and len(trace(d)) == n0  # no execution at all
    same_tbl = rows_of(r2.table)
    assert same_tbl.keys() == rows_of(r.table).keys()
    # a lost part file (say, written by a crashed driver never) is recomputed, nothing else
    parts = sorted((sw.out / "parts").glob("part-*.parquet"))
    import pyarrow.parquet as pq
    lost = set(pq.read_table(parts[-1]).column("case_id").to_pylist())
    parts[-1].unlink()
    r3 = S.run_sweep(S.load_sweep(sw.path, out=sw.out), scheduler=cluster, progress=False,
                     trace_dir=str(tmp_path))
    assert r3.n_run == len(lost) and {t[1] for t in trace(tmp_path) if t[0] == "start"} == lost
    assert len(r3.table) == 20


def test_restart_discards_the_earlier_results(local20, cluster, tmp_path):
    """restart=True (--restart): every case runs again, no part of the earlier run is
    read back, and the discarded parts/ (renamed aside, deleted in the background) are
    gone afterwards; a base-file change is then no error."""
    import shutil
    sw, r, _, d = local20
    out = tmp_path / "out"
    shutil.copytree(sw.out, out)
    old_parts = {p.name for p in (out / "parts").glob("part-*.parquet")}
    meta = json.loads((out / "sweep.json").read_text())
    meta["base_sha"] = "0" * 64                        # as if written from another base file
    (out / "sweep.json").write_text(json.dumps(meta))
    with pytest.raises(S.SweepError, match="results of a different base test"):
        S.run_sweep(S.load_sweep(sw.path, out=out), scheduler=cluster, progress=False, plots=False)
    r2 = S.run_sweep(S.load_sweep(sw.path, out=out), scheduler=cluster, progress=False, plots=False,
                     restart=True, trace_dir=str(tmp_path))
    assert r2.n_run == 20 and r2.n_skipped == 0 and len(r2.table) == 20
    assert len([t for t in trace(tmp_path) if t[0] == "start"]) == 20
    assert not old_parts & {p.name for p in (out / "parts").glob("part-*.parquet")}
    t0 = time.time()
    while list(out.glob(".discarded-*")) and time.time() - t0 < 10:
        time.sleep(0.01)
    assert not list(out.glob(".discarded-*"))
    same_rows = rows_of(r2.table)
    for cid, row in rows_of(r.table).items():
        same(row, same_rows[cid])


def test_remote_scheduler_survives_a_killed_worker(cluster, tmp_path):
    """`rths sweep --scheduler tcp://127.0.0.1:PORT` on the two-worker cluster; a worker
    process is killed (SIGKILL) mid-case: Dask reruns its task on the other worker (the
    nanny restarts the killed one), every case's row is there exactly once and equals the
    serial run of that case in this process."""
    p = write_sweep(tmp_path, dur="4 s")
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT / "host"), RTHS_GM_DIR=str(GM_DIR))
    drv = subprocess.Popen([sys.executable, "-m", "rths.cli", "sweep", str(p), "--scheduler", cluster,
                            "--quiet", "--no-plots", "--out", str(out), "--trace", str(tmp_path)], env=env,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    killed = None
    t0 = time.time()
    while killed is None and drv.poll() is None and time.time() - t0 < 60:
        tr = trace(tmp_path)
        ended = sum(1 for t in tr if t[0] == "end")
        open_ = {}
        for what, cid, pid in tr:
            if what == "start":
                open_[pid] = cid
            else:
                open_.pop(pid, None)
        if ended >= 3 and open_:
            pid, cid = next(iter(open_.items()))
            os.kill(int(pid), signal.SIGKILL)
            killed = (pid, cid)
        time.sleep(0.003)
    log, _ = drv.communicate(timeout=120)
    assert killed is not None, "no case was running to kill"
    assert drv.returncode == 0, log
    assert "20 cases run, 0 already done" in log and "DONE 20" in log, log
    import pyarrow.parquet as pq
    tbl = pq.read_table(out / "results.parquet")
    ids = tbl.column("case_id").to_pylist()
    assert len(ids) == 20 and len(set(ids)) == 20           # every case exactly once
    starts = [t[1] for t in trace(tmp_path) if t[0] == "start"]
    assert starts.count(killed[1]) >= 2                      # the lost case was run again
    row = tbl.column("worker").to_pylist()[ids.index(killed[1])]
    assert row.split(":")[1] != killed[0]                    # ... by another process
    # every row equals the case run serially here, each compiled whole (no plan)
    sw = S.load_sweep(p, out=tmp_path / "serial")
    got = rows_of(tbl)
    assert set(got) == {c.id for c in sw.cases}
    for ref in S.run_serial(sw):
        same({k: v for k, v in ref.items() if k not in VOLATILE}, got[ref["case_id"]])


BAD = [
    ("[sweep]\nbase = 'nope.toml'\n[[axis]]\nkind='delay'\nvalues=[0]\n", "sweep.base = 'nope.toml': file not found"),
    ("[sweep]\nbase = '{base}'\n", "no [[axis]] given"),
    ("[sweep]\nbase = '{base}'\n[[axis]]\nkind='dealy'\nvalues=[0]\n", "axis[0].kind = 'dealy': expected one of"),
    ("[sweep]\nbase = '{base}'\n[[axis]]\nkey='emulator.actuator[3].delay'\nvalues=[0.001]\n",
     "override emulator.actuator[3].delay: emulator.actuator has 1 entry, no index 3"),
    ("[sweep]\nbase = '{base}'\n[[axis]]\nkey='integrator..kind'\nvalues=['cr']\n", "key path 'integrator..kind'"),
    ("[sweep]\nbase = '{base}'\n[[axis]]\nkey='test.duration.x'\nvalues=[1]\n",
     "override test.duration.x: test.duration is not a table"),
    ("[sweep]\nbase = '{base}'\n[[axis]]\nkind='rho_inf'\nvalues=[1.0, 1.5]\n",
     "case 1 (rho_inf=1.5): integrator.rho_inf = 1.5: must be in [0, 1]"),
    ("[sweep]\nbase = '{base}'\n[[axis]]\nkey='integrator.kind'\nvalues=['cr', 'crr']\n",
     "case 1 (kind=crr): integrator.kind = 'crr': expected one of"),
    ("[sweep]\nbase = '{base}'\n[[axis]]\nkey='emulator.actuator[0].delay_ms'\nvalues=[1]\n",
     "emulator.actuator[0]: unknown key(s) delay_ms"),
    ("[sweep]\nbase = '{base}'\n[[axis]]\nkind='delay'\nuniform=['0 ms', '5 ms']\n",
     "axis[0].uniform: distributions need mode = \"random\""),
    ("[sweep]\nbase = '{base}'\nmode = 'random'\n[[axis]]\nkind='delay'\nuniform=['0 ms', '5 ms']\n",
     "sweep.n = None: random mode needs the number of cases n >= 1"),
    ("[sweep]\nbase = '{base}'\n[[axis]]\nkind='delay'\nvalues=['5 ms']\nlinspace=[0, 1, 3]\n",
     "give exactly one of values, linspace"),
    ("[sweep]\nbase = '{base}'\n[[axis]]\nkind='delay'\nvalues=['fast']\n", "axis[0].values[0] = 'fast': expected a number"),
    ("[sweep]\nbase = '{base}'\n[[axis]]\nkind='ground_motion'\nfiles=['missing.AT2']\n",
     "axis[0].files[0] = 'missing.AT2': file not found"),
    ("[sweep]\nbase = '{base}'\n[[axis]]\nkind='delay'\nvalue=[0]\n", "axis[0]: unknown key(s) value"),
    ("[sweep]\nbase = '{base}'\n[[axis]]\nkind='delay'\nvalues=[0]\n[[axis]]\nkind='delay'\nvalues=[1]\n",
     "axis names repeat: delay"),
    ("[sweep\n", "not valid TOML"),
]


@pytest.mark.parametrize("text,msg", BAD, ids=[str(i) for i in range(len(BAD))])
def test_bad_sweep_files_name_the_problem(tmp_path, text, msg):
    p = tmp_path / "bad.toml"
    p.write_text(text.replace("{base}", str(BASE)))
    with pytest.raises(S.SweepError) as e:
        S.load_sweep(p, out=tmp_path / "o")
    assert msg in str(e.value), str(e.value)


def test_overrides_and_case_ids():
    base = {"structure": {"mass": ["1000 kg", 2000.0]}, "actuator": [{"k_est": "100 kN/m"}]}
    ops = [["scale", "structure.mass", 1.1, "kg"], ["set", "actuator[0].compensator.kind", "ff"],
           ["scale", "actuator[0].k_est", 0.5, "N/m"], ["set", "integrator.rho_inf", 0.9]]
    d = S.apply_overrides(base, ops)
    assert [si(x, "kg") for x in d["structure"]["mass"]] == [pytest.approx(1100.0), pytest.approx(2200.0)]
    assert si(d["actuator"][0]["k_est"], "N/m") == pytest.approx(5e4)
    assert d["actuator"][0]["compensator"] == {"kind": "ff"}
    assert d["integrator"] == {"rho_inf": 0.9}
    assert base["structure"]["mass"] == ["1000 kg", 2000.0]          # the base is untouched
    # ids: a function of the overrides only (stable), distinct for distinct overrides
    assert S.case_id(ops) == S.case_id(json.loads(json.dumps(ops)))
    assert S.case_id(ops) != S.case_id(ops[:-1] + [["set", "integrator.rho_inf", 0.8]])
    assert S.parse_path("emulator.actuator[0].specimen.k") == ["emulator", "actuator", 0, "specimen", "k"]


def test_estimation_error_and_random_axes(tmp_path):
    text = f"""
[sweep]
base = "{BASE}"
mode = "random"
n = 6
seed = 3
[set]
"ground_motion.file" = "gm:elCentro.AT2"
[[axis]]
kind = "est_k"
uniform = [0.8, 1.2]
[[axis]]
kind = "est_m"
values = [0.9, 1.1]
[[axis]]
kind = "pga"
values = ["0.1 g", "0.2 g"]
[[axis]]
kind = "compensator"
values = ["none", {{kind = "ff", delay = "4 ms"}}]
"""
    p = tmp_path / "r.toml"
    p.write_text(text)
    os.environ.setdefault("RTHS_GM_DIR", str(GM_DIR))
    a, b = S.load_sweep(p), S.load_sweep(p)
    assert [c.id for c in a.cases] == [c.id for c in b.cases]           # seeded: same cases
    for c in a.cases:
        assert 0.8 <= c.params["est_k"] <= 1.2 and c.params["est_m"] in (0.9, 1.1)
        assert c.params["pga"] in (pytest.approx(0.980665), pytest.approx(1.96133))
        desc, _ = S.case_blob(a.base_data, a.base_path, c.ops)
        assert desc.actuators[0]["k_est"] == pytest.approx(1e5 * c.params["est_k"], rel=1e-12)
        assert desc.M[0, 0] == pytest.approx(1000 * c.params["est_m"], rel=1e-12)
        assert desc.ground["scale"] * desc.ground["pga_record"] == pytest.approx(c.params["pga"], rel=1e-12)
        assert desc.actuators[0]["compensator"]["kind"] == ("ff" if "ff" in c.params["compensator"] else "none")


def test_cli_lists_runs_and_rejects(cluster, tmp_path, capsys):
    from rths.cli import main
    text = SWEEP20.replace('values = ["0.4 s", "0.6 s", "0.9 s", "1.2 s"]', 'values = ["0.5 s"]') \
                  .replace('values = ["0 ms", "2 ms", "4 ms", "6 ms", "8 ms"]', 'values = ["0 ms", "5 ms"]')
    p = write_sweep(tmp_path, text)
    assert main(["sweep", str(p), "--list", "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert "2 cases (grid; axes period [period], delay [delay])" in out and "delay=0.005" in out
    assert main(["sweep", str(p), "--scheduler", cluster, "--quiet", "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert "2 cases run, 0 already done" in out and "DONE 2" in out and "stable 2/2" in out
    assert (tmp_path / "o" / "results.parquet").exists() and (tmp_path / "o" / "rms_vs_delay.png").exists()
    bad = tmp_path / "bad.toml"
    bad.write_text(f"[sweep]\nbase = '{BASE}'\n[[axis]]\nkind = 'rho_inf'\nvalues = [2.0]\n")
    assert main(["sweep", str(bad)]) == 2
    assert "integrator.rho_inf = 2.0: must be in [0, 1]" in capsys.readouterr().err


def test_emulator_and_integrator_axes(tmp_path):
    p = tmp_path / "g.toml"
    p.write_text(f"""
[sweep]
base = "{BASE}"
[set]
"ground_motion.file" = "{GM_DIR / 'elCentro.AT2'}"
[[axis]]
kind = "amplitude_error"
values = ["-5 %", 0.1]
[[axis]]
kind = "est_c"
values = [0.5, 2.0]
[[axis]]
kind = "integrator"
values = ["cr", "mkr-alpha"]
[[axis]]
kind = "scale"
linspace = [0.5, 1.5, 3]
""")
    sw = S.load_sweep(p)
    assert len(sw.cases) == 2 * 2 * 2 * 3
    for c in sw.cases:
        desc, _ = S.case_blob(sw.base_data, sw.base_path, c.ops)
        assert desc.emulator["actuator"][0]["gain"] == pytest.approx(1 + c.params["amplitude_error"], abs=1e-15)
        assert desc.damping["C"][0, 0] == pytest.approx(400.0 * c.params["est_c"], rel=1e-12)
        assert desc.integrator["kind"] == c.params["integrator"]
        assert desc.ground["scale"] == pytest.approx(c.params["scale"], rel=1e-12)   # pga dropped
    assert sw.cases[0].params["amplitude_error"] == pytest.approx(-0.05)


def test_driver_killed_keeps_finished_cases(cluster, tmp_path):
    """SIGKILL of the `rths sweep` process mid-sweep: every case it had written survives,
    the rerun computes exactly the others."""
    import pyarrow.parquet as pq
    # 30 s cases (~60-80 ms each): the first parts come ~0.4 s before the end (the last
    # tasks are the small ones, batch_sizes), time enough to kill the driver between the
    # two even on an idle machine (with 8 s cases it sometimes wrote all 20 first)
    p = write_sweep(tmp_path, dur="30 s")
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT / "host"), RTHS_GM_DIR=str(GM_DIR))
    drv = subprocess.Popen([sys.executable, "-m", "rths.cli", "sweep", str(p), "--scheduler", cluster,
                            "--quiet", "--no-plots", "--out", str(out)], env=env,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.time()
    while time.time() - t0 < 60 and drv.poll() is None and len(list(out.glob("parts/part-*.parquet"))) < 2:
        time.sleep(0.002)
    drv.kill()
    drv.wait(10)
    assert not (out / "results.parquet").exists()            # it did not get to the end
    kept = {cid for f in out.glob("parts/part-*.parquet") for cid in pq.read_table(f).column("case_id").to_pylist()}
    assert 2 <= len(kept) < 20
    r = S.run_sweep(S.load_sweep(p, out=out), scheduler=cluster, progress=False, plots=False,
                    trace_dir=str(tmp_path))
    ran = {t[1] for t in trace(tmp_path) if t[0] == "start"}
    ids = set(r.table.column("case_id").to_pylist())
    assert len(ids) == 20 and r.n_skipped == len(kept) and r.n_run == 20 - len(kept)
    assert ran == ids - kept                                 # nothing finished is recomputed


def test_large_sweeps_validate_every_value(tmp_path, monkeypatch):
    p = write_sweep(tmp_path)               # 4 periods x 5 delays
    sw = S.load_sweep(p, validate=False)
    monkeypatch.setattr("rths.sweep.spec.VALIDATE_ALL", 3)  # where it lives since the split
    sub = S._validation_set(sw)
    assert [c.index for c in sub[:3]] == [0, 1, 2]
    for a in sw.axes:                       # every value of every axis is in a validated case
        assert {c.params[a.name] for c in sub} == {c.params[a.name] for c in sw.cases}
    assert len(sub) < len(sw.cases)


def test_figures_use_the_uncompensated_desired_displacement(tmp_path):
    """FF compensation of a known 6 ms delay: x_d (integrator displacement from the monitored
    DOF) is then followed with only the one-tick measurement lag, while act0.target (the
    compensated target) is what the command equals."""
    text = SWEEP20.replace('values = ["0.4 s", "0.6 s", "0.9 s", "1.2 s"]', 'values = ["0.6 s"]') \
                  .replace('kind = "delay"\nvalues = ["0 ms", "2 ms", "4 ms", "6 ms", "8 ms"]',
                           'kind = "compensator"\nvalues = ["none", {{kind = "ff", delay = "6 ms"}}]')
    text = text.replace('"test.duration" = "{dur}"', '"test.duration" = "{dur}"\n"emulator.actuator[0].delay" = "6 ms"')
    sw = S.load_sweep(write_sweep(tmp_path, text), out=tmp_path / "o")
    none, ff = [S.run_case(sw.base_data, str(sw.base_path), c.ops) for c in sw.cases]
    assert none["xd_source"] == ff["xd_source"] == "mon"
    assert abs(none["J1"] - 1000 * 7 * DT) <= TOL_J1_MS        # 6 ms + 1 tick -> 7 ticks
    assert abs(ff["J1"] - 1000 * DT) <= TOL_J1_MS              # only the measurement tick left
    assert ff["rms"] < 0.3 * none["rms"]                       # ~ dt / (tau + dt) = 0.14 to first order


def test_plan_patches_equal_whole_compiles(tmp_path):
    """The base is compiled once; a case's blob from the plan (patches of its axis values,
    the generated validator, the encoder reusing the base's record bytes) is byte for byte
    the blob of the case compiled whole, for every case; the run figures agree too."""
    from rths.sweep import plan as P
    sw = S.load_sweep(write_sweep(tmp_path), out=tmp_path / "o")
    pl = S.build_plan(sw, proof=sw.validated)
    assert not pl.full and pl.proven == len(sw.cases) == 20, pl.reason
    for c in sw.cases:
        blob, info = P.case_config(pl, c.axis_ops)
        desc, whole = S.case_blob(sw.base_data, sw.base_path, c.ops)
        assert blob == whole
        assert (info.duration, info.n_sub, info.monitor) == (desc.duration, desc.n_sub, desc.monitor)
        assert info.actuators[0] == {k: desc.actuators[0][k] for k in ("dof_i", "dof_j", "disp_scale")}
    # the records a value patches are encoded once per value (period: emu_spec, c_given,
    # exp_act for 4 values; delay: emu_act for 4, the base's 4 ms patching nothing), reused
    # by every case above; not shipped to the workers
    assert sorted({(k[0][0], len(k[1])) for k in pl.frame_cache}) == [
        ("c_given", 1), ("emu_act", 1), ("emu_spec", 1), ("exp_act", 1)]
    assert len(pl.frame_cache) == 3 * 4 + 4
    assert P.cached("shipped", P.pack(pl)).frame_cache == {}
    items = [(c.id, c.axis_ops, c.ops) for c in sw.cases[:3]]
    got = S.run_cases(P.pack(pl), "t", items, sw.base_data, str(sw.base_path))
    for c, fig in zip(sw.cases[:3], got):
        same({k: v for k, v in S.run_case(sw.base_data, str(sw.base_path), c.ops).items() if k not in VOLATILE},
             {k: v for k, v in fig.items() if k not in VOLATILE})
    # a value the firmware's checks refuse, patched in: the generated validator names the key
    vk = P.value_key(sw.cases[0].axis_ops[1])
    pl.patches[1][vk] = {("emu_act", 0): ("set", {"tau": 10.0})}   # 10 s > RTHS_EMU_MAX_DELAY ticks
    from rths.schema import ConfigError
    with pytest.raises(ConfigError) as e:
        P.case_config(pl, sw.cases[0].axis_ops)
    assert "emulator.actuator[0].delay" in str(e.value)


def test_plan_falls_back_when_axes_share_a_field(tmp_path):
    """A ground-motion file axis and a pga axis both set ground.scale (pga / the record's
    peak): the cases are compiled whole, and the sweep says so."""
    p = tmp_path / "g.toml"
    p.write_text(f"""
[sweep]
base = "{BASE}"
[set]
"test.duration" = "1 s"
[[axis]]
kind = "ground_motion"
files = ["{GM_DIR / 'elCentro.AT2'}", "{GM_DIR / 'RSN6_IMPVALL.I_I-ELC180.AT2'}"]
[[axis]]
kind = "pga"
values = ["0.1 g", "0.2 g"]
[[axis]]
kind = "delay"
linspace = ["0 ms", "4 ms", 3]
""")
    sw = S.load_sweep(p, out=tmp_path / "o")
    assert [c.params["delay"] for c in sw.cases[:3]] == [0.0, pytest.approx(0.002), pytest.approx(0.004)]
    pl = S.build_plan(sw, proof=sw.validated)
    assert pl.full and "ground_motion and pga change the same configuration field" in pl.reason
    r = S.run_sweep(sw, n_workers=1, progress=False, plots=False)
    assert r.plan.full and r.n_run == len(sw.cases) == 12
    assert set(r.table.column("final_state").to_pylist()) == {"DONE"}


def test_random_quantities_keep_their_units(tmp_path):
    """Random draws of a quantity (uniform = ["0 ms", "8 ms"]) are written back with the SI
    unit (schema 2 refuses bare numbers there) and patched like grid values."""
    p = tmp_path / "r.toml"
    p.write_text(f"""
[sweep]
base = "{BASE}"
mode = "random"
n = 5
seed = 2
[set]
"ground_motion.file" = "{GM_DIR / 'elCentro.AT2'}"
"test.duration" = "1 s"
[[axis]]
kind = "delay"
uniform = ["0 ms", "8 ms"]
""")
    sw = S.load_sweep(p, out=tmp_path / "o")
    for c in sw.cases:
        assert 0 <= c.params["delay"] <= 0.008
        desc, _ = S.case_blob(sw.base_data, sw.base_path, c.ops)
        assert desc.emulator["actuator"][0]["delay"] == f"{c.params['delay']!r} s"
    pl = S.build_plan(sw, proof=sw.validated)
    assert not pl.full and pl.proven == 5


def test_batch_sizes_guided():
    """Cases per task: decreasing, the cases left / (2 x workers) within [2, 32] (1 when a
    sweep is too small to give every worker a task of 2), summing to the sweep."""
    from rths.sweep.execute import BATCH_MAX, BATCH_MIN, batch_sizes
    assert BATCH_MAX == 32 and BATCH_MIN == 2
    assert batch_sizes(320, 2) == [32] * 7 + [24, 18, 14, 10, 8, 6, 4, 3, 3, 2, 2, 2]
    assert batch_sizes(20, 2) == [5, 4, 3, 2, 2, 2, 2]
    assert batch_sizes(5, 2) == [2, 1, 1, 1] and batch_sizes(3, 4) == [1, 1, 1]
    for n, w in [(1, 1), (7, 3), (320, 1), (1000, 2), (12345, 64)]:
        b = batch_sizes(n, w)
        assert sum(b) == n and b == sorted(b, reverse=True) and max(b) <= BATCH_MAX
        assert S.batch_size(n, w) == b[0]
    assert batch_sizes(0, 2) == [] and S.batch_size(0, 2) == 1


def test_a_task_keeps_each_case_apart(tmp_path, monkeypatch):
    """A task's cases in three phases (rths.sweep.execute._run_batch): a case whose
    preparation fails is ERROR, a blob the SIL refuses (a flipped byte: CRC) is REJECTED,
    and neither touches its neighbours, whose figures equal the case run alone; with
    HOLD_BYTES = 0 (figures after every run) the figures are the same."""
    from rths.sweep import execute as E
    from rths.sweep import plan as P
    text = SWEEP20.replace('values = ["0.4 s", "0.6 s", "0.9 s", "1.2 s"]', 'values = ["0.5 s"]') \
                  .replace('values = ["0 ms", "2 ms", "4 ms", "6 ms", "8 ms"]', 'values = ["0 ms", "3 ms", "6 ms"]')
    sw = S.load_sweep(write_sweep(tmp_path, text, dur="1 s"), out=tmp_path / "o")
    pl = sw.plan

    def good(c):
        return lambda: P.case_config(pl, c.axis_ops)[::-1]

    def corrupt():
        blob, info = P.case_config(pl, sw.cases[1].axis_ops)
        return info, blob[:40] + bytes([blob[40] ^ 0xFF]) + blob[41:]

    def broken():
        raise S.SweepError("case: override x: no such key")

    jobs = [("a", good(sw.cases[0])), ("bad", broken), ("b", good(sw.cases[1])), ("crc", corrupt),
            ("c", good(sw.cases[2]))]
    alone = [E._run_batch([j], None)[0] for j in (jobs[0], jobs[2], jobs[4])]
    for hold in (E.HOLD_BYTES, 0):
        monkeypatch.setattr(E, "HOLD_BYTES", hold)
        figs = E._run_batch(jobs, str(tmp_path))
        assert [f["final_state"] for f in figs] == ["DONE", "ERROR", "DONE", "REJECTED", "DONE"]
        assert figs[1]["error"] == "SweepError: case: override x: no such key"
        assert figs[3]["error"].startswith("configuration rejected") and math.isnan(figs[3]["sil_s"])
        assert math.isnan(figs[1]["sil_s"]) and all(f["case_s"] > 0 for f in figs)
        for f, g in zip((figs[0], figs[2], figs[4]), alone):
            same({k: v for k, v in f.items() if k not in VOLATILE}, {k: v for k, v in g.items() if k not in VOLATILE})
            assert 0 < f["sil_s"] < f["case_s"]
    starts = [t[1] for t in trace(tmp_path) if t[0] == "start"]
    assert starts == ["a", "b", "crc", "c"] * 2            # the SIL runs, in order (ERROR never ran)
