"""Lockstep SIL end to end: TOML -> blob -> firmware tick + emulator -> channels.

A 1-DOF structure (numerical mass 1000 kg) whose whole stiffness is the emulated
specimen (k = 100 kN/m) driven by an ideal actuator (no delay, no lag, no noise): the
hybrid simulation must reproduce the exact SDOF response to the sine-train load, to the
accuracy of KR-alpha at Omega = omega dt = 10/1024 (period error ~ Omega^2/12 = 8e-6 per
radian, ~20 radians simulated -> ~2e-4 relative)."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rths import sil, testdesc

TOML = """
[test]
duration = "3 s"
[rates]
tick = "1024 Hz"
[structure]
mass = ["1000 kg"]
[[actuator]]
between = ["ground", 1]
k_est = "100 kN/m"
[actuator.limits]
stroke = "0.2 m"
velocity = "2 m/s"
[[load]]
type = "sine_train"
dof = 1
amplitude = "1 kN"
period = "0.5 s"
cycles = 2
[integrator]
kind = "{kind}"
rho_inf = 1.0
[emulator]
seed = {seed}
[[emulator.actuator]]
model = "delay_lag"
delay = "0 ms"
order = 0
[emulator.actuator.specimen]
model = "msd"
k = "100 kN/m"
[emulator.actuator.sensors]
disp_noise = "{noise}"
force_noise = 0
"""
TOL_REL = 5e-4  # KR-alpha/CR phase error over 3 s at Omega = 0.0098 (see docstring)


def run(kind="kr-alpha", seed=1, noise="0 m"):
    import tomllib
    d = testdesc.parse(tomllib.loads(TOML.format(kind=kind, seed=seed, noise=noise)))
    return sil.run_test(d)


def exact(t):
    m, k = 1000.0, 1e5

    def f(tt, y):
        F = 1000.0 * np.sin(2 * np.pi * tt / 0.5) if tt <= 1.0 else 0.0
        return [y[1], (F - k * y[0]) / m]
    return solve_ivp(f, (0, t[-1]), [0, 0], t_eval=t, rtol=1e-11, atol=1e-13, max_step=1e-3).y[0]


@pytest.mark.parametrize("kind", ["cr", "kr-alpha", "mkr-alpha", "newmark-explicit"])
def test_ideal_actuator_reproduces_exact_sdof(kind):
    out = run(kind)
    assert out["final_state"] == "DONE"
    running = out["state"] == 3
    assert running.sum() == 3 * 1024 - 1 or running.sum() == 3 * 1024
    # the t channel is the time of the sample it sits beside: mon0 = u(t), no shifting
    u = out["mon0"][running]
    t = out["t"][running]
    assert t[0] == 0.0 and u[0] == 0.0
    ref = exact(t)
    assert np.max(np.abs(u - ref)) / np.max(np.abs(ref)) < TOL_REL
    # the specimen force is k times the measured displacement (ideal actuator)
    f, x = out["act0.force"][running], out["act0.disp"][running]
    assert np.allclose(f, 1e5 * x, rtol=0, atol=1e-9)


def test_sil_is_deterministic():
    a, b = run(seed=7, noise="16 um"), run(seed=7, noise="16 um")
    c = run(seed=8, noise="16 um")
    for k in ("act0.disp", "act0.force", "act0.cmd", "mon0"):
        assert np.array_equal(a[k], b[k]), k
    assert not np.array_equal(a["act0.disp"], c["act0.disp"])
