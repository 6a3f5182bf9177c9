"""One-page run summary: a PNG of the key figures and an HTML page with the indices.

``report_from_arrays`` takes numpy arrays; ``report_from_h5`` reads a run file whose
channels are datasets ``/channels/<name>`` (h5py needed; the run-file layout is owned
by the run tools, so the channel names are parameters).
"""
from __future__ import annotations

import base64
import html
import json
from pathlib import Path

import numpy as np

from . import indices as ix
from .plots import _figure, _save


def _fmt(v) -> str:
    if isinstance(v, (float, np.floating)):
        return f"{v:.6g}"
    return html.escape(str(v))


def report_from_arrays(out_dir, t, x_d, x_m, f_m=None, extra: dict | None = None,
                       title: str = "RTHS run", name: str = "report") -> dict:
    """Write ``<out_dir>/<name>.png`` and ``<name>.html`` (and ``<name>.json`` with the
    numbers).  t (s), x_d desired and x_m measured displacement (m), f_m measured force
    (N, optional), extra: more key figures to list (name -> value).  Returns a dict with
    the paths and the indices."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t = np.asarray(t, dtype=float)
    x_d = np.asarray(x_d, dtype=float)
    x_m = np.asarray(x_m, dtype=float)
    if x_d.size < 16:
        raise ValueError(f"the run holds {x_d.size} RUNNING samples: too few for a report")
    steps = np.diff(t)
    dt = float(np.median(steps[steps > 0])) if np.any(steps > 0) else 0.0
    if not dt > 0:
        raise ValueError("the time channel does not advance: no report")
    idx = ix.summary(x_d, x_m, dt, f_m=f_m)
    figures = dict(idx)
    if extra:
        figures.update(extra)

    fig, ax = _figure(2, 2, size=(11, 7.5))
    mm_d, mm_m = 1000 * x_d, 1000 * x_m            # plotted in mm
    a = ax[0, 0]
    a.plot(t, mm_d, lw=0.9, label="desired")
    a.plot(t, mm_m, lw=0.9, ls="--", label="measured")
    a.set_xlabel("time (s)")
    a.set_ylabel("displacement (mm)")
    a.legend(fontsize=8)
    a.set_title("Desired vs measured", fontsize=10)
    a = ax[0, 1]
    a.plot(t, mm_m - mm_d, lw=0.8, color="C3")
    a.set_xlabel("time (s)")
    a.set_ylabel("x_m - x_d (mm)")
    a.set_title(f"Tracking error: NPE {idx['NPE_pct']:.2f} %, RMS {idx['RMS_pct']:.2f} %", fontsize=10)
    a = ax[1, 0]
    a.plot(mm_d, mm_m, lw=0.8)
    lim = float(np.max(np.abs(np.concatenate([mm_d, mm_m])))) or 1.0
    a.plot([-lim, lim], [-lim, lim], "k:", lw=0.8)
    a.set_aspect("equal")
    a.set_xlabel("desired (mm)")
    a.set_ylabel("measured (mm)")
    a.set_title(f"Synchronization subspace: FEI amp {idx['FEI_amplitude']:.3f}, "
                f"delay {1000 * idx['FEI_delay_s']:.2f} ms", fontsize=10)
    a = ax[1, 1]
    if f_m is not None:
        a.plot(mm_m, np.asarray(f_m) / 1000, lw=0.8)
        a.set_xlabel("measured displacement (mm)")
        a.set_ylabel("force (kN)")
        a.set_title("Hysteresis", fontsize=10)
    else:
        ti = ix.tracking_indicator(x_d, x_m)
        a.plot(t, ti, lw=0.9)
        a.set_xlabel("time (s)")
        a.set_ylabel("TI (m^2)")
        a.set_title("Tracking indicator (negative: lag)", fontsize=10)
    for a in ax.ravel():
        a.grid(alpha=0.3)
    fig.suptitle(title, fontsize=12)
    png = _save(fig, out / f"{name}.png")

    rows = "\n".join(f"<tr><td>{html.escape(str(k))}</td><td>{_fmt(v)}</td></tr>" for k, v in figures.items())
    b64 = base64.b64encode(png.read_bytes()).decode("ascii")
    page = f"""<!doctype html>
