"""Discrete-time closed-loop eigenvalues of the whole configured RTHS loop (MDOF).

The loop is the firmware's tick at integration every tick (n_sub = 1), written once as a
linear step on "coefficient rows" (as rths.stability does for the SDOF loop): every
quantity is a row (or a stack of rows) of coefficients over the loop state and the load
inputs, so running the step on the identity yields s_{i+1} = A s_i + B [F_i; F_{i+1}]
exactly, and max|eig(A)| < 1 is the verdict.

Blocks and their semantics (each the firmware's or the emulator's, cited):

* numerical substructure + integrator (firmware/src/integrator/integrator.c,
  integration_step / predict_and_push in exec_tick.c): M, C (the EOM damping: Rayleigh on (M, K_IP) or
  the given matrix), K (K_lin + linear elements), K_IP = K + sum k_est w w^T,
  C_IP = C + element damping + sum c_est w w^T;
  model-based (CR, KR-alpha, MKR-alpha): D = M + gamma dt C_IP + beta dt^2 K_IP,
  alpha1 = D^-1 M, alpha3 = D^-1 (alpha_m M + alpha_f gamma dt C_IP + alpha_f beta dt^2 K_IP);
  y = alpha1 a, u1 = u + dt v + dt^2 c2 y (c2 = 1/2 + gamma; CR: 1), v1 = v + dt y;
  CR: a1 = M^-1 (F1 - R1 - C v1);
  KR/MKR: M (I - alpha3) a1 = (1-af)(F1 - R1) + af (F0 - R0) - C ((1-af) v1 + af v) - M alpha3 a;
  explicit Newmark (beta = 0): a1 = (M + g dt C)^-1 (F1 - R1 - C (v + (1-g) dt a)).
  R = K u + (linear element dashpots at the predicted velocity) + sum_k w_k s_k f_k
  (f_k the measured force of actuator k, s_k its force_scale, when use_force).
* timing (exec_tick.c): at tick i the firmware corrects step i with the force measured now,
  predicts u_{i+1} and sends the compensated command uc_{i+1}; the plant holds it over
  one tick (ZOH) and its reading at the end of that tick is the x_m, f of step i+1.  A
  feedback controller (LTI block) at tick i sees the reading of step i (x_m,i).
* actuator + specimen: a discrete plant.  ``SSPlant``: exact ZOH of a continuous
  state-space model with displacement and force outputs (the benchmark plant, hil/emu
  emu.c "exact path"); ``DelayLagPlant``: the emulator's delay_lag model (FIFO of
  commands with linear interpolation of the fractional delay, then gain x lag of order
  0/1/2 exactly discretized for the held input) with an MSD specimen whose force is
  k x + c x' + m x'' (order 0: backward differences, as emu.c).
* compensators (firmware/src/control/compensator.c, ats.c; exec_tick.c command_path):
  none; ff / mff (Lagrange or Taylor) on the step targets, eta = tau/dt; states
  u + tau v_{i+1} + tau^2 a_i / 2; inverse alpha x - (alpha-1) x_prev; ATS with frozen
  coefficients a0 x + a1 x' + a2 x'' (backward differences of the target, exec_tick.c at
  n_sub = 1; a0/a2 initial values from [actuator.ats]); LTI: the cascade of discrete
  state-space stages on [target, measured] exactly as the test file sends them to the
  firmware's LTI block (compensator kind lti; quantizers and saturations are left out:
  the linear analysis is of the unquantized loop inside its limits).
* a characterized actuator ([actuator.plant] num/den, rths characterize's fit) instead
  of the [emulator] plant, with the specimen force k_est x + c_est x'.

What is not modelled (the check then says so instead of guessing): n_sub > 1 (command
shaping), the modified Newmark, nonlinear elements and specimens (a linearization must
be given), IFF, MR, experimental setups (kinematics); several actuators on one DOF pair
with different plants is fine.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from .stability import Scheme


# ----------------------------------------------------------------------------------------
# Plants (actuator + specimen), discrete at the tick

class _Registry:
    """Names and sizes of the loop state."""

    def __init__(self):
        self.names: list[tuple[str, int]] = []

    def add(self, name: str, size: int):
        if size > 0:
            self.names.append((name, size))

    @property
    def size(self) -> int:
        return sum(s for _, s in self.names)


@dataclasses.dataclass
class SSPlant:
    """Discrete plant s_{i+1} = Phi s_i + Gam uc_{i+1}; readings x = Cx s_{i+1}, f = Cf s_{i+1}."""
    Phi: np.ndarray
    Gam: np.ndarray
    Cx: np.ndarray
    Cf: np.ndarray

    @classmethod
    def from_continuous(cls, A, B, Cx, Cf, dt):
        from scipy.linalg import expm
        A = np.asarray(A, float)
        B = np.asarray(B, float).reshape(-1)
        n = A.shape[0]
        Mx = np.zeros((n + 1, n + 1))
        Mx[:n, :n] = A * dt
        Mx[:n, n] = B * dt
        E = expm(Mx)
        return cls(E[:n, :n], E[:n, n], np.asarray(Cx, float).reshape(-1), np.asarray(Cf, float).reshape(-1))

    def states(self, tag):
        return [(tag + "p", self.Phi.shape[0])]

    def step(self, tag, S, N, uc):
        s1 = self.Phi @ S[tag + "p"] + np.outer(self.Gam, uc)
        N[tag + "p"] = s1
        return self.Cx @ s1, self.Cf @ s1


@dataclasses.dataclass
class DelayLagPlant:
    """The emulator's delay_lag actuator (hil/emu/emu.c step_delay_lag) with an MSD
    specimen m, c, k.  order 0: x = gain u; 1: lag T; 2: wn, zeta.  SI units."""
    dt: float
    delay: float = 0.0
    order: int = 0
    T: float = 0.0
    wn: float = 0.0
    zeta: float = 0.7
    gain: float = 1.0
    m: float = 0.0
    c: float = 0.0
    k: float = 0.0

    def _split(self):
        q = self.delay / self.dt
        nd = int(math.floor(q + 1e-12))
        fr = q - nd
        return nd, (fr if fr >= 1e-12 else 0.0)

    def _nfifo(self):
        nd, fr = self._split()
        return nd + (1 if fr > 0 else 0)

    def states(self, tag):
        out = [(tag + "h", self._nfifo())]
        if self.order == 0:
            out += [(tag + "x", 1), (tag + "v", 1)]
        elif self.order == 1:
            out += [(tag + "ly", 1)]
        else:
            out += [(tag + "ly", 1), (tag + "lyd", 1)]
        return out

    def step(self, tag, S, N, uc):
        nd, fr = self._split()
        nh = self._nfifo()
        H = [uc] + ([S[tag + "h"][j] for j in range(nh)] if nh else [])
        u = (1.0 - fr) * H[nd] + (fr * H[nd + 1] if fr > 0 else 0.0)
        if nh:
            N[tag + "h"] = np.stack(H[:nh])
        g, dt = self.gain, self.dt
        if self.order == 0:
            x1 = g * u
            v1 = (x1 - S[tag + "x"][0]) / dt
            a1 = (v1 - S[tag + "v"][0]) / dt
            N[tag + "x"] = x1[None, :]
            N[tag + "v"] = v1[None, :]
        elif self.order == 1:
            e = math.exp(-dt / self.T)
            ly1 = e * S[tag + "ly"][0] + (1 - e) * u
            lyd1 = (u - ly1) / self.T
            x1, v1, a1 = g * ly1, g * lyd1, -g * lyd1 / self.T
            N[tag + "ly"] = ly1[None, :]
        else:
            from scipy.linalg import expm
            A = np.array([[0.0, 1.0], [-self.wn ** 2, -2 * self.zeta * self.wn]])
            Mx = np.zeros((3, 3))
            Mx[:2, :2] = A * dt
            Mx[1, 2] = self.wn ** 2 * dt
            E = expm(Mx)
            ly, lyd = S[tag + "ly"][0], S[tag + "lyd"][0]
            ly1 = E[0, 0] * ly + E[0, 1] * lyd + E[0, 2] * u
            lyd1 = E[1, 0] * ly + E[1, 1] * lyd + E[1, 2] * u
            x1, v1 = g * ly1, g * lyd1
            a1 = g * (self.wn ** 2 * (u - ly1) - 2 * self.zeta * self.wn * lyd1)
            N[tag + "ly"] = ly1[None, :]
            N[tag + "lyd"] = lyd1[None, :]
        f = self.k * x1 + self.c * v1 + self.m * a1
        return x1, f


# ----------------------------------------------------------------------------------------
# Compensators

@dataclasses.dataclass
class Comp:
    """kind: none | poly (c = 3 weights on x_{i+1}, x_i, x_{i-1}) | states (tau) |
    inverse (alpha) | ats (a0, a1, a2 frozen) | lti (stages)."""
    kind: str = "none"
    c: tuple = (1.0, 0.0, 0.0)
    tau: float = 0.0
    alpha: float = 1.0
    a: tuple = (1.0, 0.0, 0.0)
    stages: tuple = ()      # ((A, B, C, D, src), ...) discrete, inputs from the bus

    def states(self, tag):
        if self.kind == "poly":
            return [(tag + "xh", 2)]
        if self.kind == "inverse":
            return [(tag + "xh", 1)]
        if self.kind == "ats":
            return [(tag + "xh", 1), (tag + "vh", 1)]
        if self.kind == "lti":
            return [(f"{tag}c{j}", np.asarray(st[0]).shape[0]) for j, st in enumerate(self.stages)]
        return []


def poly_comp(kind: str, tau: float, dt: float, variant: str = "lagrange") -> Comp:
    e = tau / dt
    if kind == "ff":
        return Comp("poly", c=(1 + e, -e, 0.0))
    if variant == "lagrange":
        return Comp("poly", c=(0.5 * (e + 1) * (e + 2), -e * (e + 2), 0.5 * e * (e + 1)))
    return Comp("poly", c=(1 + e + 0.5 * e * e, -(e + e * e), 0.5 * e * e))


@dataclasses.dataclass
class ActuatorLoop:
    w: np.ndarray                 # placement: d_act = w . u (n,)
    plant: object                 # SSPlant | DelayLagPlant
    comp: Comp = dataclasses.field(default_factory=Comp)
    use_force: bool = True
    force_scale: float = 1.0
    k_est: float = 0.0
    c_est: float = 0.0
    extra_delay: float = 0.0      # margin search: a pure delay inserted before the plant (s)
    extra_gain: float = 1.0       # margin search: factor on the plant's readings


@dataclasses.dataclass
class MdofLoop:
    scheme: Scheme
    M: np.ndarray
    K: np.ndarray                 # K_lin + linear element stiffness
    C: np.ndarray                 # EOM damping
    dt: float
    actuators: list
    C_elem: np.ndarray | None = None   # linear element dashpots (rate-dependent R at v1)

    def with_actuator(self, k: int, **kw) -> "MdofLoop":
        acts = list(self.actuators)
        acts[k] = dataclasses.replace(acts[k], **kw)
        return dataclasses.replace(self, actuators=acts)

    @property
    def n(self) -> int:
        return self.M.shape[0]

    def registry(self) -> _Registry:
        r = _Registry()
        for nm in ("u", "v", "a"):
            r.add(nm, self.n)
        for k, act in enumerate(self.actuators):
            t = f"a{k}."
            r.add(t + "f", 1)
            if act.use_force is False:
                pass
            for nm, sz in act.plant.states(t):
                r.add(nm, sz)
            for nm, sz in act.comp.states(t):
                r.add(nm, sz)
            r.add(t + "xm", 1)
            nx = _extra_fifo(act, self.dt)
            r.add(t + "xd", nx)
        return r


def _extra_fifo(act, dt):
    if act.extra_delay <= 0:
        return 0
    q = act.extra_delay / dt
    nd = int(math.floor(q + 1e-12))
    return nd + (1 if q - nd > 1e-12 else 0)


def _ip_matrices(L: MdofLoop):
    n = L.n
    K_ip, C_ip = L.K.copy(), L.C.copy()
    if L.C_elem is not None:
        C_ip = C_ip + L.C_elem
    for act in L.actuators:
        K_ip += act.k_est * np.outer(act.w, act.w)
        C_ip += act.c_est * np.outer(act.w, act.w)
    s, dt = L.scheme, L.dt
    M = L.M
    out = {"K_ip": K_ip, "C_ip": C_ip, "Minv": np.linalg.inv(M)}
    if s.kind == "model_based":
        D = M + s.gamma * dt * C_ip + s.beta * dt * dt * K_ip
        Di = np.linalg.inv(D)
        out["alpha1"] = Di @ M
        out["alpha3"] = Di @ (s.alpha_m * M + s.alpha_f * s.gamma * dt * C_ip + s.alpha_f * s.beta * dt * dt * K_ip)
        out["G1"] = np.linalg.inv(M @ (np.eye(n) - out["alpha3"]))
        out["c2"] = 1.0 if not s.weighted else 0.5 + s.gamma
    else:
        out["G1"] = np.linalg.inv(M + s.gamma * dt * L.C)
    return out


def _step(L: MdofLoop, S: dict, F0, F1, P) -> dict:
    sch, dt, n = L.scheme, L.dt, L.n
    u, v, a = S["u"], S["v"], S["a"]
    N = {}
    if sch.kind == "model_based":
        y = P["alpha1"] @ a
        u1 = u + dt * v + dt * dt * P["c2"] * y
        v1 = v + dt * y
    else:
        u1 = u + dt * v + 0.5 * dt * dt * a
        v1 = v + dt * a           # exec_tick.c: the Newmark kinds' velocity for rate-dependent terms
    N["u"] = u1
    Rexp1 = np.zeros_like(u1)
    Rexp0 = np.zeros_like(u1)
    for k, act in enumerate(L.actuators):
        t = f"a{k}."
        w = act.w
        x = w @ u1                           # target d_act (row)
        cp = act.comp
        if cp.kind == "none":
            uc = x
        elif cp.kind == "poly":
            h = S[t + "xh"]
            uc = cp.c[0] * x + cp.c[1] * h[0] + cp.c[2] * h[1]
            N[t + "xh"] = np.stack([x, h[0]])
        elif cp.kind == "states":
            uc = x + cp.tau * (w @ v1) + 0.5 * cp.tau ** 2 * (w @ a)
        elif cp.kind == "inverse":
            h = S[t + "xh"]
            uc = cp.alpha * x - (cp.alpha - 1.0) * h[0]
            N[t + "xh"] = x[None, :]
        elif cp.kind == "ats":
            xl, vl = S[t + "xh"][0], S[t + "vh"][0]
            tv = (x - xl) / dt
            ta = (tv - vl) / dt
            uc = cp.a[0] * x + cp.a[1] * tv + cp.a[2] * ta
            N[t + "xh"] = x[None, :]
            N[t + "vh"] = tv[None, :]
        elif cp.kind == "lti":
            bus = [x, S[t + "xm"][0]]
            for j, (A, B, C, D, src) in enumerate(cp.stages):
                xs = S[f"{t}c{j}"]
                uin = np.stack([bus[q] for q in src])
                yo = np.asarray(C) @ xs + np.asarray(D) @ uin
                N[f"{t}c{j}"] = np.asarray(A) @ xs + np.asarray(B) @ uin
                bus.extend(list(yo))
            uc = bus[-1]
        else:
            raise ValueError(f"compensator {cp.kind}")
        # extra pure delay (margin search), the emulator's FIFO semantics
        nx = _extra_fifo(act, dt)
        if nx:
            q = act.extra_delay / dt
            nd = int(math.floor(q + 1e-12))
            fr = q - nd if q - nd > 1e-12 else 0.0
            H = [uc] + [S[t + "xd"][j] for j in range(nx)]
            ucd = (1 - fr) * H[nd] + (fr * H[nd + 1] if fr > 0 else 0.0)
            N[t + "xd"] = np.stack(H[:nx])
        else:
            ucd = uc
        xm1, f1 = act.plant.step(t, S, N, ucd)
        xm1, f1 = act.extra_gain * xm1, act.extra_gain * f1
        N[t + "xm"] = xm1[None, :]
        N[t + "f"] = f1[None, :]
        if act.use_force:
            Rexp1 = Rexp1 + np.outer(w, act.force_scale * f1)
            Rexp0 = Rexp0 + np.outer(w, act.force_scale * S[t + "f"][0])
    Rel1 = L.C_elem @ v1 if L.C_elem is not None else 0.0
    Rel0 = L.C_elem @ v if L.C_elem is not None else 0.0
    R1 = L.K @ u1 + Rel1 + Rexp1
    if sch.kind == "model_based":
        if sch.weighted:
            af = sch.alpha_f
            R0 = L.K @ u + Rel0 + Rexp0
            b = (1 - af) * (F1 - R1) + af * (F0 - R0) - L.C @ ((1 - af) * v1 + af * v) - L.M @ (P["alpha3"] @ a)
            a1 = P["G1"] @ b
        else:
            a1 = P["Minv"] @ (F1 - R1 - L.C @ v1)
    else:
        g = sch.gamma
        a1 = P["G1"] @ (F1 - R1 - L.C @ (v + (1 - g) * dt * a))
        v1 = v + dt * ((1 - g) * a + g * a1)
    N["v"] = v1
    N["a"] = a1
    return N


def loop_matrices(L: MdofLoop):
    """(A, B, names): s_{i+1} = A s_i + B [F_i; F_{i+1}] with the state layout ``names``
    (list of (name, size))."""
    reg = L.registry()
    ns, n = reg.size, L.n
    Ntot = ns + 2 * n
    I = np.eye(Ntot)
    S, off = {}, 0
    for nm, sz in reg.names:
        S[nm] = I[off:off + sz]
        off += sz
    F0, F1 = I[ns:ns + n], I[ns + n:]
    N = _step(L, S, F0, F1, _ip_matrices(L))
    rows = []
    for nm, sz in reg.names:
        r = np.asarray(N.get(nm, S[nm] * 0.0), dtype=float).reshape(sz, Ntot)
        rows.append(r)
    Mx = np.vstack(rows)
    return Mx[:, :ns], Mx[:, ns:], reg.names


def poles(L: MdofLoop) -> np.ndarray:
    A, _, _ = loop_matrices(L)
    return np.linalg.eigvals(A)


def spectral_radius(L: MdofLoop) -> float:
    return float(np.max(np.abs(poles(L))))


def is_stable(L: MdofLoop, tol: float = 1e-9) -> bool:
    return spectral_radius(L) < 1.0 + tol


def simulate(L: MdofLoop, F: np.ndarray) -> dict:
    """Step the linear loop under the load history F (steps x n, N), from rest.
    Returns u (steps x n) and, per actuator k, 'xm{k}' and 'f{k}'."""
    A, B, names = loop_matrices(L)
    F = np.asarray(F, float)
    s = np.zeros(A.shape[0])
    idx, off = {}, 0
    for nm, sz in names:
        idx[nm] = slice(off, off + sz)
        off += sz
    n = L.n
    nsteps = F.shape[0]
    out = {"u": np.zeros((nsteps, n))}
    for k in range(len(L.actuators)):
        out[f"xm{k}"] = np.zeros(nsteps)
        out[f"f{k}"] = np.zeros(nsteps)
    # a_0 from equilibrium at rest: M a0 = F0
    s[idx["a"]] = np.linalg.solve(L.M, F[0])
    with np.errstate(over="ignore", invalid="ignore"):
        for i in range(nsteps - 1):
            out["u"][i] = s[idx["u"]]
            for k in range(len(L.actuators)):
                out[f"xm{k}"][i] = s[idx[f"a{k}.xm"]][0]
                out[f"f{k}"][i] = s[idx[f"a{k}.f"]][0]
            s = A @ s + B[:, :n] @ F[i] + B[:, n:] @ F[i + 1]
        out["u"][-1] = s[idx["u"]]
        for k in range(len(L.actuators)):
            out[f"xm{k}"][-1] = s[idx[f"a{k}.xm"]][0]
            out[f"f{k}"][-1] = s[idx[f"a{k}.f"]][0]
    return out


# ----------------------------------------------------------------------------------------
# Margins

def critical_delay(L: MdofLoop, act: int = 0, tau_max: float = 0.1, step: float | None = None,
                   tol: float = 1e-7) -> float:
    """Smallest extra pure delay (s) before actuator ``act``'s plant that makes the loop
    unstable; 0 when it is unstable already, inf when stable up to tau_max.  Scan by
    ``step`` (default dt/2), then bisection to ``tol``."""
    def rho(tau):
        return spectral_radius(L.with_actuator(act, extra_delay=tau))
    if rho(0.0) > 1.0 + 1e-9:
        return 0.0
    step = L.dt / 2 if step is None else step
    lo, tau = 0.0, step
    while tau <= tau_max + 1e-15:
        if rho(tau) > 1.0 + 1e-9:
            hi = tau
            while hi - lo > tol:
                mid = 0.5 * (lo + hi)
                if rho(mid) > 1.0 + 1e-9:
                    hi = mid
                else:
                    lo = mid
            return 0.5 * (lo + hi)
        lo = tau
        tau += step
    return math.inf


def critical_gain(L: MdofLoop, act: int = 0, g_max: float = 10.0, n_scan: int = 60,
                  tol: float = 1e-6):
    """(g_low, g_high): the factors on actuator ``act``'s readings (amplitude error) at
    which the loop leaves the stable interval around 1 (0 / inf when none is found in
    (0, g_max]); (nan, nan) when unstable at g = 1."""
    def unstable(g):
        return spectral_radius(L.with_actuator(act, extra_gain=g)) > 1.0 + 1e-9
    if unstable(1.0):
        return math.nan, math.nan

    def edge(a, b):                 # a stable, b unstable
        while abs(b - a) > tol * max(1.0, abs(a)):
            m = 0.5 * (a + b)
            if unstable(m):
                b = m
            else:
                a = m
        return 0.5 * (a + b)
    hi = math.inf
    grid = np.geomspace(1.0, g_max, n_scan)
    for g0, g1 in zip(grid[:-1], grid[1:]):
        if unstable(g1):
            hi = edge(g0, g1)
            break
    lo = 0.0
    grid = np.geomspace(1.0, 1.0 / g_max, n_scan)
    for g0, g1 in zip(grid[:-1], grid[1:]):
        if unstable(g1):
            lo = edge(g0, g1)
            break
    return lo, hi


# ----------------------------------------------------------------------------------------
# From the SDOF Loop (the special case; rths.stability) -- used to prove agreement

def from_sdof(L) -> MdofLoop:
    """The MdofLoop of a rths.stability.Loop (n = 1, one actuator from the ground), with
    the same semantics for a pure delay (the emulator's order 0, backward-difference
    dashpot) and for the lag when c_exp = 0."""
    kn = L.k - L.k_exp
    cn = L.c - L.c_exp
    me = L.m if L.m_est is None else L.m_est
    if me != L.m:
        raise ValueError("a mass estimate different from the mass is not modelled here")
    ce = L.c if L.c_est is None else L.c_est
    ke = L.k if L.k_est is None else L.k_est
    if L.actuator == "lag" and L.delay > 0:
        if L.c_exp != 0.0:
            raise ValueError("lag with a dashpot: rths.stability uses a backward difference, "
                             "the emulator the lag's exact velocity")
        plant = DelayLagPlant(L.dt, 0.0, 1, T=L.delay, k=L.k_exp)
    else:
        plant = DelayLagPlant(L.dt, L.delay, 0, k=L.k_exp, c=L.c_exp)
    tau_c = L.delay if L.comp_delay is None else L.comp_delay
    if L.compensator == "none":
        comp = Comp()
    elif L.compensator == "ff":
        comp = poly_comp("ff", tau_c, L.dt)
    elif L.compensator == "mff":
        comp = poly_comp("mff", tau_c, L.dt, "taylor")
    else:
        comp = poly_comp("mff", tau_c, L.dt, "lagrange")
    act = ActuatorLoop(np.ones(1), plant, comp, use_force=L.has_exp,
                       k_est=ke - kn, c_est=ce - cn)
    return MdofLoop(L.scheme, np.array([[L.m]]), np.array([[kn]]), np.array([[cn]]), L.dt, [act])


# ----------------------------------------------------------------------------------------
# From a test description

class NotModelled(ValueError):
    """The configured loop has a part this analysis does not model (the message says which)."""


def _si(v, unit):
    from .units import si
    return float(si(v, unit))


def _emu_plant(ea: dict, dt: float):
    """The discrete plant of one [[emulator.actuator]] table (raw TOML)."""
    from .benchmark import Plant
    model = ea.get("model", "delay_lag")
    spec = ea.get("specimen", {"model": "none"}) or {"model": "none"}
    sm = spec.get("model", "none")
    if sm not in ("msd", "none") or spec.get("toggle_c0"):
        raise NotModelled(f"emulated specimen {sm}" + (" with a toggle damper" if spec.get("toggle_c0") else "")
                          + " (nonlinear: give a linearized model)")
    ms = _si(spec.get("m", 0), "kg") if sm == "msd" else 0.0
    cs = _si(spec.get("c", 0), "N*s/m") if sm == "msd" else 0.0
    ks = _si(spec.get("k", 0), "N/m") if sm == "msd" else 0.0
    if any(ea.get(k) for k in ("stroke", "velocity_max", "force_max")):
        pass  # limits: the linear analysis is inside them
    mact = _si(ea.get("moving_mass", 0), "kg")
    if model == "benchmark":
        if ea.get("perturb"):
            raise NotModelled("benchmark plant with perturb = true (the draws are the emulator's)")
        kw = {k: float(ea[k]) for k in ("gain", "a1b0", "a2", "beta1", "beta2", "a3") if k in ea}
        if sm != "msd":
            raise NotModelled("benchmark plant without its MSD specimen")
        p = Plant(m_e=ms + mact, c_e=cs, k_e=ks, **kw)
        A, B, Cx, Cf = p.ss()
        if mact:
            # load-cell force = F - m_act x'' = F - m_act (F - c x' - k x)/(m_s + m_act)
            Cf = Cf - mact * A[1]
        return SSPlant.from_continuous(A, B, Cx, Cf, dt)
    if model == "delay_lag":
        order = int(ea.get("order", 1))
        return DelayLagPlant(dt, _si(ea.get("delay", 0), "s"), order,
                             T=_si(ea.get("lag", "5 ms" if order == 1 else 0), "s"),
                             wn=_si(ea.get("wn", 0), "rad/s"), zeta=float(ea.get("zeta", 0.7)),
                             gain=float(ea.get("gain", 1.0)), m=ms, c=cs, k=ks)
    raise NotModelled(f"emulated actuator model {model}")


def comp_from_section(comp: dict, ats: dict | None, dt: float) -> Comp:
    """Comp of an [actuator.compensator] (+ [actuator.ats]) table; ATS frozen at its
    initial values a0 = 1, a1 = expected_delay, a2 = a1^2/2 (controllers.py)."""
    kind = str(comp.get("kind", "none")).lower()
    tau = _si(comp.get("delay", 0), "s")
    if kind == "none":
        return Comp()
    if kind in ("ff", "mff"):
        if str(comp.get("samples", "step")).lower() != "step" and False:
            pass
        return poly_comp(kind, tau, dt, str(comp.get("variant", "lagrange")).lower())
    if kind == "states":
        return Comp("states", tau=tau)
    if kind == "inverse":
        return Comp("inverse", alpha=float(comp.get("alpha", max(1.0, tau / dt))))
    if kind == "ats":
        a = ats or {}
        d = _si(a.get("expected_delay", "20 ms"), "s")
        return Comp("ats", a=(float(_si(a.get("a0_initial", 1.0), "1")), d,
                              float(_si(a.get("a2_initial", d * d / 2.0), "s**2"))))
    raise NotModelled(f"compensator {kind}")


def comp_from_actuator(a: dict, dt: float) -> Comp:
    """Comp of a parsed [[actuator]] (rths.testdesc): the LTI cascade's stages as the
    firmware receives them (controllers.lti_stage_matrices), else comp_from_section."""
    if str(a["compensator"].get("kind", "none")).lower() == "lti":
        return Comp("lti", stages=a["lti_stages"])
    return comp_from_section(a["compensator"], a.get("ats"), dt)


def plant_from_tf(num, den, k_est: float, c_est: float, dt: float) -> SSPlant:
    """A characterized actuator model x/x_c = num/den (continuous, SI) with the specimen
    force f = k_est x + c_est x' ([actuator.plant], rths characterize's fit)."""
    from scipy.signal import tf2ss
    A, B, C, D = tf2ss(np.asarray(num, float), np.asarray(den, float))
    if np.any(np.abs(D) > 0):
        raise NotModelled("[actuator.plant]: a model with direct feedthrough (give a strictly proper fit)")
    Cx = C.reshape(-1)
    if c_est and abs(float(Cx @ B.reshape(-1))) > 0:
        raise NotModelled("[actuator.plant]: relative degree 1 with c_est > 0 (the force would need x_c')")
    Cf = k_est * Cx + c_est * (Cx @ A)
    return SSPlant.from_continuous(A, B.reshape(-1), Cx, Cf, dt)


def rayleigh_C(M, K_ip, zeta, modes):
    """The firmware's Rayleigh damping (model.c): modes of (K_IP, M), a0 M + a1 K_IP."""
    from scipy.linalg import eigh
    w2 = eigh(K_ip, M, eigvals_only=True)
    wa, wb = math.sqrt(w2[modes[0] - 1]), math.sqrt(w2[modes[1] - 1])
    a0 = 2 * wa * wb * zeta / (wa + wb)
    a1 = 2 * zeta / (wa + wb)
    return a0 * M + a1 * K_ip


