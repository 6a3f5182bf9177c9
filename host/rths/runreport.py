"""`rths report RUN.h5`: a report of a run file fit for a lab log or a paper.

What it states (every number with its unit; plots in engineering units: mm, kN, ms, s):
  * the test name, kind (run/sil/record), final state and fault, samples expected /
    received / lost, tick rate and duration, software (rths version, git describe, schema
    version), when it was written;
  * tracking indices of the RUNNING samples (rths.indices: NPE, RMS, FEI, ...);
  * the sensor-noise level: as configured for the emulated sensors (TOML
    [emulator.actuator.sensors]) and as measured on the samples before ARM (the standard
    deviation of the displacement and force readings while nothing moves);
  * tick timing: the wake-up latency figures of the target (mean/worst, from its status)
    and the histogram of the tick execution times (telemetry tick_ns);
figures: desired vs measured displacement, tracking error, its amplitude spectrum (FFT),
synchronization subspace, hysteresis of each actuator titled with its location (as in
the TOML), ATS estimates over time, story drift histories, the tick duration histogram.
Written as PNG files, one self-contained HTML page (images inline) and, on request, PDF.
"""
from __future__ import annotations

import base64
import html
import json
import math
import tomllib
from pathlib import Path

import numpy as np

from . import indices as ix
from .labels import actuator_location, drift_series
from .plots import _figure, _save

RUNNING, ARMED = 3, 2
FAULT_NAMES = ["none", "nonfinite", "stroke_cmd", "stroke_meas", "vel_cmd", "vel_meas", "acc_cmd", "force",
               "jump", "stuck", "overrun", "external", "sensor_lost", "energy", "interlock"]


class ReportError(RuntimeError):
    pass


def _test_layout(toml_text: str, n_act: int, n_mon: int):
    """(actuator locations, monitored DOFs 0-based, configured noise) from the TOML text,
    read directly (the ground-motion file need not exist where the report is made)."""
    locs = [f"actuator {k + 1}" for k in range(n_act)]
    mon = list(range(n_mon))
    noise = []
    try:
        d = tomllib.loads(toml_text) if toml_text else {}
    except tomllib.TOMLDecodeError:
        d = {}
    for k, a in enumerate(d.get("actuator", [])[:n_act]):
        b = a.get("between")
        if isinstance(b, list) and len(b) == 2:
            lo = -1 if b[0] in ("ground", 0) else int(b[0]) - 1
            hi = -1 if b[1] in ("ground", 0) else int(b[1]) - 1
            locs[k] = f"actuator {k + 1} at {actuator_location(lo, hi)}"
    dofs = d.get("monitor", {}).get("dofs")
    if isinstance(dofs, list) and len(dofs) == n_mon:
        mon = [int(x) - 1 for x in dofs]
    for k, a in enumerate((d.get("emulator", {}) or {}).get("actuator", [])[:n_act]):
        s = a.get("sensors", {}) or {}
        if s:
            noise.append((k, s.get("disp_noise", "default 16 um"), s.get("force_noise", "default 2.18 N")))
    return locs, mon, noise


def is_run_file(path) -> bool:
    """An rths run file (runfile.py layout: attribute format = "rths-run")."""
    try:
        import h5py
        with h5py.File(path, "r") as f:
            v = f.attrs.get("format", "")
            return (v.decode() if isinstance(v, bytes) else v) == "rths-run"
    except (OSError, ImportError):
        return False


def _read(path):
    from . import runfile
    try:
        return runfile.read(path)
    except (OSError, KeyError) as e:
        raise ReportError(f"{path}: not a run file ({e})") from None


def _fault_name(code) -> str:
    c = int(code or 0)
    return FAULT_NAMES[c] if 0 <= c < len(FAULT_NAMES) else str(c)


def _spectrum(e, dt):
    """One-sided amplitude spectrum of e (Hann window, amplitude-corrected): f (Hz), |E|."""
    n = e.size
    if n < 8:
        return np.zeros(0), np.zeros(0)
    w = np.hanning(n)
    E = np.fft.rfft((e - e.mean()) * w)
    amp = 2.0 * np.abs(E) / w.sum()
    return np.fft.rfftfreq(n, dt), amp


