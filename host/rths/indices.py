"""Tracking and performance indices of an RTHS run.

All functions take numpy arrays sampled at a constant step ``dt`` (s).  Naming:
``x_d`` / ``x_t`` / ``x_c`` desired (target, command) displacement, ``x_m`` measured.

Sources: seed 001 eqs. 14-15 (NPE, RMS), seed 002 eq. 8 (un-normalised RMS),
ALGORITHMS.md 9.1 (benchmark J1-J9), 9.2 (tracking indicator, NRMS, frequency evaluation
index, peak errors), 9.3 (energy error).
"""
from __future__ import annotations

import numpy as np


def _pair(a, b):
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.shape != b.shape:
        raise ValueError(f"signals differ in shape: {a.shape} vs {b.shape}")
    if a.size == 0:
        raise ValueError("empty signal")
    return a, b


def npe(x_d, x_m) -> float:
    """Normalized peak error, % (seed 001 eq. 14): 100 max|x_d - x_m| / max|x_d|."""
    x_d, x_m = _pair(x_d, x_m)
    return 100.0 * float(np.max(np.abs(x_d - x_m)) / np.max(np.abs(x_d)))


def rms(x_d, x_m) -> float:
    """Normalized RMS tracking error, % (seed 001 eq. 15):
    100 sqrt(mean((x_d - x_m)^2) / mean(x_d^2)).  Equals 100 x HSCAM NRMS (9.2)."""
    x_d, x_m = _pair(x_d, x_m)
    return 100.0 * float(np.sqrt(np.mean((x_d - x_m) ** 2) / np.mean(x_d ** 2)))


def nrms(x_c, x_m) -> float:
    """HSCAM NRMS (ALGORITHMS.md 9.2), a fraction: sqrt(sum (x_m - x_c)^2 / sum x_c^2)."""
    return rms(x_c, x_m) / 100.0


def rms_abs(x_c, x_m) -> float:
    """Seed 002 eq. 8: 100 sqrt(mean((x_m - x_c)^2)), in 100 x the signal's unit (not normalized)."""
    x_c, x_m = _pair(x_c, x_m)
    return 100.0 * float(np.sqrt(np.mean((x_m - x_c) ** 2)))


def peak_errors(x_c, x_m):
    """(e_DM, e_MD) of HSCAM: difference of the peaks max|x_m| - max|x_c|, and the
    maximum of the difference max|x_m - x_c| (signal units)."""
    x_c, x_m = _pair(x_c, x_m)
    return float(np.max(np.abs(x_m)) - np.max(np.abs(x_c))), float(np.max(np.abs(x_m - x_c)))


def tracking_delay(x_t, x_m, dt: float, max_lag: int = 49) -> float:
    """Benchmark J1 (ALGORITHMS.md 9.1): the lag in [0, max_lag] samples maximising
    corr(x_m(k + lag), x_t(k)), returned in s (J1 in ms is 1000 x this; resolution one
    sample).  The result is that of the lag-by-lag loop over `_corr_at` (the reference,
    two passes per lag), the first lag winning a tie."""
    x_t, x_m = _pair(x_t, x_m)
    return _best_lag(x_t, x_m, max_lag) * dt


# |r_fast - r_exact| of _lag_corr is a few n eps (centred signals, Cauchy-Schwarz bounds
# every partial sum by the denominator); lags within this margin of the best are decided
# by the two-pass reference.
def _lag_margin(n: int) -> float:
    return max(1e-9, 1e-14 * n)


