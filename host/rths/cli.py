"""The `rths` command line.

Run subcommands (each has --help):
  rths compile TEST.toml OUT.blob   validate a test description, write the configuration blob
  rths sil TEST.toml [-o RUN.h5]    lockstep SIL run (firmware tick + emulator), run file
  rths run TEST.toml [-o RUN.h5]    the whole real-time run on rths-target: check, upload,
                                    load, arm, start, gather (progress on stderr), report
  rths upload|load|arm|start|stop|hold|abort|reset|disarm|status|record
                                    single steps against a running target

Exit codes (every subcommand): 0 ok, 1 rejected or failed (an unstable test without
--force, a command the target refused, a run that did not end DONE with every sample),
2 usage error or invalid test file, 3 target timeout (no heartbeat / no answer).

Analysis subcommands (each has --help):
  rths gm FILE        read a PEER .AT2 record; scale, resample, export CSV
  rths check          stability of the SDOF RTHS loop (poles, margin, critical delay)
  rths damper-id      identify a Maxwell damper (K_D, C_D, alpha) by PSO; KV equivalents
  rths report RUN.h5  one-page summary (PNG + HTML) of a run file
"""
import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from . import __version__


def _cmd_gm(a):
    import numpy as np
    from . import groundmotion as gm
    rec = gm.read_at2(a.file)
    if a.dt is not None:            # resample first, so a target PGA holds on the new grid
        rec = rec.resampled(a.dt)
    if a.scale is not None:
        rec = rec.scaled(a.scale)
    if a.pga is not None:
        rec = rec.scaled_to_pga(a.pga)
    print(f"{rec.name}: NPTS={rec.npts} DT={rec.dt:.6g} s duration={rec.duration:.3f} s "
          f"PGA={rec.pga_g:.6f} g ({rec.pga:.4f} m/s^2)")
    if a.out:
        np.savetxt(a.out, np.stack([rec.t, rec.acc], 1), delimiter=",", header="t_s,acc_m_s2",
                   comments="", fmt="%.9g")
        print(f"wrote {a.out}")
    return 0


def _cmd_check(a):
    import math
    from . import stability as st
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
    L = st.Loop(sch, m, c, k, a.dt, k_exp=a.k_exp_frac * k, c_exp=a.c_exp_frac * c,
                m_est=fm * m, c_est=fc * c, k_est=fk * k, delay=a.delay, actuator=a.actuator,
                compensator=a.compensator, comp_delay=a.comp_delay)
    rho = st.spectral_radius(L)
    tc = st.critical_delay(L, tau_max=a.tau_max)
    print(f"scheme {sch.name}: m={m:.6g} kg c={c:.6g} N s/m k={k:.6g} N/m dt={a.dt:.6g} s "
          f"Omega={math.sqrt(k / m) * a.dt:.4g}")
    print(f"delay {1000 * a.delay:.3f} ms ({a.actuator}), compensator {a.compensator}: "
          f"max|z| = {rho:.9f}, margin = {1 - rho:+.3e} -> {'STABLE' if rho < 1 else 'UNSTABLE'}")
    print(f"critical delay: {'> %.1f ms' % (1000 * a.tau_max) if math.isinf(tc) else '%.4f ms' % (1000 * tc)}")
    if a.png:
        from .plots import pole_map
        pole_map(st.poles(L), a.png, title=f"{sch.name}, delay {1000 * a.delay:.2f} ms")
        print(f"wrote {a.png}")
    return 0 if rho < 1 else 1


def _cmd_damper_id(a):
    import math
    import time
    from . import damper_id as di
    from . import maxwell as mx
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
    from .report import report_from_h5
    r = report_from_h5(a.file, a.out, desired=a.desired, measured=a.measured, force=a.force)
    for k, v in r["indices"].items():
        print(f"{k}: {v}")
    print(f"wrote {r['png']} and {r['html']}")
    return 0


# ---- run subcommands ---------------------------------------------------------------------
EXIT_OK, EXIT_FAIL, EXIT_USAGE, EXIT_TIMEOUT = 0, 1, 2, 3
DEFAULT_URL = "udpm://239.255.76.67:7667?ttl=0"
RUNNING = 3


def _link_errors():
    from .link import LinkError
    return (LinkError,)