def report_run(path, out_dir=None, *, pdf: bool = False, name: str = "report") -> dict:
    """Write <out_dir>/<name>.png (the summary page), <name>-<figure>.png, <name>.html (one
    self-contained file) and optionally <name>.pdf; returns {png, html, pdf, pngs, facts}."""
    path = Path(path)
    r = _read(path)
    ch, units, attrs, sm = r["channels"], r["units"], r["attrs"], r["summary"]
    for need in ("state", "act0.target", "act0.disp"):
        if need not in ch:
            raise ReportError(f"{path}: channel {need} missing (have {sorted(ch)})")
    out = path.with_suffix("") if out_dir is None else Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    state = np.asarray(ch["state"])
    run = state == RUNNING
    if run.sum() < 2:
        raise ReportError(f"{path}: fewer than 2 RUNNING samples")
    rate = float(attrs.get("rate_hz") or sm.get("rate_hz") or 0) or None
    t = np.asarray(ch["t"])[run] if "t" in ch else np.arange(run.sum()) / (rate or 1.0)
    dt = 1.0 / rate if rate else float(np.median(np.diff(t)))
    n_act = sum(1 for k in range(8) if f"act{k}.disp" in ch)
    n_mon = sum(1 for k in range(6) if f"mon{k}" in ch)
    locs, mon, noise_cfg = _test_layout(r["toml"], n_act, n_mon)
    xd, xm = np.asarray(ch["act0.target"])[run], np.asarray(ch["act0.disp"])[run]
    idx = ix.summary(xd, xm, dt, f_m=np.asarray(ch["act0.force"])[run] if "act0.force" in ch else None)
    ts = sm.get("target_status") or {}

    # ---- facts (every number with its unit) ----
    facts = [("test", attrs.get("test_name") or path.stem),
             ("kind", attrs.get("kind", "?")),
             ("final state", f"{sm.get('final_state', '?')}"),
             ("fault", f"{_fault_name(sm.get('fault', 0))} ({int(sm.get('fault', 0) or 0)})"),
             ("samples expected (RUNNING)", f"{sm.get('samples_expected', '?')}"),
             ("samples received (RUNNING)", f"{int(run.sum())}"),
             ("samples lost", f"{sm.get('samples_lost', 0)}" + (f" in gaps {sm.get('gaps')[:5]}" if sm.get("gaps") else "")),
             ("tick rate", f"{rate:g} Hz" if rate else "?"),
             ("duration (RUNNING)", f"{t[-1] - t[0] + dt:.4f} s"),
             ("rths version", f"{attrs.get('rths_version', '?')} (git {attrs.get('git_describe') or 'n/a'})"),
             ("created", attrs.get("created", "?"))]
    if r["blob"][8:12]:
        facts.append(("configuration schema", f"{int.from_bytes(r['blob'][8:12], 'little')}"))
    facts += [("NPE (act 1, RUNNING)", f"{idx['NPE_pct']:.3f} %"), ("RMS (act 1, RUNNING)", f"{idx['RMS_pct']:.3f} %"),
              ("FEI amplitude", f"{idx['FEI_amplitude']:.4f}"), ("FEI delay", f"{1e3 * idx['FEI_delay_s']:.3f} ms")]
    for k, dn, fn in noise_cfg:
        facts.append((f"sensor noise configured (act {k + 1}, emulator)", f"displacement {dn} RMS, force {fn} RMS"))
    pre = state < ARMED
    if pre.sum() >= 32:
        sd = float(np.std(np.asarray(ch["act0.disp"])[pre]))
        sf = float(np.std(np.asarray(ch["act0.force"])[pre])) if "act0.force" in ch else float("nan")
        facts.append(("sensor noise measured before ARM (act 1)",
                      f"displacement {1e6 * sd:.2f} um RMS, force {sf:.3g} N RMS ({int(pre.sum())} samples at rest)"))
    else:
        facts.append(("sensor noise measured before ARM", "not measurable: fewer than 32 samples before ARM in the file"))
    if ts:
        facts.append(("wake-up latency (target)", f"mean {ts.get('mean_wake_ns', 0) / 1e3:.1f} us, worst "
                                                  f"{ts.get('worst_wake_ns', 0) / 1e3:.1f} us"))
        facts.append(("tick duration (target status)", f"mean {ts.get('mean_tick_ns', 0) / 1e3:.2f} us, worst "
                                                       f"{ts.get('worst_tick_ns', 0) / 1e3:.2f} us"))
        facts.append(("overruns / stale reads during the run",
                      f"{ts.get('overruns_during_run', ts.get('overruns', '?'))} / "
                      f"{ts.get('stale_reads_during_run', ts.get('stale_reads', '?'))}"))
    else:
        facts.append(("wake-up latency", "not recorded (lockstep SIL: no clock)" if attrs.get("kind") == "sil"
                      else "not recorded in this file"))
    for lab, v in zip(sm.get("peak_drift_labels", []) or [], sm.get("peak_drift_m", []) or []):
        facts.append((f"peak drift {lab}", f"{1e3 * float(v):.3f} mm"))

    # ---- figures ----
    pngs = {}

    def fig_(key, draw, size=(7.0, 4.0)):
        fig, ax_ = _figure(1, 1, size=size)
        a = ax_[0, 0]
        draw(a)
        a.grid(alpha=0.3)
        pngs[key] = _save(fig, out / f"{name}-{key}.png")

    def disp(a):
        a.plot(t, 1e3 * xd, lw=0.9, label="desired x_d")
        a.plot(t, 1e3 * xm, lw=0.9, ls="--", label="measured x_m")
        a.set(xlabel="time [s]", ylabel="displacement [mm]", title=f"Desired vs measured, {locs[0]}")
        a.legend(fontsize=8)
    fig_("displacement", disp)

    e = xd - xm

    def err(a):
        a.plot(t, 1e3 * e, lw=0.8, color="C3")
        a.set(xlabel="time [s]", ylabel="x_d - x_m [mm]",
              title=f"Tracking error: NPE {idx['NPE_pct']:.2f} %, RMS {idx['RMS_pct']:.2f} %")
    fig_("tracking_error", err)

    f_hz, amp = _spectrum(e, dt)

    def fft(a):
        a.semilogy(f_hz[1:], 1e3 * np.maximum(amp[1:], 1e-15), lw=0.8, color="C3")
        a.set(xlabel="frequency [Hz]", ylabel="|E(f)| [mm]", title="Amplitude spectrum of the tracking error",
              xlim=(0, min(0.5 / dt, 50.0)))
    fig_("error_fft", fft)

    def sync(a):
        a.plot(1e3 * xd, 1e3 * xm, lw=0.8)
        lim = float(np.max(np.abs(np.concatenate([xd, xm])))) * 1e3 or 1.0
        a.plot([-lim, lim], [-lim, lim], "k:", lw=0.8)
        a.set_aspect("equal")
        a.set(xlabel="desired x_d [mm]", ylabel="measured x_m [mm]",
              title=f"Synchronization subspace: FEI delay {1e3 * idx['FEI_delay_s']:.2f} ms")
    fig_("synchronization", sync, size=(5.5, 5.0))

    for k in range(n_act):
        if f"act{k}.force" not in ch:
            continue

        def hyst(a, k=k):
            a.plot(1e3 * np.asarray(ch[f"act{k}.disp"])[run], 1e-3 * np.asarray(ch[f"act{k}.force"])[run], lw=0.8)
            a.set(xlabel="measured displacement [mm]", ylabel="measured force [kN]",
                  title=f"Hysteresis of the experimental substructure, {locs[k]}")
        fig_(f"hysteresis_act{k + 1}", hyst)

    if "ats.amp" in ch:
        def ats(a):
            a.plot(t, np.asarray(ch["ats.amp"])[run], lw=0.9, label="amplitude factor [1]")
            a.set(xlabel="time [s]", ylabel="amplitude factor [1]", title="ATS estimates over time")
            b = a.twinx()
            b.plot(t, 1e3 * np.asarray(ch["ats.delay"])[run], lw=0.9, color="C1", label="delay [ms]")
            b.set_ylabel("delay [ms]")
            a.legend(loc="upper left", fontsize=8)
            b.legend(loc="upper right", fontsize=8)
        fig_("ats", ats)

    if n_mon:
        def drift(a):
            u = [np.asarray(ch[f"mon{j}"])[run] for j in range(n_mon)]
            for lab, j, below in drift_series(mon):
                d = u[j] - (u[below] if below is not None else 0.0)
                a.plot(t, 1e3 * d, lw=0.8, label=lab)
            a.set(xlabel="time [s]", ylabel="drift [mm]", title="Story drift histories")
            a.legend(fontsize=7)
        fig_("story_drifts", drift)

    tick_ns = np.asarray(ch.get("tick_ns", np.zeros(0)))[run] if "tick_ns" in ch else np.zeros(0)
    measured = tick_ns[tick_ns > 0]

    def ticks(a):
        if measured.size:
            a.hist(measured / 1e3, bins=60, color="C2")
            a.set_yscale("log")
            a.set(xlabel="tick execution time [us]", ylabel="ticks",
                  title=f"Tick duration: median {np.median(measured) / 1e3:.1f} us, "
                        f"max {measured.max() / 1e3:.1f} us, budget {1e6 * dt:.0f} us")
            a.axvline(1e6 * dt, color="k", ls=":", lw=0.8)
        else:
            a.text(0.5, 0.5, "tick times not measured (lockstep SIL)", ha="center", va="center",
                   transform=a.transAxes)
            a.set(title="Tick duration")
    fig_("tick_timing", ticks)
    if measured.size:
        facts.append(("tick duration (telemetry)", f"median {np.median(measured) / 1e3:.2f} us, p99.9 "
                                                   f"{np.quantile(measured, 0.999) / 1e3:.2f} us, max "
                                                   f"{measured.max() / 1e3:.2f} us of a {1e6 * dt:.1f} us period"))

    # ---- the summary page (PNG) ----
    from .plots import _plt
    plt = _plt()
    keys = list(pngs)
    nrow = math.ceil(len(keys) / 3)
    fig, ax = plt.subplots(nrow + 1, 3, figsize=(16, 4.2 * nrow + 2.5),
                           gridspec_kw={"height_ratios": [0.55] + [1] * nrow})
    for a in ax[0]:
        a.axis("off")
    half = math.ceil(len(facts) / 2)
    for col, part in ((0, facts[:half]), (1, facts[half:])):
        ax[0, col].text(0, 1, "\n".join(f"{k}: {v}" for k, v in part), va="top", family="monospace", fontsize=7.5,
                        transform=ax[0, col].transAxes)
    for a, key in zip(ax[1:].ravel(), keys):
        a.imshow(plt.imread(str(pngs[key])))
        a.axis("off")
    for a in ax[1:].ravel()[len(keys):]:
        a.axis("off")
    fig.suptitle(f"{attrs.get('test_name') or path.stem}: {sm.get('final_state', '?')}", fontsize=13)
    png = _save(fig, out / f"{name}.png", dpi=100)

    # ---- one self-contained HTML file ----
    rows = "\n".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(str(v))}</td></tr>" for k, v in facts)
    imgs = "\n".join(f'<figure><img alt="{k}" src="data:image/png;base64,'
                     f'{base64.b64encode(p.read_bytes()).decode()}"><figcaption>{html.escape(k)}</figcaption></figure>'
                     for k, p in pngs.items())
    title = html.escape(f"{attrs.get('test_name') or path.stem} — {sm.get('final_state', '?')}")
    page = f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<style>body{{font-family:sans-serif;max-width:1200px;margin:1em auto}}table{{border-collapse:collapse}}
