"""Robust outer-loop actuator control (RIAC-style): H-infinity feedback + model-based feedforward.

Design (host side, python-control 0.10 + slycot: control.mixsyn -> SLICOT SB10AD):

    u = F(s) r + K(s) (r - y)          r: target, y: measured actuator displacement

* nominal plant G0: the characterized model (rths.characterize.fit_tf) or the benchmark's
  closed form (rths.benchmark.Plant.tf);
* uncertainty: multiplicative, |G_i(jw)/G0(jw) - 1| over the identified / drawn plants,
  covered by a first-order weight W3(s) = k_T (s/w_T + 1)/(s/(w_T r_T) + 1) (fitted with a
  safety factor on the envelope: :func:`uncertainty_weight`);
* mixed sensitivity min || [W1 S; rho_u K S; W3 T] ||_inf, W1(s) = (s/M1 + w1)/(s + w1 A1)
  (low-frequency tracking performance, |S| <= A1 below w1, high-frequency bound M1);
  robust stability holds when || W3 T ||_inf < 1 (small-gain theorem).  The control
  weight rho_u (needed: G0 is strictly proper) also bounds the feedback's high-frequency
  gain, |K S| <= gamma / rho_u, i.e. how much measurement noise reaches the command:
  on the benchmark (16 um rms on the measured displacement) rho_u = 0.01 gives K(inf) = 59
  and a command that changes by 5 m/s rms from tick to tick (the SIL trips on the
  command velocity); the default rho_u = 0.5 gives K(inf) = 1.95 (the benchmark's PI: 2)
  at the same tracking (J2 3.1 % nominal in the SIL, docs/scenarios.md);
* feedforward F = the inverse of G0 at low frequency (Taylor of 1/G0 at 0 to second order,
  what ATS identifies), made proper by a second-order low-pass at f_ff whose own lag is
  pre-compensated in the numerator, so that y ~ r even where the feedback has little gain;
* discretized by Tustin at the tick, as two stages of the firmware's LTI block on the bus
  [target, measured]: stage 0 = F(target), stage 1 = K (target - measured) + stage 0;
  :func:`toml_fragment` writes them as the [actuator.lti] tables of a test file
  (compensator kind "lti"), each stage between the benchmark's 18-bit converters.

Checks: :func:`robust_stability` (||W3 T||_inf on a frequency grid) and the discrete
closed-loop eigenvalues of the whole RTHS loop on every plant (rths.stability_mdof).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np


@dataclasses.dataclass
class RobustDesign:
    K: object            # control.StateSpace, continuous feedback (e = r - y -> u)
    F: object            # control.TransferFunction, continuous feedforward (r -> u)
    W1: object
    W3: object
    gamma: float
    stages: tuple        # discrete LTI stages ((A, B, C, D, src), ...) at dt
    dt: float


def uncertainty_weight(G0, plants, f_hz, margin: float = 1.5):
    """First-order multiplicative weight W3(s) = k (s/w_T + 1)/(s k/(w_T h) + 1) (DC level
    k, high-frequency level h) covering ``margin`` x the relative deviations
    |G_i/G0 - 1| of the plants on the grid f_hz (Hz): k = the envelope's first value,
    h = max(2, 1.2 x its maximum), w_T the largest corner that still covers it.
    ``plants``: callables f_hz -> complex response, or control systems.
    Returns (W3, envelope)."""
    import control
    from .characterize import tf_freq
    f_hz = np.asarray(f_hz, float)
    g0 = tf_freq(G0, f_hz)
    env = np.zeros(f_hz.size)
    for G in plants:
        gi = G(f_hz) if (callable(G) and not hasattr(G, "num")) else tf_freq(G, f_hz)
        env = np.maximum(env, np.abs(gi / g0 - 1.0))
    env = margin * env
    k = max(float(env[0]), 1e-3)
    h = max(2.0, 1.2 * float(env.max()))
    w = 2 * np.pi * f_hz
    for w_T in np.geomspace(w[-1], w[0] / 10, 400):
        W3 = control.tf([k / w_T, k], [k / (w_T * h), 1.0])
        if np.all(np.abs(tf_freq(W3, f_hz)) >= env):
            return W3, env
    raise ValueError("no first-order weight covers the uncertainty envelope")


def feedforward(G0, f_ff: float = 60.0):
    """F(s) = (b0 + b1 s + b2 s^2) / (s/w_f + 1)^2 with F = 1/G0 + O(s^3) at s = 0: the
    Taylor coefficients (a0, a1, a2) of 1/G0 times (1 + s/w_f)^2, truncated (so the
    low-pass that makes F proper costs no delay to second order)."""
    import control
    from .characterize import inverse_taylor
    a0, a1, a2 = inverse_taylor(G0)
    wf = 2 * np.pi * f_ff
    b0, b1, b2 = a0, a1 + 2 * a0 / wf, a2 + 2 * a1 / wf + a0 / wf ** 2
    return control.tf([b2, b1, b0], [1 / wf ** 2, 2 / wf, 1.0])


def design(G0, plants, dt: float, w1_hz: float = 5.0, A1: float = 0.05, M1: float = 2.0,
           f_hz=None, margin: float = 1.5, f_ff: float = 60.0, rho_u: float = 0.5) -> RobustDesign:
    """H-infinity mixed-sensitivity feedback + feedforward (module docstring)."""
    import control
    f_hz = np.geomspace(0.1, 200.0, 400) if f_hz is None else np.asarray(f_hz)
    W3, _ = uncertainty_weight(G0, plants, f_hz, margin)
    w1 = 2 * np.pi * w1_hz
    W1 = control.tf([1.0 / M1, w1], [1.0, w1 * A1])
    P = control.ss(G0)
    # a small control weight W2 = rho: D12 must have full rank (G0 is strictly proper)
    K, CL, info = control.mixsyn(P, w1=W1, w2=control.tf([rho_u], [1.0]), w3=W3)
    gamma = float(info[0])
    F = feedforward(G0, f_ff)
    stages = discretize(K, F, dt)
    return RobustDesign(K, F, W1, W3, gamma, stages, dt)


def _tustin_ss(sys, dt):
    import control
    d = control.c2d(control.ss(sys), dt, method="tustin")
    return (np.asarray(d.A), np.asarray(d.B), np.asarray(d.C), np.asarray(d.D))


def discretize(K, F, dt):
    """Two LTI stages on the bus [target, measured, y_F]: F(target); K (target - measured) + y_F."""
    Af, Bf, Cf, Df = _tustin_ss(F, dt)
    Ak, Bk, Ck, Dk = _tustin_ss(K, dt)
    B1 = np.hstack([Bk, -Bk, np.zeros_like(Bk)])
    D1 = np.hstack([Dk, -Dk, np.ones_like(Dk)])
    return ((Af, Bf, Cf, Df, (0,)), (Ak, B1, Ck, D1, (0, 1, 2)))


def robust_stability(design: RobustDesign, G0, f_hz=None) -> float:
    """|| W3 T ||_inf on a grid (< 1: robustly stable for every plant inside the weight)."""
    from .characterize import tf_freq
    import control
    f_hz = np.geomspace(0.05, 1000.0, 2000) if f_hz is None else f_hz
    L = control.series(design.K, control.ss(G0))
    T = control.feedback(L, 1)
    return float(np.max(np.abs(tf_freq(design.W3, f_hz) * tf_freq(T, f_hz))))


def stages_as_records(stages) -> list:
    """The stages as plain lists (column-major A, B, C, D), e.g. for a TOML / JSON file."""
    out = []
    for A, B, C, D, src in stages:
        out.append({"nx": int(A.shape[0]), "nu": int(B.shape[1]), "ny": int(C.shape[0]),
                    "A": A.ravel(order="F").tolist(), "B": B.ravel(order="F").tolist(),
                    "C": C.ravel(order="F").tolist(), "D": D.ravel(order="F").tolist(),
                    "src": list(src)})
    return out


def _num(x: float) -> str:
    return repr(float(x))


def toml_fragment(stages, converters=(2.0 ** -18, -3.8, 3.8), note: str = "") -> str:
    """The [actuator.compensator] + [actuator.lti] tables (design = "stages") of discrete
    LTI stages ((A, B, C, D, src), ...) on the bus [target, measured, stage outputs]:
    text to paste into a test file's [[actuator]].  ``converters`` = (step, lo, hi) in m
    of every stage's A/D and D/A (None: none)."""
    names = {0: '"target"', 1: '"measured"'}
    L = [f"# {note}"] if note else []
    L += ["[actuator.compensator]", 'kind = "lti"', "[actuator.lti]", 'design = "stages"']
    off = 2
    for j, (A, B, C, D, src) in enumerate(stages):
        A, B, C, D = (np.atleast_2d(np.asarray(x, float)) for x in (A, B, C, D))
        mat = lambda M: "[" + ", ".join("[" + ", ".join(_num(x) for x in row) + "]" for row in M) + "]"  # noqa: E731
        L += ["[[actuator.lti.stage]]",
              "inputs = [" + ", ".join(names.get(int(s), str(int(s))) for s in src) + "]"]
        if A.size:
            L += [f"A = {mat(A)}", f"B = {mat(B)}", f"C = {mat(C)}"]
        L.append(f"D = {mat(D)}")
        if converters is not None:
            q, lo, hi = converters
            cv = f'{{ step = "{_num(q)} m", range = ["{_num(lo)} m", "{_num(hi)} m"] }}'
            L += [f"adc = {cv}", f"dac = {cv}"]
        for i in range(D.shape[0]):
            names[off + i] = f'"stage{j}[{i}]"'
        off += D.shape[0]
    return "\n".join(L) + "\n"