def _link_exit(e) -> int:
    from .link import CommandError, TargetTimeout, UploadError
    if isinstance(e, TargetTimeout):
        print(f"rths: target timeout: {e}", file=sys.stderr)
        return EXIT_TIMEOUT
    if isinstance(e, CommandError):
        a = e.ack
        print(f"rths: {a.cmd_name} refused: code {a.code} ({a.message}), state {a.state_name}",
              file=sys.stderr)
    elif isinstance(e, UploadError):
        print(f"rths: upload rejected: code {e.code} ({e.message})", file=sys.stderr)
    else:
        print(f"rths: link error: {e}", file=sys.stderr)
    return EXIT_FAIL


def _parse_sets(sets):
    """--set KEY=VALUE -> override ops (VALUE is a TOML value; a bare word is a string)."""
    import tomllib
    from . import testdesc
    ops = []
    for item in sets or []:
        key, eq, value = item.partition("=")
        if not eq or not key.strip():
            raise testdesc.TestFileError(f"--set {item!r}: expected KEY=VALUE, e.g. "
                                         f"test.duration='\"20 s\"' or safety.overrun_budget=100")
        try:
            v = tomllib.loads(f"v = {value}")["v"]
        except tomllib.TOMLDecodeError:
            v = value
        ops.append(["set", key.strip(), v])
    return ops


def _load_test(path, sets=None):
    """(TestDesc, blob, toml text); TestFileError (exit 2) when invalid.  `sets`: --set
    KEY=VALUE overrides applied to the file's keys before validation (recorded in the
    text kept in the run file)."""
    import tomllib
    from . import testdesc
    from .blob import BlobError
    text = Path(path).read_text() if Path(path).exists() else None
    ops = _parse_sets(sets)
    if not ops:
        desc = testdesc.load(path)
    else:
        from .sweep import SweepError, apply_overrides
        try:
            data = apply_overrides(tomllib.loads(text), ops)
        except SweepError as e:
            raise testdesc.TestFileError(str(e)) from None
        desc = testdesc.parse(data, Path(path).resolve())
        text += "\n# rths --set overrides applied to this file:\n" + "".join(
            f"#   {k} = {v!r}\n" for _, k, v in ops)
    try:
        blob = testdesc.compile_blob(desc)
    except BlobError as e:
        raise testdesc.TestFileError(f"{path}: {e}") from None
    return desc, blob, text


def run_ticks(desc) -> int:
    """Ticks of the run: the first n with n dt >= duration (exec.c)."""
    return int(math.ceil(desc.duration * desc.rate_hz - 1e-9))


def expected_running(desc) -> int:
    """RUNNING samples of a complete run: every run tick but the last (which is DONE)."""
    return run_ticks(desc) - 1


