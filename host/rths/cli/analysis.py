"""Analysis commands: rths gm, check, damper-id, report (no target, no SIL)."""
from __future__ import annotations

import argparse
import sys

from .common import EXIT_UNSTABLE, check_output, overwrite_opt

def _cmd_gm(a):
    import numpy as np
    from .. import groundmotion as gm
    rec = gm.read_at2(a.file)
    if a.dt is not None:            # resample first, so a target PGA holds on the new grid
        rec = rec.resampled(a.dt)
    if a.scale is not None:
        rec = rec.scaled(a.scale)
    if a.pga is not None:
        rec = rec.scaled_to_pga(a.pga)
    print(f"{rec.name}: NPTS={rec.npts} DT={rec.dt:.6g} s duration={rec.duration:.3f} s "
          f"PGA={rec.pga_g:.6f} g ({rec.pga:.4f} m/s^2)")
    check_output(a.out, a)
    if a.out:
        np.savetxt(a.out, np.stack([rec.t, rec.acc], 1), delimiter=",", header="t_s,acc_m_s2",
                   comments="", fmt="%.9g")
        print(f"wrote {a.out}")
    return 0


def _q(unit):
    """argparse type: a quantity string in `unit` ("13 ms") or a number in it."""
    def conv(text):
        import argparse
        from ..units import UnitError, si
        try:
            return si(text if not _is_number(text) else float(text), unit)
        except (UnitError, ValueError) as e:
            raise argparse.ArgumentTypeError(f"{text!r}: expected a quantity in {unit} ({e})") from None
    conv.__name__ = f"quantity in {unit}"
    return conv


def _is_number(text) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def _cmd_check(a):
    import math
    from .. import stability as st
    if a.test:                      # the whole configured loop of a test file (MDOF)
        from .characterize import cmd_check_file
        return cmd_check_file(a.test)
    sch = st.scheme_from_name(a.scheme, a.rho)
    if a.period is not None:
        m, c, k = st.sdof_from_period(a.period, a.zeta, a.m)
    else:
        if a.k is None:
            print("rths check: give --period or --k", file=sys.stderr)
            return 2
        m, k = a.m, a.k
        c = a.c if a.c is not None else 2 * a.zeta * math.sqrt(k * m)
    fm, fc, fk = a.est
    # the schema's one compensator vocabulary: mff is the Lagrange form unless --variant taylor
    comp = {"none": "none", "ff": "ff",
            "mff": "lagrange2" if a.variant == "lagrange" else "mff"}[a.compensator]
    L = st.Loop(sch, m, c, k, a.dt, k_exp=a.k_exp_frac * k, c_exp=a.c_exp_frac * c,
                m_est=fm * m, c_est=fc * c, k_est=fk * k, delay=a.delay, actuator=a.actuator,
                compensator=comp, comp_delay=a.comp_delay)
    rho = st.spectral_radius(L)
    tc = st.critical_delay(L, tau_max=a.tau_max)
    print(f"scheme {sch.name}: m={m:.6g} kg c={c:.6g} N s/m k={k:.6g} N/m dt={a.dt:.6g} s "
          f"Omega={math.sqrt(k / m) * a.dt:.4g}")
    print(f"delay {1000 * a.delay:.3f} ms ({a.actuator}), compensator {a.compensator}"
          f"{' (' + a.variant + ')' if a.compensator == 'mff' else ''}: "
          f"max|z| = {rho:.9f}, margin = {1 - rho:+.3e} -> {'STABLE' if rho < 1 else 'UNSTABLE'}")
    print(f"critical delay: {'> %.1f ms' % (1000 * a.tau_max) if math.isinf(tc) else '%.4f ms' % (1000 * tc)}")
    if a.png:
        from ..plots import pole_map
        pole_map(st.poles(L), a.png, title=f"{sch.name}, delay {1000 * a.delay:.2f} ms")
        print(f"wrote {a.png}")
    return 0 if rho < 1 else EXIT_UNSTABLE


