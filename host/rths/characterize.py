"""Open-loop characterization of an actuator, then tuning of a compensator (`rths characterize`).

1. Drive (compensator off, open loop: the measured force does not enter the
   equations).  Histories (:func:`excitation`):
   - ``sweep``: a linear sine sweep f0 -> f1 (constant amplitude);
   - ``noise``: band-limited white noise (Gaussian, FFT band-pass f0..f1, seeded);
   - ``seed001``: the seed 001 open-loop protocol (3.1.1): the simulated seismic response
     of the first story of the test's own numerical model is the command history (the
     test file's structure and record, run with use_force = false).
   On the emulator this is a lockstep SIL run (rths.sil) of a test description derived
   from the user's: for sweep/noise a 1-DOF "driver" structure (m = 1 kg, critically
   damped at ``F_DRIVER`` = 200 Hz) whose table load k d(t) makes its displacement follow
   d(t); the plant is the file's [emulator.actuator] (or, on a target, the real actuator
   behind rths-target: the same derived test is run by the target client).  The
   estimates use the signals the firmware actually sent and read: command c_j (act0.cmd
   at tick j) and the reading at the end of that tick (act0.disp at tick j + 1).
2. Estimate (:func:`frf`): H1 = S_cy / S_cc (Welch, Hann windows, 50 % overlap,
   scipy.signal.csd/welch), coherence S_cy^2/(S_cc S_yy); the equivalent delay -arg H/w and
   the group delay -d arg H / d w (phase slope, central differences of the unwrapped
   phase); the FEI (ALGORITHMS.md 9.2, rths.indices) amplitude and delay.  The held
   command (ZOH) adds a half tick to every delay; ``zoh_corrected`` removes it (the
   continuous plant's delay is what ALGORITHMS.md 8.1 tabulates).
3. Fit (:func:`fit_tf`): a continuous transfer function b(s)/a(s) of chosen orders by the
   Sanathanan-Koerner iteration (linear least squares on b - H a, reweighted by 1/|a|,
   coherence-weighted, frequencies scaled by w_ref for conditioning), over the band where
   the coherence exceeds ``COH_MIN``; then the poles are reflected into the left half plane.
   The model is a python-control TransferFunction (control.tf).
4. Tune (:func:`tune_grid`): the closed-loop test with the candidate compensator at each
   grid value, NPE/RMS/J2 per value (seed 001 Tables 2-3), the minimum of the chosen index.
"""
from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np

F_DRIVER = 200.0        # Hz: the driver SDOF's natural frequency (critically damped)
COH_MIN = 0.9


# ----------------------------------------------------------------------------------------
# Excitations

def excitation(kind: str, fs: float, duration: float, amplitude: float, f0: float = 0.5,
               f1: float = 30.0, seed: int = 1, taper: float = 0.5) -> np.ndarray:
    """Displacement history (m) sampled at fs: 'sweep' (linear chirp, peak ``amplitude``)
    or 'noise' (band-limited white noise f0..f1, RMS ``amplitude``); cosine tapers of
    ``taper`` s at both ends (starts and ends at rest)."""
    from scipy.signal import chirp
    t = np.arange(int(round(duration * fs))) / fs
    if kind == "sweep":   # logarithmic: equal time per octave (the low frequencies get cycles)
        x = amplitude * chirp(t, f0=f0, t1=t[-1], f1=f1, method="logarithmic", phi=-90)
    elif kind == "noise":
        rng = np.random.default_rng(seed)
        X = np.fft.rfft(rng.standard_normal(t.size))
        f = np.fft.rfftfreq(t.size, 1.0 / fs)
        X[(f < f0) | (f > f1)] = 0.0
        x = np.fft.irfft(X, t.size)
        x *= amplitude / np.std(x)
    else:
        raise ValueError(f"excitation {kind!r}: sweep or noise")
    nt = int(taper * fs)
    if nt > 0:
        w = 0.5 - 0.5 * np.cos(np.pi * np.arange(nt) / nt)
        x[:nt] *= w
        x[-nt:] *= w[::-1]
    return x


TABLE_FS = 1024.0       # Hz: the driver's table load (linearly interpolated by the firmware;
                        # RTHS_MAX_LOAD_SAMPLES = 131072 -> up to 128 s)