def stability_check(desc):
    """(verdict, text): verdict True stable, False unstable, None not checked.  Only an
    SDOF the stability module models: one DOF, one actuator from the ground, linear
    numerical elements, an emulated MSD specimen (or none: then the estimate k_est is the
    specimen), a delay_lag emulated actuator with a pure delay or a first-order lag,
    compensator none/ff/mff, an integrator of rths.stability."""
    from . import stability as st
    why = None
    a = desc.actuators[0] if desc.actuators else None
    if desc.n != 1 or len(desc.actuators) != 1:
        why = f"{desc.n} DOFs, {len(desc.actuators)} actuators (the check models an SDOF with one actuator)"
    elif any(e["type"] != "linear" for e in desc.elements):
        why = "nonlinear numerical elements"
    elif a["dof_i"] >= 0 and a["dof_j"] >= 0:
        why = "actuator between two DOFs"
    if why is None:
        comp = a["compensator"].get("kind", "none")
        variant = a["compensator"].get("variant", "lagrange")
        comp_map = {"none": "none", "ff": "ff", "mff": "lagrange2" if variant == "lagrange" else "mff"}
        if comp not in comp_map:
            why = f"compensator {comp}"
        elif desc.integrator["kind"] not in ("cr", "kr-alpha", "mkr-alpha", "newmark-explicit"):
            why = f"integrator {desc.integrator['kind']}"
    k_exp = c_exp = 0.0
    delay, act = 0.0, "delay"
    if why is None:
        emu = desc.emulator or {}
        ea = (emu.get("actuator") or [{}])[0] if emu else None
        from .units import si
        if ea is None:
            k_exp = a["k_est"]
            c_exp = a["c_est"]
            why = None if a["k_est"] > 0 else "no emulator and no k_est: the specimen is unknown"
        else:
            model = ea.get("model", "delay_lag")
            spec = ea.get("specimen", {"model": "none"})
            if model != "delay_lag":
                why = f"emulated actuator model {model}"
            elif spec.get("model", "none") not in ("msd", "none") or spec.get("toggle_c0"):
                why = f"specimen {spec.get('model')}" + (" with a toggle damper" if spec.get("toggle_c0") else "")
            elif float(si(spec.get("m", 0), "kg")) != 0.0:
                why = "specimen mass"
            else:
                k_exp = si(spec.get("k", 0), "N/m")
                c_exp = si(spec.get("c", 0), "N*s/m")
                d = si(ea.get("delay", 0), "s")
                order = int(ea.get("order", 1))
                lag = si(ea.get("lag", "5 ms" if order == 1 else 0), "s")
                if order == 2:
                    why = "second-order actuator dynamics"
                elif order == 0 or lag == 0:
                    delay, act = d, "delay"
                elif d == 0 and order == 1:
                    delay, act = lag, "lag"
                else:
                    why = "delay and lag together"
    if why is not None:
        return None, f"stability: not checked ({why})"
    m = float(desc.M[0, 0])
    k_num = float(desc.K[0, 0]) + sum(e["params"][0] for e in desc.elements)
    c_num = sum(e["params"][1] for e in desc.elements)
    if desc.damping["kind"] == "rayleigh":
        k_tot = k_num + a["k_est"]
        c_num += 2 * desc.damping["zeta"] * math.sqrt(k_tot * m) if k_tot > 0 else 0.0
    k, c = k_num + k_exp, c_num + c_exp
    sch = st.scheme_from_name(desc.integrator["kind"], desc.integrator["rho_inf"])
    cd = a["compensator"].get("delay")
    comp_delay = None
    if cd is not None:
        from .units import si
        comp_delay = si(cd, "s")
    L = st.Loop(sch, m, c, k, desc.dt, k_exp=k_exp, c_exp=c_exp, k_est=k_num + a["k_est"],
                c_est=c_num + a["c_est"], delay=delay, actuator=act,
                compensator=comp_map[comp], comp_delay=comp_delay)
    rho = st.spectral_radius(L)
    ok = st.is_stable(L)  # max|z| <= 1 + 1e-9: an undamped loop on the unit circle is stable
    return ok, (f"stability: SDOF m={m:.4g} kg k={k:.4g} N/m, {act} {1000 * delay:.2f} ms, "
                f"compensator {comp}: max|z| = {rho:.6f} -> {'STABLE' if ok else 'UNSTABLE'}")


def run_summary(desc, data: dict, *, lost: int = 0, gaps=(), duplicates: int = 0,
                final_state: str = "", fault: int = 0) -> dict:
    """The figures of a run: samples, NPE/RMS (act0, RUNNING samples), peak drifts."""
    from . import indices as ix
    run = np.asarray(data["state"]) == RUNNING
    s = {"samples_expected": expected_running(desc), "samples_received": int(run.sum()),
         "samples_total": int(len(data["state"])), "samples_lost": int(lost),
         "gaps": [list(map(int, g)) for g in gaps], "duplicates": int(duplicates),
         "final_state": final_state, "fault": int(fault), "duration_s": desc.duration,
         "rate_hz": desc.rate_hz}
    if run.sum() > 1 and np.max(np.abs(data["act0.target"][run])) > 0:
        s["NPE_pct"] = ix.npe(data["act0.target"][run], data["act0.disp"][run])
        s["RMS_pct"] = ix.rms(data["act0.target"][run], data["act0.disp"][run])
    mon = list(desc.monitor)
    if run.any() and mon:
        u = [np.asarray(data[f"mon{j}"])[run] for j in range(len(mon))]
        peaks, labels = [], []
        for j, dof in enumerate(mon):
            below = mon.index(dof - 1) if dof - 1 in mon else None
            if dof == 0:
                d, lab = u[j], f"story 1 (DOF 1)"
            elif below is not None:
                d, lab = u[j] - u[below], f"story {dof + 1} (DOF {dof + 1} - DOF {dof})"
            else:
                d, lab = u[j], f"DOF {dof + 1} (displacement)"
            peaks.append(float(np.max(np.abs(d))))
            labels.append(lab)
        s["peak_drift_m"] = peaks
        s["peak_drift_labels"] = labels
    return s


