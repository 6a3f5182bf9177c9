"""The sweep's key figures (rths.sweep.figures.key_figures, one pass over each array) equal
those of the implementation before it (kept here as the reference: per-figure calls of
rths.indices' npe / rms / benchmark_indices, J1 by the lag-by-lag loop), bit for bit, on
synthetic runs (faults, NaN, several monitored DOFs, a broken RUNNING stretch, the
target source) and on every case of the benchmark sweep (tests/bench/bench_sweep.py: 5
periods x 64 delays, 3 s of El Centro, run in the SIL)."""
import math
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import j1_loop

from rths import indices as ix
from rths.sweep import figures as F

ROOT = Path(__file__).resolve().parents[2]


def reference_figures(out, desc):
    """key_figures as it was (c157e37), with J1 from the lag-by-lag loop."""
    fig = F._blank_figures()
    fig["final_state"] = out["final_state"]
    run = out["state"] == F.RUNNING
    fig["n_running"] = int(run.sum())
    fault = out["fault"]
    nz = np.flatnonzero(fault != 0)
    if nz.size:
        fig["fault"] = int(fault[nz[0]])
        fig["fault_t"] = float(out["t"][nz[0]])
    nmon = len(desc.monitor)
    if run.sum() >= 2:
        u = np.stack([out[f"mon{i}"][run] for i in range(nmon)], 1)
        finite = bool(np.all(np.isfinite(u)))
        below = np.zeros(u.shape[0])
        for i in range(nmon):
            fig[f"peak_u_{i + 1}"] = float(np.max(np.abs(u[:, i])))
            fig[f"peak_drift_{i + 1}"] = float(np.max(np.abs(u[:, i] - below)))
            below = u[:, i]
        fig["max_drift"] = max(fig[f"peak_drift_{i + 1}"] for i in range(nmon))
        a = desc.actuators[0]
        i, j = a["dof_i"], a["dof_j"]
        idx = np.flatnonzero(run)
        contiguous = idx.size >= 2 and idx[-1] - idx[0] == idx.size - 1 and idx[-1] + 1 < out["t"].size
        if desc.n_sub == 1 and j in desc.monitor and (i < 0 or i in desc.monitor) and contiguous:
            uj = out[f"mon{desc.monitor.index(j)}"]
            if i >= 0:
                uj = uj - out[f"mon{desc.monitor.index(i)}"]
            xd, xm, fig["xd_source"] = a["disp_scale"] * uj[idx + 1], out["act0.disp"][idx], "mon"
        else:
            xd, xm, fig["xd_source"] = out["act0.target"][run], out["act0.disp"][run], "target"
        if np.all(np.isfinite(xd)) and np.all(np.isfinite(xm)) and np.max(np.abs(xd)) > 0:
            fig["npe"] = ix.npe(xd, xm)
            fig["rms"] = ix.rms(xd, xm)
            fig["J1"] = 1000.0 * (j1_loop(xd, xm) * (1.0 / out["rate_hz"]))
            fig["J2"] = 100.0 * float(np.std(xm - xd) / np.std(xd))
            fig["J3"] = 100.0 * float(np.max(np.abs(xm - xd)) / np.max(np.abs(xd)))
    else:
        finite = False
    fig["stable"] = bool(out["final_state"] == "DONE" and fig["fault"] == 0 and finite)
    return fig


def assert_same(a, b):
    assert a.keys() == b.keys()
    for k in a:
        x, y = a[k], b[k]
        if isinstance(x, float) and math.isnan(x):
            assert isinstance(y, float) and math.isnan(y), k
        else:
            assert type(x) is type(y) and x == y, (k, x, y)