<html><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>body{{font-family:sans-serif;max-width:1150px;margin:1em auto}}
table{{border-collapse:collapse}}td{{border:1px solid #ccc;padding:2px 8px}}</style></head>
<body><h1>{html.escape(title)}</h1>
<p>{t.size} samples, dt = {dt:.6g} s, duration {t[-1] - t[0]:.3f} s.</p>
<table>{rows}</table>
<p><img src="data:image/png;base64,{b64}" alt="summary figures" style="width:100%"></p>
</body></html>
"""
    page_path = out / f"{name}.html"
    page_path.write_text(page)
    js = out / f"{name}.json"
    js.write_text(json.dumps({k: (float(v) if isinstance(v, (int, float, np.floating, np.integer)) else str(v))
                              for k, v in figures.items()}, indent=2))
    return {"png": png, "html": page_path, "json": js, "indices": figures}


_DESIRED = ("x_d", "x_t", "x_c", "desired", "target", "cmd", "disp_target")
_MEASURED = ("x_m", "measured", "meas", "disp_meas", "lvdt")
_FORCE = ("f_m", "force", "load_cell", "force_meas")
_TIME = ("t", "time")


def _pick(group, names, given):
    if given is not None:
        if given not in group:
            raise KeyError(f"channel {given!r} not in /channels (have: {sorted(group.keys())})")
        return given
    for n in names:
        if n in group:
            return n
    return None


def report_from_h5(path, out_dir=None, desired=None, measured=None, force=None, title=None,
                   name: str = "report") -> dict:
    """Report from a run file: datasets ``/channels/<name>``.  Channel names default to
    the first present of x_d/x_t/x_c..., x_m/measured..., f_m/force...; time from
    ``/channels/t`` or the ``dt`` attribute (s) of ``/channels`` or the file."""
    try:
        import h5py
    except ImportError as e:                       # pragma: no cover
        raise RuntimeError("report_from_h5 needs h5py (pip install 'rths[h5]')") from e
    path = Path(path)
    out_dir = path.with_suffix("") if out_dir is None else Path(out_dir)
    with h5py.File(path, "r") as f:
        if "channels" not in f:
            raise KeyError(f"{path}: no /channels group")
        g = f["channels"]
        nd = _pick(g, _DESIRED, desired)
        nm = _pick(g, _MEASURED, measured)
        if nd is None or nm is None:
            raise KeyError(f"{path}: need desired and measured channels (have: {sorted(g.keys())})")
        x_d = np.asarray(g[nd][()], dtype=float).ravel()
        x_m = np.asarray(g[nm][()], dtype=float).ravel()
        nf = _pick(g, _FORCE, force)
        f_m = np.asarray(g[nf][()], dtype=float).ravel() if nf else None
        nt = _pick(g, _TIME, None)
        if nt is not None:
            t = np.asarray(g[nt][()], dtype=float).ravel()
        else:
            dt = g.attrs.get("dt", f.attrs.get("dt"))
            if dt is None:
                raise KeyError(f"{path}: no /channels/t and no dt attribute")
            t = np.arange(x_d.size) * float(dt)
        extra = {"file": path.name, "desired channel": nd, "measured channel": nm}
        if "state" in g:  # the indices describe the RUNNING part (not the ARM ramp, not a HOLD tail)
            run = np.asarray(g["state"][()], dtype=float).ravel() == 3
            if run.size == x_d.size:
                x_d, x_m, t = x_d[run], x_m[run], t[run]
                f_m = f_m[run] if f_m is not None else None
    return report_from_arrays(out_dir, t, x_d, x_m, f_m=f_m, extra=extra,
                              title=title or f"RTHS run {path.stem}", name=name)