def _cmd_damper_id(a):
    import math
    import time
    from .. import damper_id as di
    from .. import maxwell as mx
    check_output(a.toml, a)
    truth = None
    if a.csv:
        tests = [di.load_test_csv(p) for p in a.csv]
    else:
        truth = di.MaxwellParams(a.kd, a.cd, a.alpha)
        tests = di.generate_tests(truth, noise_frac=a.noise, seed=a.seed)
        print(f"synthetic tests: K_D={a.kd:.4g} N/m C_D={a.cd:.4g} alpha={a.alpha:g}, noise {a.noise:g} x peak")
    t0 = time.perf_counter()
    r = di.identify(tests, n_particles=a.particles, n_iter=a.iters, seed=a.seed)
    p = r.params
    print(f"identified in {time.perf_counter() - t0:.2f} s ({r.n_eval} model runs): K_D={p.K_D:.6g} N/m "
          f"C_D={p.C_D:.6g} N(s/m)^alpha alpha={p.alpha:.5f}, objective {r.objective:.5f}")
    if truth is not None:
        print(f"errors: K_D {100 * (p.K_D / truth.K_D - 1):+.3f} %, C_D {100 * (p.C_D / truth.C_D - 1):+.3f} %, "
              f"alpha {100 * (p.alpha / truth.alpha - 1):+.3f} %")
    c = mx.linearized_damping(p.C_D, p.alpha, a.linearize, v0=a.v0, u0=a.u0, omega=a.omega if a.omega > 0 else None)
    ke, ce = mx.kelvin_voigt_equivalent(p.K_D, c, a.omega)
    print(f"Kelvin-Voigt at omega={a.omega:g} rad/s ({a.linearize}): K_eq={ke:.6g} N/m C_eq={ce:.6g} N s/m")
    if a.toml:
        note = f"Maxwell fit: K_D={p.K_D:.6g} N/m, C_D={p.C_D:.6g} N(s/m)^alpha, alpha={p.alpha:.5f}"
        with open(a.toml, "w") as fh:
            fh.write(mx.kv_toml_fragment(ke, ce, a.omega, dof=a.dof, note=note))
        print(f"wrote {a.toml}")
    if a.png:
        di.plot_fit(tests, p, a.png, truth=truth)
        print(f"wrote {a.png}")
    return 0 if math.isfinite(r.objective) else 1


def _cmd_report(a):
    from ..runreport import ReportError, is_run_file, report_run
    if is_run_file(a.file) and not (a.desired or a.measured or a.force):
        try:
            r = report_run(a.file, a.out, pdf=a.pdf)
        except ReportError as e:
            print(f"rths report: {e}", file=sys.stderr)
            return 2
        for k, v in r["facts"].items():
            print(f"{k}: {v}")
        print(f"wrote {r['png']}, {r['html']}" + (f" and {r['pdf']}" if r["pdf"] else "")
              + f" ({len(r['pngs'])} figures)")
        return 0
    from ..report import report_from_h5
    r = report_from_h5(a.file, a.out, desired=a.desired, measured=a.measured, force=a.force)
    for k, v in r["indices"].items():
        print(f"{k}: {v}")
    print(f"wrote {r['png']} and {r['html']}")
    return 0


def _triple(s):
    v = [float(x) for x in s.split(",")]
    if len(v) != 3:
        raise argparse.ArgumentTypeError("expected three comma-separated factors m,c,k")
    return v


