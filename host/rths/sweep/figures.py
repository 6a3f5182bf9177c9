"""Key figures of one SIL case of a sweep (the columns of the results table)."""
from __future__ import annotations

import numpy as np

RUNNING = 3  # rths_run_state RUNNING (telemetry 'state')
N_MON = 6  # monitored DOF channels mon0..mon5

# key figures per case: name -> (arrow type, description)
FIGURES = {
    "final_state": ("string", "DONE | HOLD | ABORTED (SIL end state) | REJECTED | ERROR"),
    "stable": ("bool", "final_state == DONE, no safety trip, finite response"),
    "fault": ("int64", "first safety trip reason (rths_safe_reason, 0 = none)"),
    "fault_t": ("float64", "time of the first trip, s (NaN: none)"),
    "max_drift": ("float64", "largest peak inter-story drift of the monitored DOFs, m"),
    **{f"peak_drift_{i + 1}": ("float64", f"peak |u_{i + 1} - u_{i}| of monitored DOF {i + 1}, m "
                                          "(u_0 = 0: monitored DOFs are floors from the ground up)")
       for i in range(N_MON)},
    **{f"peak_u_{i + 1}": ("float64", f"peak |u| of monitored DOF {i + 1}, m") for i in range(N_MON)},
    "npe": ("float64", "normalized peak error desired x_d vs act0.disp, % (seed 001 eq. 14)"),
    "rms": ("float64", "normalized RMS error desired x_d vs act0.disp, % (seed 001 eq. 15)"),
    "xd_source": ("string", "x_d of npe/rms/J: mon (integrator displacement, before compensation) "
                            "| target (act0.target)"),
    "J1": ("float64", "benchmark J1 tracking delay, ms (ALGORITHMS.md 9.1)"),
    "J2": ("float64", "benchmark J2 normalized RMS tracking error, %"),
    "J3": ("float64", "benchmark J3 normalized peak tracking error, %"),
    "n_running": ("int64", "ticks in RUNNING"),
    "sil_s": ("float64", "wall time of the SIL run, s"),
    "case_s": ("float64", "wall time of the whole case: its blob (patch or compile), run and figures, s"),
    "worker": ("string", "host:pid of the worker process"),
    "error": ("string", "error message (REJECTED / ERROR), else empty"),
}


_BLANK = {k: (float("nan") if t == "float64" else 0 if t == "int64" else "" if t == "string" else False)
          for k, (t, _) in FIGURES.items()}


def _blank_figures() -> dict:
    return dict(_BLANK)


def key_figures(out: dict, desc) -> dict:
    """Key figures (FIGURES) of one SIL run: each array reduced once, the tracking figures
    by rths.indices.tracking_figures (equal bit for bit to npe, rms, benchmark_indices)."""
    return key_figures_many([(out, desc)])[0]


def key_figures_many(runs) -> list:
    """key_figures of several runs [(out, desc)]: the tracking figures of the runs whose
    x_d / x_m are equally long are computed together, one row each
    (rths.indices.tracking_figures_rows: the same values as one by one, bit for bit)."""
    from .. import indices
    figs, groups = [], {}
    for k, (out, desc) in enumerate(runs):
        fig, pair = _figures(out, desc)
        figs.append(fig)
        if pair is not None:
            groups.setdefault((pair[0].size, pair[2]), []).append((k, pair[0], pair[1]))
    for (_, dt), g in groups.items():
        if len(g) == 1:
            tf = [indices.tracking_figures(g[0][1], g[0][2], dt)]
        else:
            tf = indices.tracking_figures_rows(np.stack([x for _, x, _ in g]), np.stack([x for _, _, x in g]), dt)
        for (k, _, _), t in zip(g, tf):
            figs[k].update(t)
    return figs


_MAX = np.maximum.reduce     # = np.max, without its Python wrapper (a few us a call)


def _finite(x) -> bool:
    """All of x finite: a finite sum says so in one pass (an inf or NaN makes the sum
    non-finite); only a non-finite sum (or an overflow) looks at every value."""
    return bool(np.isfinite(x.sum()) or np.isfinite(x).all())


def _figures(out: dict, desc):
    """Every figure of one run but the tracking ones, and the pair (x_d, x_m, dt) these
    come from (None: not computable: never RUNNING twice, non-finite, x_d all zero)."""
    fig = dict(_BLANK)
    fig["final_state"] = out["final_state"]
    run = out["state"] == RUNNING
    idx = np.flatnonzero(run)
    nrun = idx.size
    fig["n_running"] = nrun
    fault = out["fault"]
    if fault.any():
        nz = np.flatnonzero(fault)
        fig["fault"] = int(fault[nz[0]])
        fig["fault_t"] = float(out["t"][nz[0]])
    nmon = len(desc.monitor)
    finite = False
    pair = None
    if nrun >= 2:
        # RUNNING is one stretch of ticks in every run that gets there: a slice, no copy
        sel = slice(int(idx[0]), int(idx[-1]) + 1) if idx[-1] - idx[0] == nrun - 1 else run
        finite = True
        below = None
        drift = []
        for i in range(nmon):
            u = out[f"mon{i}"][sel]
            finite = finite and _finite(u)
            fig[f"peak_u_{i + 1}"] = float(_MAX(np.abs(u)))
            fig[f"peak_drift_{i + 1}"] = (fig[f"peak_u_{i + 1}"] if below is None
                                          else float(_MAX(np.abs(u - below))))
            drift.append(fig[f"peak_drift_{i + 1}"])
            below = u
        fig["max_drift"] = max(drift) if nmon else float("nan")
        xd, xm, fig["xd_source"] = _desired(out, desc, run, idx)
        if _finite(xd) and _finite(xm) and _MAX(np.abs(xd)) > 0:
            pair = (xd, xm, 1.0 / out["rate_hz"])
    fig["stable"] = bool(out["final_state"] == "DONE" and fig["fault"] == 0 and finite)
    return fig, pair


def _desired(out: dict, desc, run, idx=None):
    """(x_d, x_m, source) of actuator 0 over RUNNING.  x_d is the integrator's actuator
    displacement before compensation: u_j - u_i of the actuator's DOFs from the monitored
    channels (mon[k+1] is the displacement the integrator committed for tick k: equal to
    act0.target[k] without compensation), when both DOFs are monitored and the integrator
    runs every tick; else act0.target (with step-rate compensation that is the compensated
    target, so the errors then measure the command tracking)."""
    a = desc.actuators[0]
    i, j = a["dof_i"], a["dof_j"]
    if idx is None:
        idx = np.flatnonzero(run)
    contiguous = idx.size >= 2 and idx[-1] - idx[0] == idx.size - 1 and idx[-1] + 1 < out["t"].size
    if desc.n_sub == 1 and j in desc.monitor and (i < 0 or i in desc.monitor) and contiguous:
        u = out[f"mon{desc.monitor.index(j)}"]
        if i >= 0:
            u = u - out[f"mon{desc.monitor.index(i)}"]
        k0, k1 = int(idx[0]), int(idx[-1]) + 1          # contiguous: slices, not fancy indexing
        return a["disp_scale"] * u[k0 + 1:k1 + 1], out["act0.disp"][k0:k1], "mon"
    return out["act0.target"][run], out["act0.disp"][run], "target"
