"""Summary plots of a sweep's results table."""
from __future__ import annotations

import numpy as np

from .spec import Sweep

def _axis_of(sw: Sweep, kinds):
    for a in sw.axes:
        if a.kind in kinds:
            return a
    return None


def summary_plots(sw: Sweep, table) -> list:
    """The summary PNGs that the sweep's axes allow: rms_vs_delay.png (needs a delay axis),
    drift_cdf.png (needs a pga or scale axis)."""
    from .. import plots as P
    out = []
    cols = table.to_pydict()
    stable = np.asarray(cols["stable"], dtype=bool)
    d_ax = _axis_of(sw, {"delay"})
    if d_ax is not None:
        p_ax = _axis_of(sw, {"period"})
        delay = np.asarray(cols[d_ax.name], dtype=float)
        rms = np.asarray(cols["rms"], dtype=float)
        groups = sorted(set(cols[p_ax.name])) if p_ax else [None]
        xs = sorted(set(delay))
        key = delay
        if len(xs) > 12:                      # sampled delays: 10 bins, plotted at their centres
            edges = np.linspace(min(xs), max(xs), 11)
            key = np.clip(np.digitize(delay, edges[1:-1]), 0, 9)
            xs = list(range(10))
            centres = 0.5 * (edges[1:] + edges[:-1])
        ys, labels = [], []
        for g in groups:
            sel = np.ones(len(delay), bool) if g is None else np.asarray([v == g for v in cols[p_ax.name]])
            y = []
            for x in xs:
                m = sel & (key == x) & stable & np.isfinite(rms)
                y.append(float(np.mean(rms[m])) if m.any() else float("nan"))
            ys.append(y)
            labels.append("all cases" if g is None else f"T = {g:g} s")
        others = [a.name for a in sw.axes if a is not d_ax and a is not p_ax]
        title = "RMS error vs actuator delay" + (f" (mean over {', '.join(others)})" if others else "")
        if key is not delay:
            xs = centres
        out.append(P.curves(1000 * np.asarray(xs), ys, sw.out / "rms_vs_delay.png", labels=labels,
                            xlabel="delay (ms)", ylabel="RMS error x_d vs act0.disp (%)",
                            title=title, logy=True))
    h_ax = _axis_of(sw, {"pga", "scale"})
    if h_ax is not None:
        fig, ax = P._figure(size=(7, 4.2))
        drift = np.asarray(cols["max_drift"], dtype=float)
        hz = cols[h_ax.name]
        for g in sorted(set(hz)):
            m = np.asarray([v == g for v in hz]) & np.isfinite(drift) & stable  # unstable: no drift
            x = np.sort(drift[m])
            if not x.size:
                continue
            lab = f"PGA {g / 9.80665:.3g} g" if h_ax.kind == "pga" else f"scale {g:g}"
            ax[0, 0].step(1000 * x, np.arange(1, x.size + 1) / x.size, where="post",
                          label=f"{lab} (n={x.size})")
        ax[0, 0].set_xlabel("peak inter-story drift (mm)")
        ax[0, 0].set_ylabel("cumulative probability")
        ax[0, 0].set_title("CDF of peak inter-story drift per hazard level (stable cases)", fontsize=10)
        ax[0, 0].grid(alpha=0.3)
        ax[0, 0].legend(fontsize=8)
        out.append(P._save(fig, sw.out / "drift_cdf.png"))
    return out