def print_summary(s: dict, out=None) -> None:
    out = out or sys.stdout
    p = lambda *x: print(*x, file=out)  # noqa: E731
    p(f"samples: expected {s['samples_expected']}, received {s['samples_received']} (RUNNING), "
      f"lost {s['samples_lost']}" + (f" in gaps {s['gaps'][:5]}" if s["gaps"] else ""))
    p(f"final state {s['final_state']}, fault {s['fault']}")
    if "NPE_pct" in s:
        p(f"tracking (act0, target vs measured): NPE {s['NPE_pct']:.3f} %, RMS {s['RMS_pct']:.3f} %")
    for lab, v in zip(s.get("peak_drift_labels", []), s.get("peak_drift_m", [])):
        p(f"peak drift {lab}: {1000 * v:.2f} mm")


def _plots(data: dict, out_dir, title: str) -> list:
    from . import plots
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    run = np.asarray(data["state"]) == RUNNING
    t = np.asarray(data["t"])[run]
    xd, xm, f = (np.asarray(data[k])[run] for k in ("act0.target", "act0.disp", "act0.force"))
    paths = [out / "desired_vs_measured.png", out / "tracking_error.png", out / "hysteresis.png"]
    plots.desired_vs_measured(t, xd, xm, paths[0], title=f"{title}: desired vs measured")
    plots.tracking_error(t, xd, xm, paths[1], title=f"{title}: tracking error")
    plots.hysteresis(xm, f, paths[2], title=f"{title}: first story (experimental)")
    return paths


def _cmd_compile(a):
    desc, blob, _ = _load_test(a.test, a.set)
    Path(a.out).write_bytes(blob)
    print(f"{a.test}: {desc.n} DOFs, {len(desc.actuators)} actuator(s), {desc.rate_hz:g} Hz, "
          f"{desc.duration:g} s -> {a.out} ({len(blob)} bytes, config id "
          f"{int.from_bytes(blob[16:20], 'little'):08x})")
    return EXIT_OK


def _default_out(test, kind):
    return Path("runs") / f"{Path(test).stem}-{kind}-{time.strftime('%Y%m%d-%H%M%S')}.h5"


def _cmd_sil(a):
    from . import runfile, sil
    desc, blob, text = _load_test(a.test, a.set)
    t0 = time.perf_counter()
    out = sil.run_blob(blob, duration_hint=desc.duration + 60.0)
    secs = time.perf_counter() - t0
    data = {k: v for k, v in out.items() if isinstance(v, np.ndarray)}
    data["seq"] = np.arange(len(data["state"]), dtype=np.int64)
    s = run_summary(desc, data, final_state=out["final_state"],
                    fault=int(data["fault"][-1]) if len(data["fault"]) else 0)
    s["wall_s"] = secs
    print(f"SIL run of {a.test}: {secs:.2f} s wall for {desc.duration:g} s")
    print_summary(s)
    path = Path(a.output) if a.output else _default_out(a.test, "sil")
    runfile.write(path, data, toml_text=text, blob=blob, summary=s, mat=a.mat,
                  attrs={"kind": "sil", "test_name": desc.name, "rate_hz": desc.rate_hz})
    print(f"wrote {path}" + (f" and {path.with_suffix('.mat')}" if a.mat else ""))
    if a.plots:
        for p in _plots(data, a.plots, desc.name):
            print(f"wrote {p}")
    return EXIT_OK if s["final_state"] == "DONE" and s["samples_received"] == s["samples_expected"] else EXIT_FAIL


def _target(a, timeout=None):
    from .link import Target
    t = Target(a.lcm_url)
    try:
        t.status(timeout=timeout if timeout is not None else a.timeout)
    except BaseException:
        t.close()
        raise
    return t


