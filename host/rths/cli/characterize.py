"""`rths characterize TEST.toml` and the MDOF `rths check TEST.toml` (the characterize
command group of the CLI; the MDOF check is also the pre-run check of rths.preflight).

    rths characterize TEST.toml [--excitation sweep|noise|seed001] [--tune mff|ff|states|ats]
                      [--grid 16:24:0.5] [--toml OUT.toml] [--png OUT.png] [--json OUT.json]
    rths check TEST.toml            closed-loop eigenvalues of the whole configured loop
"""
from __future__ import annotations

import math
import sys
from pathlib import Path


def _grid(s: str):
    a, b, st = (float(x) for x in s.split(":"))
    n = int(math.floor((b - a) / st + 1e-9)) + 1
    return [round((a + i * st) * 1e-3, 12) for i in range(n)]


def _cmd_characterize(a):
    import json
    import tomllib

    import numpy as np
    from .. import characterize as ch
    from .. import testdesc
    from ..testdesc import TestFileError
    p = Path(a.test)
    if not p.exists():
        raise TestFileError(f"{p}: file not found")
    try:
        raw = tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as e:
        raise TestFileError(f"{p}: not valid TOML ({e})") from None
    desc = testdesc.parse(raw, p.resolve())          # validates the file first
    if desc.emulator is None and not a.target:
        raise TestFileError(f"{p}: no [emulator] section: characterize drives the emulated actuator "
                            f"(or give --target to drive the real one)")
    runner = ch.run_sil
    if a.target:
        from ..characterize_target import runner_for
        runner = runner_for(a)
    fs = desc.rate_hz
    if a.excitation in ("sweep", "noise"):
        x = ch.excitation(a.excitation, ch.TABLE_FS, a.duration, a.amplitude, a.f0, a.f1, seed=a.seed)
        if a.excitation == "sweep":
            x = np.concatenate([x, np.zeros(int(2 * ch.TABLE_FS))])
        r = ch.driver_raw(raw, x, tick_hz=fs)
        out, _ = runner(r, p.resolve(), None)
    else:
        out, _ = runner(ch.open_loop_raw(raw), p.resolve(), None)
    if out["final_state"] != "DONE":
        print(f"rths characterize: the open-loop run ended {out['final_state']} (fault {int(out['fault'][-1])})",
              file=sys.stderr)
        return 1
    c, y = ch.io_pairs(out)
    F = ch.frf(c, y, fs, method="fft" if a.excitation == "sweep" else "h1")
    s = ch.summary(F, c, y)
    f1 = ch.first_mode_hz(desc)
    s["first_mode_hz"] = f1
    s["delay_at_mode_s"] = float(F.equivalent_delay(f1))
    print(f"equivalent delay at the structure's first mode ({f1:.3f} Hz): {1e3 * s['delay_at_mode_s']:.3f} ms")
    print(f"open loop ({a.excitation}, {c.size / fs:.1f} s): FEI amplitude {s['fei_amplitude']:.4f}, "
          f"delay {1e3 * s['fei_delay_s']:.3f} ms at f_eq {s['fei_f_eq_hz']:.2f} Hz")
    print("   f (Hz)   |H|     eq. delay (ms)  group delay (ms)  coherence")
    for f, m, d, g, co in zip(s["f_hz"], s["magnitude"], s["equivalent_delay_s"], s["group_delay_s"], s["coherence"]):
        print(f"  {f:6.2f}  {m:7.4f}  {1e3 * d:10.3f}      {1e3 * g:10.3f}       {co:.4f}")
    G = ch.fit_tf(F, a.nb, a.na, fmin=max(a.f0, 0.2), fmax=min(a.f1, 40.0))
    num = np.squeeze(G.num[0][0]).tolist()
    den = np.squeeze(G.den[0][0]).tolist()
    print(f"fit (Sanathanan-Koerner, {a.nb}/{a.na}): num {num} den {den}")
    a0, a1, a2 = ch.inverse_taylor(G)
    print(f"inverse of the fit at s = 0 (ATS initial values): a0 {a0:.5f}, a1 {1e3 * a1:.3f} ms, a2 {a2:.4e} s^2")
    result = {"summary": s, "fit": {"num": num, "den": den}, "ats_initial": [a0, a1, a2]}
    tuning = None
    if a.tune:
        kind = a.tune
        if kind == "ats":
            grid = _grid(a.grid) if a.grid else [round(a1 + d * 1e-3, 12) for d in range(-10, 11, 2) if a1 + d * 1e-3 > 0]
            make = lambda v: ({"kind": "ats"}, {"expected_delay": f"{1e3 * v:.6f} ms"})  # noqa: E731
        else:
            d0 = s["delay_at_mode_s"]
            grid = _grid(a.grid) if a.grid else [round(max(0.0, d0 + d * 1e-3), 12) for d in range(-10, 7)]
            make = lambda v: ({"kind": kind, "delay": f"{1e3 * v:.6f} ms"}, None)  # noqa: E731
        tuning = ch.tune_grid(raw, make, grid, index=a.index, source=p.resolve(), runner=runner)
        print(f"tuning {kind} by {a.index} over {len(grid)} values (closed loop, seed 001 Tables 2-3):")
        print("   value (ms)   NPE %    RMS %    J2 %    end")
        for v, n_, r_, j, e in zip(tuning["values"], tuning["NPE"], tuning["RMS"], tuning["J2"], tuning["final_state"]):
            mark = " <- best" if v == tuning["best"] else ""
            print(f"   {1e3 * v:8.3f}  {n_:7.3f}  {r_:7.3f}  {j:7.3f}   {e}{mark}")
        best = tuning["best"]
        off = best - (s["delay_at_mode_s"] if kind != "ats" else a1)
        print(f"best {kind}: {1e3 * best:.3f} ms ({1e3 * off:+.3f} ms from the measured delay)")
        result["tuning"] = tuning
        if a.toml:
            Path(a.toml).write_text(ch.toml_fragment(
                kind, best, None, fit=(num, den), ats_initial=(a0, a1, a2),
                note=f"{a.excitation}: delay at the first mode {1e3 * s['delay_at_mode_s']:.3f} ms, best {kind} by {a.index}"))
            print(f"wrote {a.toml}")
    if a.png:
        ch.plot(F, G, tuning, a.png, title=f"{desc.name}: open loop ({a.excitation})")
        print(f"wrote {a.png}")
    if a.json:
        Path(a.json).write_text(json.dumps(result, default=float, indent=1))
        print(f"wrote {a.json}")
    return 0