def driver_raw(raw: dict, history: np.ndarray, fs: float = TABLE_FS, tick_hz: float | None = None) -> dict:
    """A derived test description: the file's actuator 0 and emulator, a 1-DOF driver
    structure whose displacement follows ``history`` (sampled at ``fs``; table load
    k d), open loop (use_force = false), compensator none, at the file's tick rate."""
    w = 2 * math.pi * F_DRIVER
    m, k = 1.0, w * w
    out = {key: copy.deepcopy(raw[key]) for key in ("emulator", "rates") if key in raw}
    act = copy.deepcopy(raw["actuator"][0] if isinstance(raw["actuator"], list) else raw["actuator"])
    act["between"] = ["ground", 1]
    act["use_force"] = False
    act["compensator"] = {"kind": "none"}
    for key in ("ats", "iff", "mr", "lti", "setup", "plant", "k_est", "c_est"):
        act.pop(key, None)
    if tick_hz is not None:
        out["rates"] = {"tick": f"{tick_hz!r} Hz"}
    out.setdefault("rates", {})
    out["rates"].pop("integration_every", None)
    out["test"] = {"name": "characterize", "duration": f"{(history.size - 1) / fs!r} s"}
    out["structure"] = {"mass": ["1 kg"], "stiffness_matrix": [[f"{k!r} N/m"]],
                        "damping": {"kind": "matrix", "matrix": [[2 * w * m]]}}
    out["actuator"] = [act]
    out["load"] = [{"type": "table", "dof": 1, "amplitude": f"{k!r} N", "dt": f"{1.0 / fs!r} s",
                    "values": [float(x) for x in history]}]
    out["integrator"] = {"kind": "kr-alpha", "rho_inf": 1.0}
    out["monitor"] = {"dofs": [1]}
    return out


def open_loop_raw(raw: dict) -> dict:
    """The seed 001 protocol: the file itself, open loop (use_force = false) with no
    compensation: the command is the numerical model's first-story response."""
    out = copy.deepcopy(raw)
    for a in out["actuator"]:
        a["use_force"] = False
        a["compensator"] = {"kind": "none"}
        a.pop("ats", None)
        a.pop("lti", None)
    return out


def io_pairs(out: dict, act: int = 0):
    """(c, y): the command of tick j and the reading at the end of that tick, over the
    RUNNING samples."""
    run = np.asarray(out["state"]) == 3
    c = np.asarray(out[f"act{act}.cmd"])[run]
    y = np.asarray(out[f"act{act}.disp"])[run]
    return c[:-1], y[1:]


# ----------------------------------------------------------------------------------------
# Estimation

@dataclasses.dataclass
class FRF:
    f: np.ndarray           # Hz
    H: np.ndarray           # complex, y/c
    coh: np.ndarray
    fs: float

    def at(self, f_hz):
        """H interpolated (real, imag) at f_hz."""
        f_hz = np.asarray(f_hz, float)
        return np.interp(f_hz, self.f, self.H.real) + 1j * np.interp(f_hz, self.f, self.H.imag)

    def equivalent_delay(self, f_hz, zoh_corrected: bool = True):
        """-arg H / w (s) at f_hz; zoh_corrected removes the held command's half tick."""
        f_hz = np.asarray(f_hz, float)
        ph = np.interp(f_hz, self.f, np.unwrap(np.angle(self.H)))
        tau = -ph / (2 * np.pi * f_hz)
        return tau + (0.5 / self.fs if zoh_corrected else 0.0)

    def group_delay(self, f_hz, zoh_corrected: bool = True):
        """-d arg H / d w (s): the phase slope, central differences of the unwrapped phase."""
        ph = np.unwrap(np.angle(self.H))
        gd = -np.gradient(ph, 2 * np.pi * self.f)
        return np.interp(np.asarray(f_hz, float), self.f, gd) + (0.5 / self.fs if zoh_corrected else 0.0)