def _gather(t, desc, expected, quiet=False, timeout=None):
    """Progress until a heartbeat reports DONE/HOLD/ABORTED; then wait for the tail."""
    from .link import TargetTimeout
    from .progress import LiveTelemetry, Progress
    live = LiveTelemetry(t)
    bar = None if quiet else Progress(expected)
    deadline = time.monotonic() + (timeout if timeout else desc.duration * 3 + 60)
    st = None
    try:
        while True:
            st = t.status()  # TargetTimeout after heartbeat_timeout without a heartbeat
            live.poll()
            if bar:
                bar.update(live.running, live.rms_pct, st.state_name)
            if st.state_name in ("DONE", "HOLD", "ABORTED"):
                break
            if time.monotonic() > deadline:
                raise TargetTimeout(f"run not finished after {deadline:.0f} s (state {st.state_name})")
        # the tail: wait until every sample produced so far arrived (bounded)
        end_seq = st.telem_seq
        t_end = time.monotonic() + 3.0
        while time.monotonic() < t_end:
            time.sleep(0.05)
            live.poll()
            with t._cv:
                last = max((b[0] + b[1] for b in (t._rec or [])), default=0)
            if last >= end_seq:
                break
        time.sleep(0.1)
        live.poll()
        if bar:
            bar.update(live.running, live.rms_pct, st.state_name, force=True)
    finally:
        if bar:
            bar.close()
    return st


def _cmd_run(a):
    from . import runfile
    from .link import TargetTimeout
    desc, blob, text = _load_test(a.test, a.set)
    verdict, msg = stability_check(desc)
    print(msg)
    if verdict is False and not a.force:
        print("rths run: refusing a test predicted unstable (--force to run it anyway)", file=sys.stderr)
        return EXIT_FAIL
    t = _target(a)
    try:
        st = t.status()
        if abs(st.rate_hz - desc.rate_hz) > 1e-6 * desc.rate_hz:
            print(f"rths run: the target ticks at {st.rate_hz:g} Hz, the test needs {desc.rate_hz:g} Hz "
                  f"(rths-target --rate {desc.rate_hz:g})", file=sys.stderr)
            return EXIT_FAIL
        if st.state_name in ("ARMED", "RUNNING"):
            print(f"rths run: the target is {st.state_name}: stop it first (rths stop / rths hold)",
                  file=sys.stderr)
            return EXIT_FAIL
        up = t.upload(blob)
        print(f"uploaded {len(blob)} bytes in {up.chunks} chunk(s), {up.seconds:.2f} s "
              f"(config id {up.config_id:08x}), resent {up.resent}")
        t.load()
        st0 = t.status()
        t.start_recording()
        interrupted = False
        lost_target = None
        try:
            t.arm_and_start()
            print(f"running {desc.name}: {desc.duration:g} s at {desc.rate_hz:g} Hz", file=sys.stderr)
            try:
                st = _gather(t, desc, expected_running(desc), quiet=a.quiet)
            except KeyboardInterrupt:
                interrupted = True
                print("\nrths run: interrupted: HOLD", file=sys.stderr)
                t.request("hold", check=False)
                st = t.wait_state("HOLD", "DONE", "ABORTED", timeout=5.0)
                time.sleep(0.5)
            except TargetTimeout as e:       # the target went silent mid-run: keep what arrived
                lost_target = e
                st = t.last_status
        finally:
            rec = t.stop_recording()
        st1 = t.last_status
    finally:
        t.close()
    if lost_target is not None:
        print(f"rths run: target timeout during the run ({lost_target}); writing what was received",
              file=sys.stderr)
    data = {name: rec.column(name) for name in rec.channels}
    data["seq"] = rec.seq
    fault = max((int(x) for x in data["fault"]), default=0) if len(rec) else 0
    s = run_summary(desc, data, lost=rec.lost, gaps=rec.gaps, duplicates=rec.duplicates,
                    final_state=("TARGET_TIMEOUT" if lost_target is not None else st.state_name),
                    fault=fault)
    keys = ("overruns", "worst_wake_ns", "mean_wake_ns", "worst_tick_ns", "mean_tick_ns",
            "stale_reads", "telem_dropped", "hal_errors", "rt_fifo", "rt_mlock", "io")
    s["target_status"] = {k: getattr(st1, k) for k in keys} if st1 else {}
    if st1 and st0:
        s["target_status"]["overruns_during_run"] = st1.overruns - st0.overruns
        s["target_status"]["stale_reads_during_run"] = st1.stale_reads - st0.stale_reads
    print_summary(s)
    if st1:
        print(f"target: overruns {st1.overruns}, wake-up worst {st1.worst_wake_ns / 1000:.0f} us "
              f"mean {st1.mean_wake_ns / 1000:.1f} us, tick worst {st1.worst_tick_ns / 1000:.1f} us, "
              f"stale reads {st1.stale_reads}, telemetry dropped {st1.telem_dropped}")
    path = Path(a.output) if a.output else _default_out(a.test, "run")
    runfile.write(path, data, toml_text=text, blob=blob, summary=s, mat=a.mat,
                  attrs={"kind": "run", "test_name": desc.name, "rate_hz": desc.rate_hz,
                         "lcm_url": a.lcm_url})
    print(f"wrote {path}" + (f" and {path.with_suffix('.mat')}" if a.mat else ""))
    if a.plots and s["samples_received"] > 1:
        for p in _plots(data, a.plots, desc.name):
            print(f"wrote {p}")
    if lost_target is not None:
        return EXIT_TIMEOUT
    ok = (not interrupted and st.state_name == "DONE" and s["samples_lost"] == 0
          and s["samples_received"] == s["samples_expected"])
    return EXIT_OK if ok else EXIT_FAIL


