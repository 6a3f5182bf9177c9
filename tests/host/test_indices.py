"""Indices on synthetic signals with a known delay and amplitude error."""
import numpy as np
import pytest
from conftest import j1_loop

from rths import indices as ix

FS = 1000.0                 # Hz, 1 kHz sampling
DT = 1.0 / FS
TAU = 0.010                 # s, true delay
AMP = 0.95                  # true amplitude ratio
TOL_FEI_AMP = 0.005         # relative, brief: 0.95 +- 0.5 %
TOL_FEI_DELAY = 0.2e-3      # s, brief: 10 ms +- 0.2 ms
TOL_SINE = 1e-4             # relative, sampled-peak error at 1 kHz for a 1 Hz sine ~5e-6
FREQS = (0.5, 1.25, 2.0)    # Hz, integer number of cycles in 20 s: no FFT leakage
AMPS = (1.0, 0.6, 0.3)


def multisine(t):
    return sum(a * np.sin(2 * np.pi * f * t + 0.3 * k) for k, (f, a) in enumerate(zip(FREQS, AMPS)))


@pytest.fixture
def delayed():
    t = np.arange(int(20 * FS)) * DT
    return t, multisine(t), AMP * multisine(t - TAU)


def test_fei_recovers_amplitude_and_delay(delayed):
    _, xt, xm = delayed
    r = ix.frequency_evaluation_index(xt, xm, DT)
    assert abs(r["amplitude"] / AMP - 1) < TOL_FEI_AMP
    assert abs(r["delay"] - TAU) < TOL_FEI_DELAY
    # f_eq is the |X|^2-weighted mean of the tones
    w = np.array(AMPS) ** 2
    assert r["f_eq"] == pytest.approx(np.sum(w * FREQS) / w.sum(), rel=1e-6)


def test_j1_is_10ms_at_1khz(delayed):
    _, xt, xm = delayed
    assert ix.tracking_delay(xt, xm, DT) * 1000 == pytest.approx(10.0, abs=1e-9)
    j = ix.benchmark_indices(xm, xt, DT)
    assert j["J1"] == pytest.approx(10.0, abs=1e-9)
    # J2 is the std ratio of the error: compare with the direct definition
    assert j["J2"] == pytest.approx(100 * np.std(xm - xt) / np.std(xt), rel=1e-12)


@pytest.mark.parametrize("A,phi", [(1.0, 0.1), (0.95, 2 * np.pi * 1.0 * TAU), (1.1, 0.3)])
def test_npe_rms_sine_with_phase_lag(A, phi):
    # x_d = sin(wt), x_m = A sin(wt - phi): error is a sinusoid of amplitude |1 - A e^{-i phi}|
    t = np.arange(int(5 * FS)) * DT          # 5 whole cycles of 1 Hz
    xd = np.sin(2 * np.pi * t)
    xm = A * np.sin(2 * np.pi * t - phi)
    e = np.sqrt(1 + A * A - 2 * A * np.cos(phi))
    assert ix.npe(xd, xm) == pytest.approx(100 * e, rel=TOL_SINE)
    assert ix.rms(xd, xm) == pytest.approx(100 * e, rel=1e-9)     # whole cycles: exact
    assert ix.nrms(xd, xm) == pytest.approx(e, rel=1e-9)
    assert ix.rms_abs(xd, xm) == pytest.approx(100 * e / np.sqrt(2), rel=1e-9)
    e_dm, e_md = ix.peak_errors(xd, xm)
    assert e_dm == pytest.approx(A - 1, abs=1e-4)
    assert e_md == pytest.approx(e, rel=TOL_SINE)


def test_tracking_indicator_negative_for_lag_and_energy_positive():
    X, phi, ncyc, k = 0.02, 0.12, 4, 1.0e6
    t = np.arange(int(ncyc * FS) + 1) * DT
    xc = X * np.sin(2 * np.pi * t)
    xm = X * np.sin(2 * np.pi * t - phi)
    ti = ix.tracking_indicator(xc, xm)
    # per cycle TI = -pi X^2 sin(phi)  (ALGORITHMS.md 4.3)
    assert ti[-1] == pytest.approx(-ncyc * np.pi * X * X * np.sin(phi), rel=1e-4)
    assert ix.tracking_indicator(xm, xc)[-1] == pytest.approx(-ti[-1], rel=1e-12)   # lead: positive
    # spring force on the lagging specimen: injected work k pi X^2 sin(phi) per cycle
    e = ix.energy_error(k * xm, xm, xc, DT)
    assert e[-1] == pytest.approx(ncyc * k * np.pi * X * X * np.sin(phi), rel=1e-3)