def frf(c, y, fs: float, nperseg: int | None = None, method: str = "h1") -> FRF:
    """Frequency response y/c and coherence (module docstring).  method 'h1': Welch H1
    (random excitation), nperseg default 4 s of samples (0.25 Hz resolution); 'fft': the
    ratio of the whole records' spectra, smoothed over +-0.1 Hz (transient excitation that
    starts and ends at rest, e.g. the tapered sweep: no leakage), on the same 4 s grid.
    The coherence is Welch's in both cases."""
    from scipy.signal import csd, welch
    nperseg = int(nperseg or 4 * fs)
    c = np.asarray(c, float) - np.mean(c)
    y = np.asarray(y, float) - np.mean(y)
    f, Scc = welch(c, fs, window="hann", nperseg=nperseg)
    _, Syy = welch(y, fs, window="hann", nperseg=nperseg)
    _, Scy = csd(c, y, fs, window="hann", nperseg=nperseg)
    with np.errstate(divide="ignore", invalid="ignore"):
        H = Scy / Scc
        coh = np.abs(Scy) ** 2 / (Scc * Syy)
    if method == "fft":
        C, Y = np.fft.rfft(c), np.fft.rfft(y)
        ff = np.fft.rfftfreq(c.size, 1.0 / fs)
        df = ff[1]
        k = max(1, int(round(0.1 / df)))
        ker = np.ones(2 * k + 1)
        num = np.convolve(Y * np.conj(C), ker, "same")
        den = np.convolve(np.abs(C) ** 2, ker, "same")
        Hf = num / np.where(den > 0, den, np.inf)
        H = np.interp(f, ff, Hf.real) + 1j * np.interp(f, ff, Hf.imag)
    elif method != "h1":
        raise ValueError(f"frf method {method!r}: h1 or fft")
    ok = f > 0
    return FRF(f[ok], H[ok], np.nan_to_num(coh[ok]), fs)


def fit_tf(F: FRF, nb: int = 0, na: int = 3, fmin: float = 0.5, fmax: float = 30.0,
           iters: int = 20, coh_min: float = COH_MIN):
    """Continuous b(s)/a(s) (deg b = nb, deg a = na, a monic) fitted to the FRF by the
    Sanathanan-Koerner iteration (module docstring).  Returns a control.TransferFunction."""
    import control
    sel = (F.f >= fmin) & (F.f <= fmax) & (F.coh >= coh_min)
    if sel.sum() < nb + na + 2:
        raise ValueError(f"too few coherent frequency points in [{fmin:g}, {fmax:g}] Hz for the fit")
    w = 2 * np.pi * F.f[sel]
    H = F.H[sel]
    wr = w.max()
    s = 1j * w / wr
    q = F.coh[sel]
    den_w = np.ones_like(w)
    Vb = np.stack([s ** k for k in range(nb + 1)], axis=1)
    Va = np.stack([s ** k for k in range(na)], axis=1)
    for _ in range(iters):
        # b(s) - H (a_low(s)) = H s^na, weights q / |a_prev|
        wt = np.sqrt(q) / den_w
        Amat = np.hstack([Vb, -H[:, None] * Va]) * wt[:, None]
        rhs = H * s ** na * wt
        Ar = np.vstack([Amat.real, Amat.imag])
        br = np.concatenate([rhs.real, rhs.imag])
        x, *_ = np.linalg.lstsq(Ar, br, rcond=None)
        b = x[:nb + 1]
        a = np.concatenate([x[nb + 1:], [1.0]])
        den_w = np.abs(np.polyval(a[::-1], s))
    # stable poles: reflect right-half-plane roots
    r = np.roots(a[::-1])
    r = np.where(r.real > 0, -r.real + 1j * r.imag, r)
    a_st = np.real(np.poly(r))            # descending, monic (scaled s)
    # scaled s' = s / wr: b(s')/a(s') -> rescale to physical s
    num = np.array([b[k] / wr ** k for k in range(nb + 1)])[::-1]
    den = np.array([a_st[::-1][k] / wr ** k for k in range(na + 1)])[::-1]
    # refit the gain after the reflection (least squares on the band)
    G = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    g = float(np.real(np.vdot(G, H) / np.vdot(G, G)))
    num = num * g
    lead = den[0]
    return control.tf(num / lead, den / lead)