def _cmd_upload(a):
    if a.file.endswith(".toml"):
        _, blob, _ = _load_test(a.file, a.set)
    else:
        blob = Path(a.file).read_bytes()
    t = _target(a)
    try:
        up = t.upload(blob)
        print(f"uploaded {len(blob)} bytes: {up.chunks} chunk(s), resent {up.resent}, "
              f"{up.seconds:.2f} s, config id {up.config_id:08x} (staged)")
        if a.load:
            ack = t.load()
            print(f"LOAD: state {ack.state_name}")
    finally:
        t.close()
    return EXIT_OK


def _cmd_simple(a):
    t = _target(a)
    try:
        if a.cmd == "start" and a.arm:
            ack = t.arm_and_start()
        elif a.cmd == "start" and not a.no_wait:
            deadline = time.monotonic() + 30
            while True:  # START is refused (701) while the arm ramp runs: retried
                ack = t.request("start", check=False)
                if ack.ok or ack.state_name != "ARMED" or time.monotonic() > deadline:
                    break
                time.sleep(0.02)
        else:
            ack = t.request(a.cmd, check=False)
        print(f"{ack.cmd_name}: code {ack.code} ({ack.message}), state {ack.state_name}")
        return EXIT_OK if ack.ok else EXIT_FAIL
    finally:
        t.close()


def _cmd_status(a):
    t = _target(a)
    try:
        st = t.status()
    finally:
        t.close()
    d = st.as_dict()
    if a.json:
        print(json.dumps(d))
    else:
        for k, v in d.items():
            print(f"{k}: {v}")
    return EXIT_OK


def _cmd_record(a):
    from . import runfile
    t = _target(a)
    try:
        t.start_recording()
        if a.seconds:
            time.sleep(a.seconds)
            st = t.status()
        else:
            st = t.wait_state(*a.until.split(","), timeout=a.max_seconds)
            time.sleep(0.3)
        rec = t.stop_recording()
    finally:
        t.close()
    data = {name: rec.column(name) for name in rec.channels}
    data["seq"] = rec.seq
    s = {"samples_total": len(rec), "samples_lost": rec.lost, "gaps": [list(g) for g in rec.gaps],
         "duplicates": rec.duplicates, "final_state": st.state_name,
         "samples_received": int((np.asarray(data["state"]) == RUNNING).sum()) if len(rec) else 0}
    print(f"recorded {len(rec)} samples, lost {rec.lost}, state {st.state_name}")
    runfile.write(a.output, data, summary=s, mat=a.mat,
                  attrs={"kind": "record", "rate_hz": st.rate_hz, "lcm_url": a.lcm_url})
    print(f"wrote {a.output}")
    return EXIT_OK if rec.lost == 0 else EXIT_FAIL


