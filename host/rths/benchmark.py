"""The RTHS benchmark (Silva, Gomez, Maghareh, Dyke & Spencer 2020) on its own data.

Data: ``../shared/data/rths-benchmark/`` (README.md there; scipy.io.loadmat reads the
MATLAB v5 files): ``Case_1.mat`` (reference structure M, K, C, 3 DOF) and
``ElCentroAccelNoScaling.mat`` (time, ground acceleration in m/s^2, dt = 0.02 s).

Everything here is the benchmark's definition as the data README states it:
- partitioning: experimental DOF 1 (m_e, k_e, c_e = 2 zeta_e sqrt(k_e m_e)); numerical
  M - M_E, K - K_E, C - C_E (entry (1,1) only);
- the control plant (actuator + specimen) G_plant = gain feedback(Gs G0, 1, -1),
  G0 = feedback(Ga Gest, Gcsi, -1) with nominal parameters and the benchmark's normal
  distributions (mean + sigma N(0, 1)) for beta1, beta2, a3, k_e;
- the sample controller: the lead G_T(s) = (50.8316336 s + 8570.39734)/(s + 8570.39734)
  then the PI (Kp = 2, Ki = 95) on (G_T output - measured), both Tustin at dt, each
  between its own A/D and D/A (saturation +-3.8, quantizer 2^-18, on metres);
- 4096 Hz, EQ intensity 0.4, force capacity 8900 N, sensor noise 1.6e-5 m and 2.18 N rms.

Perturbed plants: MATLAB's draws cannot be reproduced, so the 20 perturbed plants are
drawn with numpy: ``numpy.random.default_rng(seed)`` (PCG64), seed ``PLANT_SEED`` = 2020,
for each plant in turn four ``standard_normal()`` draws in the order beta1, beta2, a3,
k_e; a drawn value <= 0 (possible only for a3: 3.3 - 2.5 sigma) is redrawn from the same
generator (a truncated normal, as the emulator's own perturbation does).  Plant 0 is
the nominal plant.
"""
from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path

import numpy as np

FS = 4096.0
DT = 1.0 / FS
EQ_INTENSITY = 0.4
FORCE_CAPACITY = 8900.0          # N
DISP_NOISE = math.sqrt(6.25e-14 * FS)   # m rms (noise power 6.25e-14, Ts = dt)
FORCE_NOISE = math.sqrt(1.16e-3 * FS)   # N rms
ADC_STEP = 2.0 ** -18            # m (quantizer interval, acting on metres)
ADC_SAT = 3.8                    # m (saturation; never reached)
ME, KE, ZETA_E = 29.13, 1190e3, 0.0097
CE = 2.0 * ZETA_E * math.sqrt(KE * ME)
NOMINAL = dict(gain=1.0261, a1b0=2.1283e13, a2=4.2297e6, beta1=425.0, beta2=9.9976e4, a3=3.3)
SIGMA = dict(beta1=3.3, beta2=3.3e3, a3=1.3, k_e=50e3)
GT_NUM = (50.8316336, 8570.39734)     # G_T(s) = (b1 s + b0)/(s + a0)
GT_DEN = (1.0, 8570.39734)
PI_KP, PI_KI = 2.0, 95.0
PLANT_SEED = 2020
N_PERTURBED = 20


class BenchmarkDataError(FileNotFoundError):
    pass


def data_dir(start: Path | None = None) -> Path:
    """The benchmark data folder: $RTHS_BENCHMARK_DIR, else ../shared/data/rths-benchmark
    beside (or above) the repository."""
    env = os.environ.get("RTHS_BENCHMARK_DIR")
    if env:
        return Path(env)
    here = Path(start or __file__).resolve()
    for p in [here, *here.parents]:
        c = p / "shared" / "data" / "rths-benchmark"
        if c.is_dir():
            return c
        c = p.parent / "shared" / "data" / "rths-benchmark"
        if c.is_dir():
            return c
    raise BenchmarkDataError("RTHS benchmark data not found (set RTHS_BENCHMARK_DIR)")


def load_structure(path) -> tuple:
    """(M, K, C) of a benchmark building case (.mat with M, K, C), float arrays, SI."""
    from scipy.io import loadmat
    p = Path(path)
    try:
        d = loadmat(str(p))
    except Exception as e:          # noqa: BLE001 -- any reader failure is a bad file
        raise ValueError(f"{p}: not a readable MATLAB file ({e})") from None
    out = []
    for key in ("M", "K", "C"):
        if key not in d:
            raise ValueError(f"{p}: has no variable {key!r} (needs M, K, C)")
        a = np.asarray(d[key], dtype=float)
        if a.ndim != 2 or a.shape[0] != a.shape[1]:
            raise ValueError(f"{p}: {key} is {a.shape}, expected a square matrix")
        out.append(a)
    if not (out[0].shape == out[1].shape == out[2].shape):
        raise ValueError(f"{p}: M, K, C differ in size")
    return tuple(out)