def tf_freq(G, f_hz):
    """Complex response of a SISO python-control system at f_hz (Hz), vectorized."""
    import control
    f = np.atleast_1d(np.asarray(f_hz, float))
    s = 2j * np.pi * f
    if hasattr(G, "num") and hasattr(G, "den"):
        num = np.atleast_1d(np.squeeze(G.num[0][0]))
        den = np.atleast_1d(np.squeeze(G.den[0][0]))
        r = np.polyval(num, s) / np.polyval(den, s)
    else:
        A, B, C, D = (np.asarray(x) for x in (G.A, G.B, G.C, G.D))
        I = np.eye(A.shape[0])
        r = np.array([(C @ np.linalg.solve(si * I - A, B) + D)[0, 0] for si in s])
    return r if np.ndim(f_hz) else complex(r[0])


def inverse_taylor(G):
    """(a0, a1, a2) of 1/G(s) at s = 0: the ATS initial values of the fitted model."""
    num = np.atleast_1d(np.squeeze(G.num[0][0]))
    den = np.atleast_1d(np.squeeze(G.den[0][0]))
    # 1/G = den/num; expand den(s)/num(s) in ascending powers
    d = den[::-1]
    nm = num[::-1]
    c = np.zeros(3)
    for k in range(3):
        acc = d[k] if k < d.size else 0.0
        for j in range(1, k + 1):
            acc -= (nm[j] if j < nm.size else 0.0) * c[k - j]
        c[k] = acc / nm[0]
    return tuple(float(x) for x in c)


def first_mode_hz(desc) -> float:
    """First natural frequency (Hz) of the test's structure on K_IP = K + k_est w w^T:
    where the response (and so the delay that matters) is."""
    from scipy.linalg import eigh
    n = desc.n
    K = np.array(desc.K, float)
    for a in desc.actuators:
        w = np.zeros(n)
        w[a["dof_j"]] = 1.0
        if a["dof_i"] >= 0:
            w[a["dof_i"]] = -1.0
        K += a["k_est"] * np.outer(w, w)
    for e in desc.elements:
        w = np.zeros(n)
        w[e["dof_j"]] = 1.0
        if e["dof_i"] >= 0:
            w[e["dof_i"]] = -1.0
        K += e["params"][0] * np.outer(w, w) if e["type"] == "linear" else 0.0
    w2 = eigh(K, np.asarray(desc.M, float), eigvals_only=True)
    return float(np.sqrt(max(w2[0], 0.0)) / (2 * np.pi))


def summary(F: FRF, c, y, freqs=(1.0, 5.0, 10.0, 20.0)) -> dict:
    from .indices import frequency_evaluation_index
    fei = frequency_evaluation_index(c, y, 1.0 / F.fs)
    return {"f_hz": list(freqs), "magnitude": [float(abs(F.at(f))) for f in freqs],
            "equivalent_delay_s": [float(x) for x in F.equivalent_delay(freqs)],
            "group_delay_s": [float(x) for x in F.group_delay(freqs)],
            "coherence": [float(np.interp(f, F.f, F.coh)) for f in freqs],
            "fei_amplitude": fei["amplitude"], "fei_delay_s": fei["delay"] + 0.5 / F.fs,
            "fei_f_eq_hz": fei["f_eq"]}


# ----------------------------------------------------------------------------------------
# Running: SIL (emulated) or a target

def run_sil(raw: dict, source=None, ground=None):
    """Parse a raw test description and run it on the SIL; ``ground`` replaces the
    parsed ground motion (a dict as testdesc builds it)."""
    from . import sil, testdesc
    desc = testdesc.parse(raw, source)
    if ground is not None:
        desc.ground = ground
    return sil.run_test(desc), desc