def _add_run_parsers(sub):
    def link_opts(p):
        p.add_argument("--lcm-url", default=DEFAULT_URL, help=f"LCM provider (default {DEFAULT_URL})")
        p.add_argument("--timeout", type=float, default=3.0,
                       help="seconds to wait for the target's first heartbeat (default 3); exit 3 then")

    epi = "exit codes: 0 ok, 1 rejected/failed, 2 usage or invalid test file, 3 target timeout"

    def set_opt(p):
        p.add_argument("--set", action="append", metavar="KEY=VALUE",
                       help="override a key of the test file (dotted path, TOML value), e.g. "
                            "--set 'test.duration=\"20 s\"' --set safety.overrun_budget=100; repeatable")
    c = sub.add_parser("compile", help="validate a test description and write its blob", epilog=epi,
                       description="Read TEST.toml (units checked, every key validated) and write the "
                                   "configuration blob the target and the SIL runner consume.")
    c.add_argument("test")
    c.add_argument("out")
    set_opt(c)
    c.set_defaults(func=_cmd_compile)

    s = sub.add_parser("sil", help="lockstep SIL run -> run file", epilog=epi,
                       description="Run the test on the lockstep SIL runner (the firmware tick and the "
                                   "emulator of [emulator] in one process, deterministic) and write a run "
                                   "file of the same format as a real run.")
    s.add_argument("test")
    set_opt(s)
    s.add_argument("-o", "--output", help="run file (default runs/<test>-sil-<time>.h5)")
    s.add_argument("--mat", action="store_true", help="also write a MATLAB .mat beside it")
    s.add_argument("--plots", metavar="DIR", help="write PNG plots here")
    s.set_defaults(func=_cmd_sil)

    r = sub.add_parser("run", help="run a test on rths-target (real time)", epilog=epi,
                       description="Validate, check stability (refuses a test predicted unstable unless "
                                   "--force), upload, load, arm, start, gather the telemetry with a progress "
                                   "bar on stderr, report NPE/RMS, peak drifts and samples expected/received/"
                                   "lost, write the run file.  Exit 1 when the run did not end DONE with "
                                   "every sample.")
    r.add_argument("test")
    set_opt(r)
    link_opts(r)
    r.add_argument("-o", "--output", help="run file (default runs/<test>-run-<time>.h5)")
    r.add_argument("--mat", action="store_true", help="also write a MATLAB .mat beside it")
    r.add_argument("--plots", metavar="DIR", help="write PNG plots here")
    r.add_argument("--force", action="store_true", help="run a test predicted unstable")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=_cmd_run)

    u = sub.add_parser("upload", help="upload a test (TOML) or blob to the target (staged)", epilog=epi)
    u.add_argument("file", help="TEST.toml or a blob file")
    set_opt(u)
    u.add_argument("--load", action="store_true", help="LOAD it after the upload")
    link_opts(u)
    u.set_defaults(func=_cmd_upload)

    for name, hlp in (("load", "activate the staged configuration"),
                      ("arm", "ARM: ramp to the initial command"),
                      ("start", "START the run (retried while the arm ramp runs)"),
                      ("stop", "STOP a running test (-> DONE)"),
                      ("hold", "HOLD: ramp to the measured position and stay"),
                      ("abort", "ABORT"), ("reset", "RESET (-> CONFIGURED)"),
                      ("disarm", "DISARM (ARMED -> CONFIGURED)")):
        p = sub.add_parser(name, help=hlp, description=hlp + ".", epilog=epi)
        link_opts(p)
        if name == "start":
            p.add_argument("--arm", action="store_true", help="ARM first")
            p.add_argument("--no-wait", action="store_true", help="one START, no retry")
        p.set_defaults(func=_cmd_simple, cmd=name)

    st = sub.add_parser("status", help="the target's latest heartbeat", epilog=epi)
    link_opts(st)
    st.add_argument("--json", action="store_true")
    st.set_defaults(func=_cmd_status)

    rc = sub.add_parser("record", help="record telemetry into a run file", epilog=epi,
                        description="Record the target's telemetry for --seconds, or until a state in "
                                    "--until, into a run file (no configuration in it).")
    rc.add_argument("-o", "--output", required=True)
    rc.add_argument("--seconds", type=float, help="record this long")
    rc.add_argument("--until", default="DONE,HOLD,ABORTED", help="states that end the recording")
    rc.add_argument("--max-seconds", type=float, default=600.0)
    rc.add_argument("--mat", action="store_true")
    link_opts(rc)
    rc.set_defaults(func=_cmd_record)


def _triple(s):
    v = [float(x) for x in s.split(",")]
    if len(v) != 3:
        raise argparse.ArgumentTypeError("expected three comma-separated factors m,c,k")
    return v