def load_ground_motion(path=None) -> tuple:
    """(dt, acc) of ElCentroAccelNoScaling.mat: acc in m/s^2 (unscaled), dt = 0.02 s."""
    from scipy.io import loadmat
    p = Path(path) if path else data_dir() / "ElCentroAccelNoScaling.mat"
    d = loadmat(str(p))
    a = np.asarray(d["ElCentroAccel"], dtype=float)
    t, acc = a[0], a[1]
    dt = float(np.mean(np.diff(t)))
    if np.max(np.abs(np.diff(t) - dt)) > 1e-9:
        raise ValueError(f"{p}: non-uniform time axis")
    return dt, acc


def partition(M, K, C, m_e=ME, k_e=KE, c_e=CE, dof=0):
    """Numerical substructure M - M_E, K - K_E, C - C_E (specimen at DOF ``dof``)."""
    Mn, Kn, Cn = M.copy(), K.copy(), C.copy()
    Mn[dof, dof] -= m_e
    Kn[dof, dof] -= k_e
    Cn[dof, dof] -= c_e
    return Mn, Kn, Cn


# ----------------------------------------------------------------------------------------
# The control plant

@dataclasses.dataclass(frozen=True)
class Plant:
    gain: float = NOMINAL["gain"]
    a1b0: float = NOMINAL["a1b0"]
    a2: float = NOMINAL["a2"]
    beta1: float = NOMINAL["beta1"]
    beta2: float = NOMINAL["beta2"]
    a3: float = NOMINAL["a3"]
    m_e: float = ME
    c_e: float = CE
    k_e: float = KE

    def tf(self):
        """(num, den) of x/x_c in s, highest power first (5th order)."""
        p1 = np.array([1.0, self.beta1, self.beta2])
        q = np.polyadd(np.polymul([1.0, self.a3], [self.m_e, self.c_e, self.k_e]), [self.a2, 0.0])
        den = np.polyadd(np.polymul(p1, q), [self.a1b0])
        return np.array([self.gain * self.a1b0]), den

    def freq(self, f_hz):
        s = 2j * np.pi * np.asarray(f_hz, dtype=float)
        q = (s + self.a3) * (self.m_e * s * s + self.c_e * s + self.k_e) + self.a2 * s
        return self.gain * self.a1b0 / ((s * s + self.beta1 * s + self.beta2) * q + self.a1b0)

    def ss(self):
        """Continuous (A, B, Cx, Cf) on the emulator's states [x, v, F, w, w'] (hil/emu/emu.c:
        m_e x'' = F - c_e x' - k_e x, F' = w - a3 F - a2 x', w'' + beta1 w' + beta2 w =
        a1b0 (gain x_c - x)); outputs the displacement x and the load-cell force F."""
        A = np.zeros((5, 5))
        A[0, 1] = 1.0
        A[1, 0], A[1, 1], A[1, 2] = -self.k_e / self.m_e, -self.c_e / self.m_e, 1.0 / self.m_e
        A[2, 3], A[2, 2], A[2, 1] = 1.0, -self.a3, -self.a2
        A[3, 4] = 1.0
        A[4, 0], A[4, 3], A[4, 4] = -self.a1b0, -self.beta2, -self.beta1
        B = np.zeros(5)
        B[4] = self.a1b0 * self.gain
        Cx = np.eye(5)[0]
        Cf = np.eye(5)[2]
        return A, B, Cx, Cf

    def emulator_keys(self) -> dict:
        """The [[emulator.actuator]] (benchmark model) and specimen keys of this plant."""
        return ({"model": "benchmark", "gain": self.gain, "a1b0": self.a1b0, "a2": self.a2,
                 "beta1": self.beta1, "beta2": self.beta2, "a3": self.a3},
                {"model": "msd", "m": f"{self.m_e!r} kg", "c": f"{self.c_e!r} N*s/m",
                 "k": f"{self.k_e!r} N/m"})

    def inverse_taylor(self):
        """(a0, a1, a2) of 1/G(s) = a0 + a1 s + a2 s^2 + ... at s = 0 (what ATS identifies)."""
        num, den = self.tf()
        d = den[::-1] / num[0]       # ascending powers
        return float(d[0]), float(d[1]), float(d[2])