def synthetic(n=2000, nmon=1, delay=5, seed=0, dof=(-1, 0), n_sub=1, scale=1.0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 1024.0
    state = np.full(n, F.RUNNING)
    state[:50] = 2                 # ARMED
    state[-20:] = 4                # DONE
    mon = [np.cumsum(rng.standard_normal(n)) * 1e-3 * (k + 1) for k in range(nmon)]
    i, j = dof
    xd = mon[j] - (mon[i] if i >= 0 else 0)
    disp = np.concatenate((np.zeros(delay + 1), xd[:n - delay - 1])) * scale
    out = {"t": t, "state": state, "fault": np.zeros(n), "final_state": "DONE", "rate_hz": 1024.0,
           "act0.disp": disp, "act0.target": xd + 1e-4 * rng.standard_normal(n),
           **{f"mon{k}": mon[k] for k in range(nmon)}}
    desc = SimpleNamespace(n_sub=n_sub, monitor=list(range(nmon)),
                           actuators=[{"dof_i": i, "dof_j": j, "disp_scale": scale}])
    return out, desc


def _variants():
    yield synthetic()
    yield synthetic(nmon=3, dof=(0, 1), delay=12, seed=1)
    yield synthetic(nmon=6, dof=(4, 5), delay=0, seed=2, scale=0.5)
    yield synthetic(n_sub=2, delay=3, seed=3)                       # target source
    out, d = synthetic(seed=4)
    out["fault"][900:] = 7
    out["state"][900:] = 6
    out["final_state"] = "ABORTED"
    yield out, d                                                    # a trip
    out, d = synthetic(seed=5)
    out["mon0"][700] = np.nan
    yield out, d                                                    # non-finite response
    out, d = synthetic(seed=6)
    out["state"][400:410] = 5                                       # a HOLD: RUNNING in two pieces
    yield out, d
    out, d = synthetic(seed=7)
    out["state"][:] = 2                                             # never ran
    yield out, d
    out, d = synthetic(seed=8)
    for k in ("mon0", "act0.disp", "act0.target"):
        out[k] = np.zeros_like(out[k])                              # nothing moved: no tracking figures
    yield out, d


@pytest.mark.parametrize("k", range(9))
def test_key_figures_equal_the_reference_on_synthetic_runs(k):
    out, desc = list(_variants())[k]
    assert_same(F.key_figures(out, desc), reference_figures(out, desc))


def test_key_figures_many_equal_the_reference_on_synthetic_runs():
    """The synthetic runs together (rows of one array where x_d has the same length) and
    each twice, in one key_figures_many call."""
    runs = list(_variants()) * 2
    for got, (out, desc) in zip(F.key_figures_many(runs), runs):
        assert_same(got, reference_figures(out, desc))


def test_key_figures_equal_the_reference_on_the_bench_sweep(tmp_path, gm_dir):
    """All 320 cases of the benchmark sweep, patched by the plan and run in the SIL: every
    key figure equals the reference's, one case at a time (key_figures) and 32 at once
    (key_figures_many, as a worker computes them); J1 is (delay + 1 tick) rounded up to
    the tick."""
    from rths import sil, sweep as S
    from rths.sweep import plan as P
    try:
        sil.library()
    except sil.SilError as e:
        pytest.skip(str(e))
    sys.path.insert(0, str(ROOT / "tests" / "bench"))
    import bench_sweep
    p = tmp_path / "bench.toml"
    p.write_text(bench_sweep.SWEEP.format(periods=", ".join(f'"{x}"' for x in bench_sweep.PERIODS_320), base=ROOT / "hil" / "scenarios" / "sweep_base_sdof.toml",
                                          gm=gm_dir / "elCentro.AT2"))
    sw = S.load_sweep(p, out=tmp_path / "out")
    assert len(sw.cases) == 320 and not sw.plan.full
    dt = 1.0 / 1024
    n_stable = 0
    held = []
    for c in sw.cases:
        blob, info = P.case_config(sw.plan, c.axis_ops)
        out = sil.run_blob(blob, duration_hint=info.duration + 60.0)
        got = F.key_figures(out, info)
        ref = reference_figures(out, info)
        assert_same(got, ref)
        held.append((out, info, ref))
        if len(held) == 32:
            for g, (_, _, r) in zip(F.key_figures_many([(o, d) for o, d, _ in held]), held):
                assert_same(g, r)
            held = []
        assert got["xd_source"] == "mon"
        if got["stable"]:   # (long delays at short periods trip the safety: HOLD)
            n_stable += 1
            ticks = math.ceil(round((c.params["delay"] + dt) / dt, 6))
            assert abs(got["J1"] - 1000 * ticks * dt) <= 1000 * dt + 1e-9
    assert n_stable >= 200


def test_plan_cache_never_returns_another_plan_under_the_same_token():
    """A worker keeps the last plans it unpickled by token: a token reused for another
    plan (two sweeps on the same long-lived workers with a caller's fixed token) must get
    its own plan, not the stale one (found by bench_sweep: 960 of 1280 cases ERROR)."""
    import pickle
    from rths.sweep import plan as P
    a, b = pickle.dumps({"plan": 1}), pickle.dumps({"plan": 2})
    assert P.cached("same-token", a) == {"plan": 1}
    assert P.cached("same-token", b) == {"plan": 2}
    assert P.cached("same-token", a) == {"plan": 1}