def build_parser():
    p = argparse.ArgumentParser(prog="rths", description="RTHS controller host tools",
                                epilog="exit codes of the run subcommands: 0 ok, 1 rejected/failed, "
                                       "2 usage or invalid test file, 3 target timeout")
    p.add_argument("--version", action="version", version=f"rths {__version__}")
    sub = p.add_subparsers(dest="cmd", metavar="COMMAND")

    g = sub.add_parser("gm", help="read a PEER .AT2 ground motion (scale, resample, export)",
                       description="Read a PEER NGA .AT2 record (both header layouts), print NPTS, DT, PGA; "
                                   "optionally scale and resample, and write t, acc (m/s^2) as CSV.")
    g.add_argument("file")
    g.add_argument("--pga", type=float, help="scale to this PGA (g)")
    g.add_argument("--scale", type=float, help="multiply by this factor")
    g.add_argument("--dt", type=float, help="resample to this step (s): linear interpolation, "
                                             "zero-phase anti-alias filter when downsampling")
    g.add_argument("--out", help="CSV output path")
    g.set_defaults(func=_cmd_gm)

    c = sub.add_parser("check", help="stability of the SDOF RTHS loop",
                       description="Poles of the discrete loop (integrator + compensator + actuator delay + "
                                   "experimental spring), margin = 1 - max|z|, critical delay by bisection. "
                                   "Exit status 1 when unstable.")
    c.add_argument("--scheme", default="cr", help="cr, kr-alpha, mkr-alpha, newmark-explicit (default cr)")
    c.add_argument("--rho", type=float, default=1.0, help="rho_inf for KR-/MKR-alpha (default 1)")
    c.add_argument("--m", type=float, default=1.0, help="mass, kg (default 1)")
    c.add_argument("--k", type=float, help="stiffness, N/m")
    c.add_argument("--c", type=float, help="damping, N s/m (default from --zeta)")
    c.add_argument("--period", type=float, help="natural period, s (instead of --k)")
    c.add_argument("--zeta", type=float, default=0.02, help="damping ratio (default 0.02)")
    c.add_argument("--dt", type=float, default=1 / 1024, help="integration step, s (default 1/1024)")
    c.add_argument("--k-exp-frac", type=float, default=1.0, help="experimental share of k, 0..1 (default 1)")
    c.add_argument("--c-exp-frac", type=float, default=0.0, help="experimental share of c, 0..1 (default 0)")
    c.add_argument("--est", type=_triple, default=[1.0, 1.0, 1.0], help="estimate factors m,c,k (default 1,1,1)")
    c.add_argument("--delay", type=float, default=0.0, help="actuator delay or lag time constant, s")
    c.add_argument("--actuator", choices=("delay", "lag"), default="delay")
    c.add_argument("--compensator", choices=("none", "ff", "mff", "lagrange2"), default="none")
    c.add_argument("--comp-delay", type=float, help="compensator's delay estimate, s (default: --delay)")
    c.add_argument("--tau-max", type=float, default=0.1, help="critical-delay search limit, s")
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
    d.set_defaults(func=_cmd_damper_id)

    r = sub.add_parser("report", help="one-page summary of a run file",
                       description="Read /channels/<name> datasets of an HDF5 run file and write a PNG + HTML summary.")
    r.add_argument("file")
    r.add_argument("--out", help="output folder (default: beside the file)")
    r.add_argument("--desired", help="desired-displacement channel name")
    r.add_argument("--measured", help="measured-displacement channel name")
    r.add_argument("--force", help="force channel name")
    r.set_defaults(func=_cmd_report)
    from .keys import add_key_commands  # `rths key new|install|show` (docs/security.md)
    add_key_commands(sub)
    from .sweep_cli import add_sweep_command
    add_sweep_command(sub)
    from .opensees_cli import add_import_command  # `rths import-opensees` (docs/fe.md)
    add_import_command(sub)
    _add_run_parsers(sub)
    return p


def main(argv=None):
    from .testdesc import TestFileError
    p = build_parser()
    a = p.parse_args(argv)
    if getattr(a, "func", None) is None:
        p.print_help()
        return 0
    try:
        return a.func(a)
    except TestFileError as e:              # an invalid test file: the message names the key
        print(f"rths: {e}", file=sys.stderr)
        return EXIT_USAGE
    except _link_errors() as e:
        return _link_exit(e)
    except KeyboardInterrupt:
        print("rths: interrupted", file=sys.stderr)
        return EXIT_FAIL


if __name__ == "__main__":
    sys.exit(main())