th,td{{border:1px solid #ccc;padding:2px 8px;text-align:left}}th{{background:#f0f0f0;font-weight:normal}}
figure{{display:inline-block;margin:.5em;width:47%}}figure img{{width:100%}}</style></head>
<body><h1>{title}</h1><p>Run file <code>{html.escape(path.name)}</code>; plots in mm, kN, ms, s.</p>
<table>{rows}</table>
{imgs}
</body></html>
"""
    hp = out / f"{name}.html"
    hp.write_text(page)
    (out / f"{name}.json").write_text(json.dumps(dict(facts), indent=1))
    pdfp = None
    if pdf:
        from matplotlib.backends.backend_pdf import PdfPages
        pdfp = out / f"{name}.pdf"
        with PdfPages(pdfp) as pp:
            f2, a2 = plt.subplots(figsize=(8.27, 11.69))
            a2.axis("off")
            a2.text(0, 1, f"{attrs.get('test_name') or path.stem}\n\n" + "\n".join(f"{k}: {v}" for k, v in facts),
                    va="top", family="monospace", fontsize=7, transform=a2.transAxes, wrap=True)
            pp.savefig(f2)
            plt.close(f2)
            for key, p in pngs.items():
                f3, a3 = plt.subplots(figsize=(8.27, 5.5))
                a3.imshow(plt.imread(str(p)))
                a3.axis("off")
                pp.savefig(f3)
                plt.close(f3)
    return {"png": png, "html": hp, "pdf": pdfp, "pngs": pngs, "facts": dict(facts), "indices": idx}