def perturbed_plants(n: int = N_PERTURBED, seed: int = PLANT_SEED) -> list:
    """[nominal, perturbed 1..n] with the documented numpy generator (module docstring)."""
    rng = np.random.default_rng(seed)
    out = [Plant()]

    def draw(mean, sigma):
        for _ in range(64):
            x = mean + sigma * rng.standard_normal()
            if x > 0:
                return float(x)
        raise RuntimeError("no positive draw")
    for _ in range(n):
        out.append(Plant(beta1=draw(NOMINAL["beta1"], SIGMA["beta1"]),
                         beta2=draw(NOMINAL["beta2"], SIGMA["beta2"]),
                         a3=draw(NOMINAL["a3"], SIGMA["a3"]),
                         k_e=draw(KE, SIGMA["k_e"])))
    return out


# ----------------------------------------------------------------------------------------
# The sample controller

def tustin(num, den, dt):
    """Discrete (A, B, C, D) (1 x 1, controllable form) of a proper continuous transfer
    function by Tustin (bilinear) at dt (scipy.signal.cont2discrete 'bilinear')."""
    from scipy.signal import cont2discrete, tf2ss
    A, B, C, D = tf2ss(num, den)
    Ad, Bd, Cd, Dd, _ = cont2discrete((A, B, C, D), dt, method="bilinear")
    return Ad, Bd, Cd, Dd


def sample_controller_stages(dt: float = DT):
    """The benchmark's sample controller as two discrete stages on the bus
    [target, measured, y_GT]: stage 0 G_T(target); stage 1 PI on (y_GT - measured).
    Returns ((A, B, C, D, src), (A, B, C, D, src)) for stability_mdof.Comp('lti')."""
    A0, B0, C0, D0 = tustin(GT_NUM, GT_DEN, dt)
    A1, B1, C1, D1 = tustin([PI_KP, PI_KI], [1.0, 0.0], dt)
    # PI on e = y_GT - x_m: inputs [y_GT, x_m] -> B [1, -1]
    B1e = np.hstack([B1, -B1])
    D1e = np.hstack([D1, -D1])
    return ((A0, B0, C0, D0, (0,)), (A1, B1e, C1, D1e, (2, 1)))


def reference_response(M, K, C, dt_gm, acc, dt=DT, duration=None, scale=EQ_INTENSITY):
    """x_r: the reference structure computed alone (lsim of the whole structure, load
    -M iota ag with the record linearly interpolated to dt).  Returns (t, X) with X of
    shape (steps, n)."""
    from scipy.signal import lsim
    n = M.shape[0]
    t_rec = np.arange(acc.size) * dt_gm
    T = t_rec[-1] if duration is None else duration
    t = np.arange(int(round(T / dt)) + 1) * dt
    ag = scale * np.interp(t, t_rec, acc)
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ C]])
    B = np.vstack([np.zeros((n, 1)), -np.ones((n, 1))])
    _, y, _ = lsim((A, B, np.hstack([np.eye(n), np.zeros((n, n))]), np.zeros((n, 1))), ag, t)
    return t, np.asarray(y).reshape(t.size, n)


# ----------------------------------------------------------------------------------------
# Scenario 5: the partitioned test on the SIL

def _q(x, unit):
    return f"{float(x)!r} {unit}"