def test_j4_to_j9_against_known_errors():
    t = np.arange(int(10 * FS)) * DT
    ref = np.stack([np.sin(2 * np.pi * 0.8 * t), 1.5 * np.sin(2 * np.pi * 0.8 * t), 2 * np.sin(2 * np.pi * 0.8 * t)], 1)
    bump = np.sin(2 * np.pi * 7.0 * t)           # uncorrelated with the 0.8 Hz reference
    xm = ref[:, 0] + 0.02 * bump
    xnum = np.stack([ref[:, 1] + 0.03 * bump, ref[:, 2] - 0.04 * bump], 1)
    j = ix.benchmark_indices(xm, ref[:, 0], DT, x_ref=ref, x_num=xnum)
    assert j["J4"] == pytest.approx(2.0, rel=1e-6)
    assert j["J5"] == pytest.approx(2.0, rel=1e-3)   # sampled peaks
    assert j["J6"] == pytest.approx(100 * 0.03 / 1.5, rel=1e-6)
    assert j["J7"] == pytest.approx(100 * 0.04 / 2.0, rel=1e-6)
    assert j["J8"] == pytest.approx(100 * 0.03 / 1.5, rel=1e-3)
    assert j["J9"] == pytest.approx(100 * 0.04 / 2.0, rel=1e-3)


def test_shape_mismatch_rejected():
    with pytest.raises(ValueError):
        ix.npe(np.ones(3), np.ones(4))


def test_summary_keys(delayed):
    _, xt, xm = delayed
    s = ix.summary(xt, xm, DT, f_m=xm)
    assert s["J1_ms"] == pytest.approx(10.0) and abs(s["FEI_delay_s"] - TAU) < TOL_FEI_DELAY


# ---- J1 by one correlation pass (indices._lag_corr) vs the lag-by-lag loop --------------
@pytest.mark.parametrize("k", [0, 1, 2, 7, 13, 30, 48, 49])
def test_j1_of_a_pure_delay_of_k_samples_is_k_over_fs(k):
    """x_m(i) = x_t(i - k) exactly (broadband signal, no leakage): J1 = k / fs."""
    rng = np.random.default_rng(k)
    n = 3000
    src = np.cumsum(rng.standard_normal(n + k))        # a random walk: broadband, correlated
    xt, xm = src[k:], src[:n]                           # xm(i) = src(i) = xt(i - k)
    assert ix.tracking_delay(xt, xm, DT) == k * DT      # exact: k samples, one sample resolution
    assert j1_loop(xt, xm) == k


def test_j1_equals_the_lag_by_lag_loop():
    """Random signals of many kinds (noise, drift, offsets, sines with any delay, a short
    window, a mean far from zero, a constant): the lag is the loop's, tie rule included."""
    rng = np.random.default_rng(17)
    t = np.arange(4000) * DT
    cases = []
    for s in range(60):
        n = int(rng.integers(60, 4000))
        tau = rng.uniform(0, 0.06)
        f = rng.uniform(0.2, 15)
        xt = np.sin(2 * np.pi * f * t[:n]) + rng.uniform(-5, 5) * (s % 3 == 0)
        xm = rng.uniform(0.5, 1.5) * np.sin(2 * np.pi * f * (t[:n] - tau)) + rng.normal(0, rng.uniform(0, 2), n)
        cases.append((xt, xm))
        cases.append((rng.standard_normal(n), rng.standard_normal(n)))          # nothing to find
    cases.append((np.ones(500), np.ones(500)))                                   # constant: lag 0
    cases.append((np.ones(500), np.sin(np.arange(500.0))))
    x = np.sin(2 * np.pi * 2 * t[:1000])
    cases.append((x + 1e6, x + 1e6))                                             # a large offset
    for xt, xm in cases:
        assert ix.tracking_delay(xt, xm, DT) == j1_loop(xt, xm) * DT
    with pytest.raises(ValueError):
        ix.tracking_delay(np.ones(51), np.ones(51), DT)


def test_tracking_figures_equal_the_separate_indices_bit_for_bit(delayed):
    """indices.tracking_figures (the sweep's one pass) = npe, rms, benchmark_indices."""
    rng = np.random.default_rng(3)
    _, xt, xm = delayed
    for xd, x in [(xt, xm), (xt[:3071], xm[:3071] + rng.normal(0, 0.01, 3071)),
                  (rng.standard_normal(500), rng.standard_normal(500))]:
        t = ix.tracking_figures(xd, x, DT)
        j = ix.benchmark_indices(x, xd, DT)
        assert t == {"npe": ix.npe(xd, x), "rms": ix.rms(xd, x), "J1": j["J1"], "J2": j["J2"], "J3": j["J3"]}


def test_tracking_figures_rows_equal_one_by_one_bit_for_bit():
    """Rows at once (reductions along axis 1, J1 per row) = tracking_figures of each row."""
    rng = np.random.default_rng(5)
    n = 3071
    t = np.arange(n) * DT
    xd = np.stack([np.sin(2 * np.pi * rng.uniform(0.3, 5) * t + rng.uniform(0, 6)) for _ in range(12)])
    xm = np.stack([np.roll(x, k) * rng.uniform(0.8, 1.2) + rng.normal(0, 0.02, n) for k, x in enumerate(xd)])
    xd[3] = np.cumsum(rng.standard_normal(n))          # a random walk
    xm[3] = np.concatenate((np.zeros(7), xd[3][:-7]))  # ... delayed by 7 samples
    rows = ix.tracking_figures_rows(xd, xm, DT)
    assert [ix.tracking_figures(a, b, DT) for a, b in zip(xd, xm)] == rows
    assert rows[3]["J1"] == 1000.0 * (7 * DT)
    with pytest.raises(ValueError):
        ix.tracking_figures_rows(xd, xm[:, :-1], DT)