def _lag_corr(x_t, x_m, L: int):
    """corr(x_m(k + lag), x_t(k)) of every lag 0..L at once: the signals less their means,
    the lagged products from one correlation of x_m zero-padded by L samples with x_t
    (np.correlate 'valid': output lag sums exactly the n - lag overlapping products), the
    windows' sums and sums of squares from the totals less the few samples outside."""
    n = x_t.size
    xm = x_m - x_m.mean()
    xt = x_t - x_t.mean()
    xp = np.concatenate((xm, np.zeros(L)))
    sab = np.correlate(xp, xt, "valid")                               # sum xp[k + lag] xt[k], k < n
    zero = np.zeros(1)
    head = np.concatenate((zero, np.cumsum(xm[:L])))                  # sum xm[:lag]
    head2 = np.concatenate((zero, np.cumsum(xm[:L] * xm[:L])))
    tl = xt[n - L:][::-1] if L else xt[:0]
    tail = np.concatenate((zero, np.cumsum(tl)))                      # sum xt[n - lag:]
    tail2 = np.concatenate((zero, np.cumsum(tl * tl)))
    sa, saa = xm.sum() - head, np.dot(xm, xm) - head2                 # a = xm[lag:]
    sb, sbb = xt.sum() - tail, np.dot(xt, xt) - tail2                 # b = xt[:n - lag]
    m = n - np.arange(L + 1, dtype=float)
    va, vb = saa - sa * sa / m, sbb - sb * sb / m
    den = np.sqrt(np.maximum(va * vb, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0, (sab - sa * sb / m) / den, -np.inf)


def _best_lag(x_t, x_m, max_lag: int) -> int:
    n = x_t.size
    if n <= max_lag + 2:
        raise ValueError("signal shorter than the lag window")
    return _pick_lag(_lag_corr(x_t, x_m, max_lag), x_t, x_m, n)


def _pick_lag(r, x_t, x_m, n: int) -> int:
    """The lag of the largest correlation r (fast, all lags): alone within _lag_margin of
    the best it wins; else the two-pass reference decides among the close ones, the first
    largest winning (the loop's tie rule)."""
    top = r.max()
    if not np.isfinite(top):                 # constant signals: the loop keeps lag 0
        cand = [lag for lag in range(r.size) if np.isfinite(r[lag])] or [0]
    else:
        cand = np.flatnonzero(r >= top - _lag_margin(n)).tolist()
    if len(cand) == 1:
        return cand[0]
    best, best_lag = -np.inf, 0
    for lag in cand:
        rr = _corr_at(x_t, x_m, lag)
        if rr > best:
            best, best_lag = rr, lag
    return best_lag


def _corr_at(x_t, x_m, lag: int) -> float:
    """Correlation of x_m(k + lag) with x_t(k), two passes (the reference of J1)."""
    n = x_t.size
    a = x_m[lag:]
    b = x_t[:n - lag]
    a = a - a.mean()
    b = b - b.mean()
    den = np.sqrt(np.dot(a, a) * np.dot(b, b))
    return np.dot(a, b) / den if den > 0 else -np.inf


def _nstd_pct(x, ref):
    x, ref = _pair(x, ref)
    return 100.0 * float(np.std(x - ref) / np.std(ref))


def _npk_pct(x, ref):
    x, ref = _pair(x, ref)
    return 100.0 * float(np.max(np.abs(x - ref)) / np.max(np.abs(ref)))


def benchmark_indices(x_m, x_t, dt: float, x_ref=None, x_num=None, max_lag: int = 49) -> dict:
    """Benchmark J1-J9 (ALGORITHMS.md 9.1; Silva et al. 2020 F4_evaluation.m).

    x_m: measured first-floor displacement; x_t: target (numerical substructure);
    x_ref: reference-structure floor displacements, shape (n,) or (n, 3) (floors 1..3);
    x_num: numerical-substructure displacements of floors 2 and 3, shape (n, 2).
    Returns J1 in ms, J2-J9 in %; indices whose inputs are missing are omitted.
    """
    out = {"J1": 1000.0 * tracking_delay(x_t, x_m, dt, max_lag),
           "J2": _nstd_pct(x_m, x_t), "J3": _npk_pct(x_m, x_t)}
    if x_ref is not None:
        r = np.asarray(x_ref, dtype=float)
        r = r.reshape(r.shape[0], -1)
        out["J4"] = _nstd_pct(x_m, r[:, 0])
        out["J5"] = _npk_pct(x_m, r[:, 0])
        if x_num is not None and r.shape[1] >= 3:
            xn = np.asarray(x_num, dtype=float).reshape(r.shape[0], -1)
            out["J6"] = _nstd_pct(xn[:, 0], r[:, 1])
            out["J7"] = _nstd_pct(xn[:, 1], r[:, 2])
            out["J8"] = _npk_pct(xn[:, 0], r[:, 1])
            out["J9"] = _npk_pct(xn[:, 1], r[:, 2])
    return out


def tracking_figures(x_d, x_m, dt: float, max_lag: int = 49) -> dict:
    """NPE and RMS (seed 001 eqs. 14-15) and benchmark J1-J3 (9.1) of one channel from one
    pass over its arrays (the sweep's key figures): equal bit for bit to npe(x_d, x_m),
    rms(x_d, x_m) and benchmark_indices(x_m, x_d, dt) (J3 is NPE: |x_m - x_d| = |x_d - x_m|;
    J2's std of x_m - x_d is that of x_d - x_m, negated exactly)."""
    x_d, x_m = _pair(x_d, x_m)
    e = x_d - x_m
    pk = np.max(np.abs(x_d))
    npe_ = 100.0 * float(np.max(np.abs(e)) / pk)
    return {"npe": npe_, "rms": 100.0 * float(np.sqrt(np.mean(e ** 2) / np.mean(x_d ** 2))),
            "J1": 1000.0 * (_best_lag(x_d, x_m, max_lag) * dt),
            "J2": 100.0 * float(np.std(e) / np.std(x_d)), "J3": npe_}


def tracking_figures_rows(x_d, x_m, dt: float, max_lag: int = 49) -> list:
    """tracking_figures of several channels at once: x_d, x_m of shape (k, n), one pair of
    signals per row; every reduction runs along the rows (numpy's per-row pairwise sums:
    the same values as tracking_figures of each row, bit for bit), J1 of each row as
    _best_lag decides it (one correlation per row, the rest for all rows at once)."""
    x_d = np.asarray(x_d, dtype=float)
    x_m = np.asarray(x_m, dtype=float)
    if x_d.ndim != 2 or x_d.shape != x_m.shape:
        raise ValueError(f"signals differ in shape or are not rows: {x_d.shape} vs {x_m.shape}")
    k, n = x_d.shape
    if n <= max_lag + 2:
        raise ValueError("signal shorter than the lag window")
    e = x_d - x_m
    pk = np.max(np.abs(x_d), axis=1)
    npe_ = 100.0 * (np.max(np.abs(e), axis=1) / pk)
    rms_ = 100.0 * np.sqrt(np.mean(e ** 2, axis=1) / np.mean(x_d ** 2, axis=1))
    j2 = 100.0 * (np.std(e, axis=1) / np.std(x_d, axis=1))
    r = _lag_corr_rows(x_d, x_m, max_lag)
    out = []
    for i in range(k):
        lag = _pick_lag(r[i], x_d[i], x_m[i], n)
        out.append({"npe": float(npe_[i]), "rms": float(rms_[i]), "J1": 1000.0 * (lag * dt),
                    "J2": float(j2[i]), "J3": float(npe_[i])})
    return out


def _lag_corr_rows(x_t, x_m, L: int):
    """_lag_corr of every row of x_t, x_m (k, n): shape (k, L + 1)."""
    k, n = x_t.shape
    xm = x_m - x_m.mean(axis=1, keepdims=True)
    xt = x_t - x_t.mean(axis=1, keepdims=True)
    xp = np.concatenate((xm, np.zeros((k, L))), axis=1)
    sab = np.stack([np.correlate(xp[i], xt[i], "valid") for i in range(k)])
    zero = np.zeros((k, 1))
    hm = xm[:, :L]
    tl = xt[:, n - L:][:, ::-1]
    c = np.cumsum(np.stack((hm, hm * hm, tl, tl * tl)), axis=2)       # (4, k, L)
    sa = xm.sum(axis=1, keepdims=True) - np.concatenate((zero, c[0]), axis=1)
    saa = np.einsum("ij,ij->i", xm, xm)[:, None] - np.concatenate((zero, c[1]), axis=1)
    sb = xt.sum(axis=1, keepdims=True) - np.concatenate((zero, c[2]), axis=1)
    sbb = np.einsum("ij,ij->i", xt, xt)[:, None] - np.concatenate((zero, c[3]), axis=1)
    m = n - np.arange(L + 1, dtype=float)
    va, vb = saa - sa * sa / m, sbb - sb * sb / m
    den = np.sqrt(np.maximum(va * vb, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0, (sab - sa * sb / m) / den, -np.inf)


def tracking_indicator(x_c, x_m) -> np.ndarray:
    """Mercan-Ricles tracking indicator TI(i) = (A(i) - TA(i))/2 (ALGORITHMS.md 9.2),
    with A += (x_m(i+1)+x_m(i))/2 (x_c(i+1)-x_c(i)) and TA += (x_c(i+1)+x_c(i))/2 (x_m(i+1)-x_m(i)).
    Units: displacement^2.  Negative when x_m lags x_c (per cycle -pi X^2 sin(phi))."""
    x_c, x_m = _pair(x_c, x_m)
    dA = 0.5 * (x_m[1:] + x_m[:-1]) * np.diff(x_c)
    dTA = 0.5 * (x_c[1:] + x_c[:-1]) * np.diff(x_m)
    return np.concatenate([[0.0], 0.5 * np.cumsum(dA - dTA)])


def frequency_evaluation_index(x_c, x_m, dt: float, l: float = 2.0, fmin: float = 0.0,
                               fmax: float | None = None, rel_floor: float = 1e-3) -> dict:
    """Frequency evaluation index (ALGORITHMS.md 9.2, HSCAM).

    FEI = sum_j [X_m(f_j)/X_c(f_j)] |X_c(f_j)|^l / sum_j |X_c(f_j)|^l over the FFT bins in
    [fmin, fmax] (fmax defaults to Nyquist) whose |X_c| exceeds rel_floor x its maximum
    (bins without command content only add noise).  Returns a dict with 'fei' (complex),
    'amplitude' = |FEI|, 'phase' = arg FEI (rad), 'f_eq' = sum |X_c|^l f / sum |X_c|^l (Hz),
    'delay' = -phase / (2 pi f_eq) (s, positive when x_m lags).
    """
    x_c, x_m = _pair(x_c, x_m)
    Xc = np.fft.rfft(x_c - x_c.mean())
    Xm = np.fft.rfft(x_m - x_m.mean())
    f = np.fft.rfftfreq(x_c.size, dt)
    fmax = f[-1] if fmax is None else fmax
    mag = np.abs(Xc)
    sel = (f > 0) & (f >= fmin) & (f <= fmax) & (mag > rel_floor * mag.max())
    if not np.any(sel):
        raise ValueError("no frequency bins with command content in the band")
    w = mag[sel] ** l
    fei = np.sum(Xm[sel] / Xc[sel] * w) / np.sum(w)
    f_eq = float(np.sum(w * f[sel]) / np.sum(w))
    phase = float(np.angle(fei))
    return {"fei": complex(fei), "amplitude": float(abs(fei)), "phase": phase,
            "f_eq": f_eq, "delay": -phase / (2 * np.pi * f_eq)}


def energy_error(f_m, x_m, x_t, dt: float) -> np.ndarray:
    """Work introduced by the tracking error (ALGORITHMS.md 9.3, a suggestion):
    E(t) = int f_m (dx_m/dt - dx_t/dt) dt, cumulative (trapezoidal), in force x displacement.
    Velocities by central differences.  Positive (energy injected) for a lagging
    actuator pushing on a spring: destabilizing."""
    f_m = np.asarray(f_m, dtype=float)
    x_m, x_t = _pair(x_m, x_t)
    if f_m.shape != x_m.shape:
        raise ValueError("force and displacement differ in shape")
    dv = np.gradient(x_m, dt) - np.gradient(x_t, dt)
    p = f_m * dv
    return np.concatenate([[0.0], np.cumsum(0.5 * (p[1:] + p[:-1]) * dt)])


def summary(x_d, x_m, dt: float, f_m=None) -> dict:
    """A dict of the key indices of one channel: NPE %, RMS %, J1 ms, FEI amplitude and
    delay (s), final TI, and (with force) the final energy error."""
    fe = frequency_evaluation_index(x_d, x_m, dt)
    out = {"NPE_pct": npe(x_d, x_m), "RMS_pct": rms(x_d, x_m),
           "J1_ms": 1000.0 * tracking_delay(x_d, x_m, dt),
           "FEI_amplitude": fe["amplitude"], "FEI_delay_s": fe["delay"],
           "TI_final": float(tracking_indicator(x_d, x_m)[-1])}
    if f_m is not None:
        out["energy_error_final"] = float(energy_error(f_m, x_m, x_d, dt)[-1])
    return out