def scenario_raw(plant: Plant | None = None, compensator: dict | None = None, ats: dict | None = None,
                 duration: float | None = None, seed: int = 1, limits: dict | None = None,
                 lti: dict | None = None, indicator: dict | None = None, data: Path | None = None) -> dict:
    """The raw test description (TOML as a dict, strict schema-2 values) of the benchmark
    partition with ``plant`` emulated, on the benchmark's own files: ``structure.mat =
    "Case_1.mat"`` partitioned at DOF 1 (m_e, k_e, zeta_e subtracted; the influence
    defaults to M_N^-1 M 1), ``ground_motion.file = "ElCentroAccelNoScaling.mat"`` x EQ
    intensity 0.4.  ``data``: the benchmark folder (written as absolute paths; default
    found by the test description beside ../shared).  Integration: KR-alpha rho_inf = 1
    every tick at 4096 Hz (the benchmark integrates by RK4 at 4096 Hz)."""
    plant = plant or Plant()
    if duration is None:
        dt_gm, acc = load_ground_motion(Path(data) / "ElCentroAccelNoScaling.mat" if data else None)
        duration = (acc.size - 1) * dt_gm
    ea, sp = plant.emulator_keys()
    f_mat = str(Path(data) / "Case_1.mat") if data else "Case_1.mat"
    f_gm = str(Path(data) / "ElCentroAccelNoScaling.mat") if data else "ElCentroAccelNoScaling.mat"
    act = {"between": ["ground", 1], "k_est": _q(KE, "N/m"), "c_est": _q(CE, "N*s/m"),
           "compensator": dict(compensator or {"kind": "none"}),
           "limits": dict(limits or {"stroke": "0.1 m", "velocity": "1 m/s"})}
    if ats is not None:
        act["ats"] = dict(ats)
    if lti is not None:
        act["lti"] = dict(lti)
    raw = {
        "test": {"name": "benchmark-case1", "duration": _q(duration, "s")},
        "rates": {"tick": _q(FS, "Hz")},
        "structure": {"mat": f_mat,
                      "partition": {"dof": 1, "mass": _q(ME, "kg"), "stiffness": _q(KE, "N/m"),
                                    "damping_ratio": ZETA_E}},
        "actuator": [act],
        "ground_motion": {"file": f_gm, "unit": "m/s**2", "scale": EQ_INTENSITY},
        "integrator": {"kind": "kr-alpha", "rho_inf": 1.0},
        "monitor": {"dofs": [1, 2, 3]},
        "emulator": {"seed": int(seed), "actuator": [dict(ea, specimen=sp,
                     sensors={"disp_noise": _q(DISP_NOISE, "m"), "force_noise": _q(FORCE_NOISE, "N"),
                              # the 2^-18 m quantizer: emu.c's step is 2 FS / 2^bits -> 22 bits on
                              # +-8 m (saturation +-8 m instead of +-3.8: never reached either way)
                              "disp_bits": 22, "disp_full_scale": "8 m"})]},
    }
    if indicator is not None:
        raw["safety"] = {"indicator": dict(indicator)}
    return raw


def sample_controller_lti(converters: bool = True) -> dict:
    """The [actuator.lti] table of the benchmark's sample controller (design = lead-pi with
    the released numbers, 18-bit +-3.8 m converters)."""
    t = {"design": "lead-pi",
         "lead": {"b1": GT_NUM[0], "b0": _q(GT_NUM[1], "1/s"), "a0": _q(GT_DEN[1], "1/s")},
         "pi": {"kp": PI_KP, "ki": _q(PI_KI, "1/s")}}
    if converters:
        t["converters"] = {"step": _q(ADC_STEP, "m"), "range": [_q(-ADC_SAT, "m"), _q(ADC_SAT, "m")]}
    return t


def scenario_desc(raw: dict, gm=None):
    """Parse ``raw`` (the ground motion is the .mat record it names; ``gm`` is accepted
    for compatibility and must be that record)."""
    from . import testdesc
    return testdesc.parse(raw, None)


def evaluate(out: dict, x_ref: np.ndarray, dt: float = DT) -> dict:
    """J1..J9 (ALGORITHMS.md 9.1) of a SIL run against the reference response, over the
    RUNNING samples (the run's length when it ended early; inf when it tripped within
    200 ticks), and the peak measured force.
    Row j + 1 measures the command sent at row j (targets u_{j+1} = mon0[j + 1])."""
    from .indices import benchmark_indices
    run = np.asarray(out["state"]) == 3
    n = int(min(run.sum(), x_ref.shape[0]))
    if n < 200:     # tripped at once: no indices (J1's correlation needs 50 lags)
        J = {f"J{k}": math.inf for k in range(1, 10)}
        J.update(peak_force_N=float(np.max(np.abs(out["act0.force"][run]), initial=0.0)), t_end_s=n * dt,
                 final_state=out["final_state"], fault=int(out["fault"][-1]) if len(out["fault"]) else 0)
        return J
    xt = out["mon0"][run][1:n]
    xm = out["act0.disp"][run][1:n]
    xn = np.stack([out["mon1"][run][1:n], out["mon2"][run][1:n]], axis=1)
    J = benchmark_indices(xm, xt, dt, x_ref=x_ref[1:n], x_num=xn)
    J["peak_force_N"] = float(np.max(np.abs(out["act0.force"][run])))
    J["t_end_s"] = float(run.sum()) * dt          # the whole RUNNING time (a trip in a tail too)
    J["final_state"] = out["final_state"]
    J["fault"] = int(out["fault"][-1]) if len(out["fault"]) else 0
    return J