def add_characterize_command(sub):
    c = sub.add_parser("characterize", help="open-loop characterization of the actuator, then tune a compensator",
                       description="Drive the actuator of TEST.toml open loop (compensator off) with a sine sweep, "
                                   "band-limited white noise or the seed 001 open-loop protocol; estimate the "
                                   "FRF (H1, coherence), the delays (equivalent, group, FEI) and fit a low-order "
                                   "model; with --tune, run the closed-loop test over a grid of the compensator's "
                                   "parameter and write the best into an [[actuator]] TOML fragment.")
    c.add_argument("test")
    c.add_argument("--excitation", choices=("sweep", "noise", "seed001"), default="sweep")
    c.add_argument("--duration", type=float, default=120.0, help="sweep/noise length, s (default 120)")
    c.add_argument("--amplitude", type=float, default=0.002, help="sweep peak / noise RMS, m (default 0.002)")
    c.add_argument("--f0", type=float, default=0.2, help="lowest frequency, Hz (default 0.2)")
    c.add_argument("--f1", type=float, default=40.0, help="highest frequency, Hz (default 40)")
    c.add_argument("--seed", type=int, default=1, help="noise seed")
    c.add_argument("--nb", type=int, default=0, help="fit: numerator order (default 0)")
    c.add_argument("--na", type=int, default=3, help="fit: denominator order (default 3)")
    c.add_argument("--tune", choices=("mff", "ff", "states", "ats"), help="compensator to tune")
    c.add_argument("--grid", help="grid start:stop:step in ms (default around the measured delay)")
    c.add_argument("--index", choices=("J2", "NPE", "RMS"), default="J2")
    c.add_argument("--toml", help="write the tuned [actuator.compensator] fragment here")
    c.add_argument("--png", help="FRF, fit, coherence and tuning table")
    c.add_argument("--json", help="all numbers as JSON")
    c.add_argument("--target", action="store_true", help="drive the real actuator through rths-target "
                                                         "(the run subcommands' link options)")
    c.add_argument("--lcm-url", default="udpm://239.255.76.67:7667?ttl=0")
    c.add_argument("--timeout", type=float, default=3.0)
    c.set_defaults(func=_cmd_characterize)


# ---- MDOF check ---------------------------------------------------------------------------

def mdof_check(desc, margins: bool = True):
    """(verdict, text): the whole-loop check (rths.stability_mdof); verdict None when a
    part is not modelled (the text says which)."""
    from .. import stability_mdof as sm
    try:
        r = sm.check_desc(desc, margins=margins)
    except sm.NotModelled as e:
        return None, f"stability: not checked ({e})"
    txt = (f"stability: {desc.n}-DOF loop, {r['n_states']} states: max|z| = {r['rho']:.9f} -> "
           f"{'STABLE' if r['stable'] else 'UNSTABLE'}")
    if margins and r["stable"]:
        tc = r["critical_delay"]
        lo, hi = r["gain_range"]
        txt += (f"\n  critical extra delay (actuator 0): "
                f"{'> 50 ms' if math.isinf(tc) else '%.3f ms' % (1e3 * tc)}"
                f"\n  gain range of actuator 0's readings: {lo:.4f} .. {hi:.4f}")
    return r["stable"], txt


def cmd_check_file(path) -> int:
    """rths check TEST.toml: the whole configured loop (and the SDOF value when the file is
    the SDOF special case).  Exit 0 stable, 4 unstable, 1 not checked (a part is not
    modelled: the message says which)."""
    from .. import testdesc
    from ..preflight import sdof_check
    from .common import EXIT_FAIL, EXIT_UNSTABLE
    desc = testdesc.load(path)
    v_sdof, t_sdof = sdof_check(desc)
    verdict, txt = mdof_check(desc)
    print(txt)
    if v_sdof is not None:
        print(t_sdof)
    return 0 if verdict else (EXIT_UNSTABLE if verdict is False else EXIT_FAIL)


def register(sub):
    add_characterize_command(sub)