def loop_from_desc(desc, comps: dict | None = None, plants: dict | None = None) -> MdofLoop:
    """The MdofLoop of a validated TestDesc.  ``comps`` / ``plants`` ({actuator index:
    Comp / plant}) replace what the file configures (e.g. an LTI controller designed on
    the host, or a characterized actuator model when there is no [emulator])."""
    from .stability import scheme_from_name
    comps, plants = comps or {}, plants or {}
    if desc.n_sub != 1:
        raise NotModelled(f"integration every {desc.n_sub} ticks (command shaping between steps)")
    kind = desc.integrator["kind"]
    if kind not in ("cr", "kr-alpha", "mkr-alpha", "newmark-explicit"):
        raise NotModelled(f"integrator {kind}")
    sch = scheme_from_name(kind, desc.integrator["rho_inf"])
    if kind == "newmark-explicit":
        from .stability import newmark_explicit
        sch = newmark_explicit(desc.integrator.get("gamma", 0.5))
    n = desc.n
    K = desc.K.copy()
    Cel = np.zeros((n, n))
    for e in desc.elements:
        if e["type"] != "linear":
            raise NotModelled(f"nonlinear numerical element {e['type']}")
        w = np.zeros(n)
        w[e["dof_j"]] = 1.0
        if e["dof_i"] >= 0:
            w[e["dof_i"]] = -1.0
        K += e["params"][0] * np.outer(w, w)
        Cel += e["params"][1] * np.outer(w, w)
    dt = desc.dt
    emu_acts = ((desc.emulator or {}).get("actuator") or []) if desc.emulator else []
    if isinstance(emu_acts, dict):
        emu_acts = [emu_acts]
    acts = []
    for k, a in enumerate(desc.actuators):
        if a.get("iff") is not None:
            raise NotModelled(f"actuator[{k}]: hybrid-damper IFF")
        if a.get("mr") is not None:
            raise NotModelled(f"actuator[{k}]: MR damper control")
        w = np.zeros(n)
        w[a["dof_j"]] = 1.0
        if a["dof_i"] >= 0:
            w[a["dof_i"]] = -1.0
        if a.get("setup") is not None:
            raise NotModelled(f"actuator[{k}]: an experimental setup (kinematics)")
        if k in plants:
            plant = plants[k]
        elif a.get("plant") is not None:          # characterized ([actuator.plant])
            plant = plant_from_tf(a["plant"]["num"], a["plant"]["den"], a["k_est"], a["c_est"],
                                  1.0 / desc.rate_hz)
        elif k < len(emu_acts):
            plant = _emu_plant(emu_acts[k], 1.0 / desc.rate_hz)
        else:
            raise NotModelled(f"actuator[{k}]: no actuator model (no [emulator] entry and no [actuator.plant])")
        comp = comps.get(k) or comp_from_actuator(a, dt)
        if a.get("disp_scale", 1.0) != 1.0:
            raise NotModelled(f"actuator[{k}]: disp_scale != 1")
        acts.append(ActuatorLoop(w, plant, comp, use_force=a["use_force"], force_scale=a["force_scale"],
                                 k_est=a["k_est"], c_est=a["c_est"]))
    K_ip = K + sum(a_.k_est * np.outer(a_.w, a_.w) for a_ in acts)
    d = desc.damping
    if d["kind"] == "rayleigh":
        C = rayleigh_C(desc.M, K_ip, d["zeta"], d["modes"])
    elif d["kind"] == "matrix":
        C = np.asarray(d["C"], float)
    else:
        C = np.zeros((n, n))
    return MdofLoop(sch, np.asarray(desc.M, float), K, C, dt, acts, C_elem=Cel if np.any(Cel) else None)


def check_desc(desc, comps=None, plants=None, margins: bool = True) -> dict:
    """Verdict of the whole configured loop: {'stable', 'rho', 'critical_delay' (s, extra
    pure delay before actuator 0), 'gain_range' (factors on actuator 0's readings),
    'n_states'}; raises NotModelled."""
    if desc.n == 0:  # an [fe] frame (docs/fe.md): no dense M, K, C to linearize here
        raise NotModelled("an [fe] frame: the check models a dense numerical substructure")
    L = loop_from_desc(desc, comps, plants)
    A, _, _ = loop_matrices(L)
    rho = float(np.max(np.abs(np.linalg.eigvals(A))))
    out = {"stable": rho < 1.0 + 1e-9, "rho": rho, "n_states": A.shape[0], "loop": L}
    if margins:
        out["critical_delay"] = critical_delay(L, 0, tau_max=0.05)
        out["gain_range"] = critical_gain(L, 0)
    return out