def register(sub):
    g = sub.add_parser("gm", help="read a PEER .AT2 ground motion (scale, resample, export)",
                       description="Read a PEER NGA .AT2 record (both header layouts), print NPTS, DT, PGA; "
                                   "optionally scale and resample, and write t, acc (m/s^2) as CSV.")
    g.add_argument("file")
    g.add_argument("--pga", type=float, help="scale to this PGA (g)")
    g.add_argument("--scale", type=float, help="multiply by this factor")
    g.add_argument("--dt", type=float, help="resample to this step (s): linear interpolation, "
                                             "zero-phase anti-alias filter when downsampling")
    g.add_argument("--out", help="CSV output path")
    overwrite_opt(g)
    g.set_defaults(func=_cmd_gm)

    c = sub.add_parser("check", help="stability of the SDOF RTHS loop",
                       description="Poles of the discrete loop (integrator + compensator + actuator delay + "
                                   "experimental spring), margin = 1 - max|z|, critical delay by bisection. "
                                   "Exit status 4 when unstable.  With TEST.toml: the whole configured loop "
                                   "(MDOF numerical substructure and integrator, the actuator model, the "
                                   "compensator or LTI controller; exit 1 when a part is not modelled).")
    c.add_argument("test", nargs="?", help="TEST.toml: check the whole configured loop (MDOF numerical "
                                           "substructure, integrator, actuator model, compensator) instead")
    c.add_argument("--scheme", default="cr", help="cr, kr-alpha, mkr-alpha, newmark-explicit (default cr)")
    c.add_argument("--rho", type=float, default=1.0, help="rho_inf for KR-/MKR-alpha (default 1)")
    c.add_argument("--m", type=_q("kg"), default=1.0, help="mass (\"1000 kg\"; a number is kg; default 1)")
    c.add_argument("--k", type=_q("N/m"), help="stiffness (\"100 kN/m\"; a number is N/m)")
    c.add_argument("--c", type=_q("N*s/m"), help="damping (\"2 kN*s/m\"; default from --zeta)")
    c.add_argument("--period", type=_q("s"), help="natural period (\"0.5 s\"; instead of --k)")
    c.add_argument("--zeta", type=float, default=0.02, help="damping ratio (default 0.02)")
    c.add_argument("--dt", type=_q("s"), default=1 / 1024, help="integration step (\"1/1024 s\"; default)")
    c.add_argument("--k-exp-frac", type=float, default=1.0, help="experimental share of k, 0..1 (default 1)")
    c.add_argument("--c-exp-frac", type=float, default=0.0, help="experimental share of c, 0..1 (default 0)")
    c.add_argument("--est", type=_triple, default=[1.0, 1.0, 1.0], help="estimate factors m,c,k (default 1,1,1)")
    c.add_argument("--delay", type=_q("s"), default=0.0, help="actuator delay or lag time constant "
                   "(\"13 ms\"; a number is s)")
    c.add_argument("--actuator", choices=("delay", "lag"), default="delay")
    c.add_argument("--compensator", choices=("none", "ff", "mff"), default="none",
                   help="the test file's vocabulary (actuator.compensator.kind)")
    c.add_argument("--variant", choices=("lagrange", "taylor"), default="lagrange",
                   help="MFF form, as actuator.compensator.variant (default lagrange)")
    c.add_argument("--comp-delay", type=_q("s"), help="compensator's delay estimate (default: --delay)")
    c.add_argument("--tau-max", type=_q("s"), default=0.1, help="critical-delay search limit (default 0.1 s)")
    c.add_argument("--png", help="write a pole map")
    c.set_defaults(func=_cmd_check)

    d = sub.add_parser("damper-id", help="identify a Maxwell damper by PSO",
                       description="Identify K_D, C_D, alpha of the nonlinear Maxwell damper model from "
                                   "characterization tests (CSV t,u,force[,v]) or from synthetic seed-000 tests; "
                                   "print and write the equivalent Kelvin-Voigt K_eq, C_eq.")
    d.add_argument("--csv", nargs="+", help="test files (columns t, u, force in SI; optional v)")
    d.add_argument("--kd", type=float, default=15e6, help="synthetic: K_D, N/m (default 15e6)")
    d.add_argument("--cd", type=float, default=773e3, help="synthetic: C_D, N (s/m)^alpha (default 773e3)")
    d.add_argument("--alpha", type=float, default=0.4, help="synthetic: alpha (default 0.4)")
    d.add_argument("--noise", type=float, default=1e-3, help="synthetic: force noise rms / peak force")
    d.add_argument("--seed", type=int, default=0)
    d.add_argument("--particles", type=int, default=24)
    d.add_argument("--iters", type=int, default=80)
    d.add_argument("--linearize", choices=("secant", "tangent", "energy"), default="secant")
    d.add_argument("--v0", type=float, default=0.0127, help="linearization velocity, m/s (default 0.5 in/s)")
    d.add_argument("--u0", type=float, default=0.0762, help="energy linearization amplitude, m")
    d.add_argument("--omega", type=float, default=0.0, help="frequency of the KV equivalent, rad/s (default 0)")
    d.add_argument("--dof", type=int, default=0, help="DOF index written in the TOML fragment")
    d.add_argument("--toml", help="write the K_eq/C_eq TOML fragment here")
    d.add_argument("--png", help="write measured vs predicted force here")
    overwrite_opt(d)
    d.set_defaults(func=_cmd_damper_id)

    r = sub.add_parser("report", help="report of a run file (PNG, one self-contained HTML, optional PDF)",
                       description="Report of an rths run file: test name, final state, samples lost, "
                                   "software version, sensor noise, tick timing, and figures in engineering "
                                   "units (desired vs measured, tracking error and its FFT, synchronization "
                                   "subspace, hysteresis per actuator, ATS estimates, story drifts, tick "
                                   "duration histogram).  Other HDF5 files (or --desired/--measured/--force): "
                                   "the one-page summary of /channels/<name> datasets.")
    r.add_argument("file")
    r.add_argument("--out", help="output folder (default: beside the file)")
    r.add_argument("--desired", help="desired-displacement channel name")
    r.add_argument("--measured", help="measured-displacement channel name")
    r.add_argument("--force", help="force channel name")
    r.add_argument("--pdf", action="store_true", help="also write report.pdf (rths run files)")
    r.set_defaults(func=_cmd_report)
