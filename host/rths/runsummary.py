"""The figures of a run (samples expected/received/lost, NPE/RMS, peak drifts), their
console summary and the run plots, for rths sil, rths run and rths record."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

RUNNING = 3  # rths_run_state RUNNING (telemetry 'state')


def run_ticks(desc) -> int:
    """Ticks of the run: the first n with n dt >= duration (exec.c)."""
    return int(math.ceil(desc.duration * desc.rate_hz - 1e-9))


def expected_running(desc) -> int:
    """RUNNING samples of a complete run: every run tick but the last (which is DONE)."""
    return run_ticks(desc) - 1


def run_summary(desc, data: dict, *, lost: int = 0, gaps=(), duplicates: int = 0,
                final_state: str = "", fault: int = 0) -> dict:
    """The figures of a run: samples, NPE/RMS (act0, RUNNING samples), peak drifts."""
    from . import indices as ix
    run = np.asarray(data["state"]) == RUNNING
    s = {"samples_expected": expected_running(desc), "samples_received": int(run.sum()),
         "samples_total": int(len(data["state"])), "samples_lost": int(lost),
         "gaps": [list(map(int, g)) for g in gaps], "duplicates": int(duplicates),
         "final_state": final_state, "fault": int(fault), "duration_s": desc.duration,
         "rate_hz": desc.rate_hz}
    if run.sum() > 1 and np.max(np.abs(data["act0.target"][run])) > 0:
        s["NPE_pct"] = ix.npe(data["act0.target"][run], data["act0.disp"][run])
        s["RMS_pct"] = ix.rms(data["act0.target"][run], data["act0.disp"][run])
    mon = list(desc.monitor)
    if run.any() and mon:
        u = [np.asarray(data[f"mon{j}"])[run] for j in range(len(mon))]
        peaks, labels = [], []
        for j, dof in enumerate(mon):
            below = mon.index(dof - 1) if dof - 1 in mon else None
            if dof == 0:
                d, lab = u[j], f"story 1 (DOF 1)"
            elif below is not None:
                d, lab = u[j] - u[below], f"story {dof + 1} (DOF {dof + 1} - DOF {dof})"
            else:
                d, lab = u[j], f"DOF {dof + 1} (displacement)"
            peaks.append(float(np.max(np.abs(d))))
            labels.append(lab)
        s["peak_drift_m"] = peaks
        s["peak_drift_labels"] = labels
    return s


def nan_figures(s: dict) -> list:
    """Names of the summary's figures that are NaN or infinite (a diverged or broken run:
    an error, never a figure)."""
    bad = []
    for k, v in s.items():
        vals = v if isinstance(v, list) else [v]
        if any(isinstance(x, float) and not math.isfinite(x) for x in vals):
            bad.append(k)
    return bad


def print_summary(s: dict, out=None) -> None:
    out = out or sys.stdout
    p = lambda *x: print(*x, file=out)  # noqa: E731
    p(f"samples: expected {s['samples_expected']}, received {s['samples_received']} (RUNNING), "
      f"lost {s['samples_lost']}" + (f" in gaps {s['gaps'][:5]}" if s["gaps"] else ""))
    p(f"final state {s['final_state']}, fault {s['fault']}")
    if "NPE_pct" in s:
        p(f"tracking (act0, target vs measured): NPE {s['NPE_pct']:.3f} %, RMS {s['RMS_pct']:.3f} %")
    for lab, v in zip(s.get("peak_drift_labels", []), s.get("peak_drift_m", [])):
        p(f"peak drift {lab}: {1000 * v:.2f} mm")


def run_plots(data: dict, out_dir, title: str) -> list:
    from . import plots
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    run = np.asarray(data["state"]) == RUNNING
    t = np.asarray(data["t"])[run]
    xd, xm, f = (np.asarray(data[k])[run] for k in ("act0.target", "act0.disp", "act0.force"))
    paths = [out / "desired_vs_measured.png", out / "tracking_error.png", out / "hysteresis.png"]
    plots.desired_vs_measured(t, xd, xm, paths[0], title=f"{title}: desired vs measured")
    plots.tracking_error(t, xd, xm, paths[1], title=f"{title}: tracking error")
    plots.hysteresis(xm, f, paths[2], title=f"{title}: first story (experimental)")
    return paths