def tune_grid(raw: dict, make_comp, values, index: str = "J2", source=None, ground=None,
              runner=None) -> dict:
    """Closed-loop runs of ``raw`` with ``make_comp(value)`` -> (compensator table, ats
    table or None) for every grid value; returns {'values', 'NPE', 'RMS', 'J2',
    'final_state', 'best', 'best_index'} (seed 001 Tables 2-3: the least error)."""
    from .indices import benchmark_indices, npe, rms
    runner = runner or run_sil
    res = {"values": [], "NPE": [], "RMS": [], "J2": [], "final_state": []}
    for v in values:
        r = copy.deepcopy(raw)
        comp, ats = make_comp(v)
        r["actuator"][0]["compensator"] = comp
        r["actuator"][0].pop("ats", None)
        r["actuator"][0].pop("lti", None)
        if ats is not None:
            r["actuator"][0]["ats"] = ats
        out, _ = runner(r, source, ground)
        run = np.asarray(out["state"]) == 3
        xt = np.asarray(out["act0.target"])[run][:-1]
        xm = np.asarray(out["act0.disp"])[run][1:]
        ok = out["final_state"] == "DONE"
        res["values"].append(v)
        res["final_state"].append(out["final_state"])
        res["NPE"].append(npe(xt, xm) if ok else math.inf)
        res["RMS"].append(rms(xt, xm) if ok else math.inf)
        res["J2"].append(benchmark_indices(xm, xt, 1.0 / out["rate_hz"])["J2"] if ok else math.inf)
    i = int(np.argmin(res[index]))
    res["best"], res["best_index"], res["index"] = res["values"][i], i, index
    return res


def toml_fragment(kind: str, value, extra: dict | None = None, note: str = "", fit=None,
                  ats_initial=None) -> str:
    """The [[actuator]] tables for the tuned value (like damper-id --toml): the
    compensator, for ATS its initial a0 / a2 from the fit (``ats_initial`` = (a0, a1, a2)),
    and the characterized model as [actuator.plant] (``fit``: (num, den)), which
    `rths check` uses when there is no [emulator]."""
    lines = [f"# rths characterize: {note}".rstrip()] if note else []
    lines.append("[actuator.compensator]")
    if kind in ("ff", "mff", "states"):
        lines += [f'kind = "{kind}"', f'delay = "{1000 * value:.4f} ms"']
    elif kind == "ats":
        lines += ['kind = "ats"', "[actuator.ats]", f'expected_delay = "{1000 * value:.4f} ms"']
        if ats_initial is not None:
            lines += [f"a0_initial = {float(ats_initial[0])!r}", f"a2_initial = {float(ats_initial[2])!r}   # s^2"]
    else:
        raise ValueError(kind)
    if fit is not None:
        num, den = fit
        lines += ["[actuator.plant]                 # x/x_c = num(s)/den(s), SI, descending powers",
                  "num = [" + ", ".join(repr(float(x)) for x in num) + "]",
                  "den = [" + ", ".join(repr(float(x)) for x in den) + "]"]
    for k, v in (extra or {}).items():
        lines.append(f"# {k} = {v}")
    return "\n".join(lines) + "\n"


def plot(F: FRF, G, tuning: dict | None, path, title: str = "characterize"):
    """FRF magnitude and phase with the fit, coherence, and the tuning table (PNG)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(4 if tuning else 3, 1, figsize=(8, 11 if tuning else 9))
    sel = F.f <= 50
    ax[0].semilogx(F.f[sel], np.abs(F.H[sel]), label="H1")
    ax[1].semilogx(F.f[sel], np.degrees(np.unwrap(np.angle(F.H[sel]))), label="H1")
    if G is not None:
        Gf = tf_freq(G, F.f[sel])
        ax[0].semilogx(F.f[sel], np.abs(Gf), "--", label="fit")
        ax[1].semilogx(F.f[sel], np.degrees(np.unwrap(np.angle(Gf))), "--", label="fit")
    ax[0].set_ylabel("|H|")
    ax[1].set_ylabel("phase (deg)")
    ax[2].semilogx(F.f[sel], F.coh[sel])
    ax[2].set_ylabel("coherence")
    ax[2].set_xlabel("f (Hz)")
    for a in ax[:3]:
        a.grid(True, which="both", alpha=0.3)
    ax[0].legend()
    ax[0].set_title(title)
    if tuning:
        a = ax[3]
        a.axis("off")
        rows = [[f"{v * 1e3:.2f}" if isinstance(v, float) else str(v), f"{n:.3f}", f"{r:.3f}", f"{j:.3f}", s]
                for v, n, r, j, s in zip(tuning["values"], tuning["NPE"], tuning["RMS"], tuning["J2"],
                                         tuning["final_state"])]
        tb = a.table(cellText=rows, colLabels=["value (ms)", "NPE %", "RMS %", "J2 %", "end"], loc="center")
        tb.auto_set_font_size(False)
        tb.set_fontsize(7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
