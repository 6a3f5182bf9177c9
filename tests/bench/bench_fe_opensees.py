#!/usr/bin/env python3
"""FE frames against OpenSees on large models (make bench; issue 14 acceptance):

1. side by side on frames larger than make test's: the same model, record, KRAlphaExplicit
   rho 0.8, dt (tests/fe/opensees_fe.py settings): largest relative difference of the roof
   displacement, base shear and a hinge / section history;
2. time per step, ours (the firmware step through tests/fe/fe_capi.c, timed in C) against
   OpenSees on the same frames (tests/fe/frames.bench_frame = bench_fe.c's frames): OpenSees
   with KRAlphaExplicit needs the dense FullGeneral system (TOOLCHAIN.md) and is run where
   its O(n^3) set-up is affordable; its best solver for a one-solve step on the larger
   frames is Newmark (average acceleration) with algorithm Linear -factorOnce and the
   fastest of the sparse systems (UmfPack, SparseSYM, ProfileSPD, BandSPD), measured;
3. adds the OpenSees figures and the ratios to docs/bench/fe.json (written by bench_fe).

Shared virtual machine: times are indicative.  Skips cleanly without openseespy or the
library.  Usage: .venv/bin/python tests/bench/bench_fe_opensees.py [--quick]
"""
import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "fe"))
sys.path.insert(0, str(ROOT / "host"))

import fe_model_ctypes as fm  # noqa: E402
import frames  # noqa: E402
import opensees_fe as osf  # noqa: E402

JSON = ROOT / "docs" / "bench" / "fe.json"
DT = 1.0 / 1024.0
RHO = 0.8


def rel(a, b):
    return float(np.abs(a - b).max() / np.abs(b).max())


def side_by_side(quick):
    cases = [("hinged 10x8", dict(stories=10, bays=8, hinges="Steel01", gm_scale=1.5), "alpha"),
             ("fiber Steel02 6x4", dict(stories=6, bays=4, col="disp", gm_scale=1.5), "alpha"),
             ("PDelta 10x6 gravity", dict(stories=10, bays=6, col_transf="PDelta", gravity=4e5), "alpha")]
    if quick:
        cases = cases[:1]
    print("### Side by side with OpenSees (KRAlphaExplicit rho 0.8, dt 0.01 s, 600 steps)\n")
    print("| frame | equations | roof | base shear | hinge / section |\n|---|---|---|---|---|")
    out = []
    for name, kw, commit in cases:
        fe = frames.frame(gm_steps=602, **kw)
        m = fm.FeModel(fe)
        info = m.prepare(kind="KR", dt=0.01, rho=RHO, weighting="displacement", commit=commit)
        ours = m.run(600)["rec"]
        ref, _ = osf.run(fe, 600, 0.01, RHO, update_elem_disp=(commit == "end"), accel0=m.accel0())
        names = m.rec_names
        e_roof = rel(ours[:, 0], ref[:, 0])
        e_bs = rel(frames.base_shear(ours, names), frames.base_shear(ref, names))
        k = next((i for i, n in enumerate(names) if n in ("hinge_m", "sec_M")), None)
        e_h = rel(ours[:, k], ref[:, k]) if k is not None else float("nan")
        h_txt = f"{e_h:.1e}" if k is not None else "-"
        print(f"| {name} | {info['n_eq']} | {e_roof:.1e} | {e_bs:.1e} | {h_txt} |")
        out.append({"frame": name, "dof": info["n_eq"], "roof": e_roof, "base_shear": e_bs,
                    "hinge_or_section": e_h if k is not None else None})
    print()
    return out


def opensees_time(fe, system, integrator, steps):
    osf.build(fe)
    ops = osf.ops
    ops.constraints("Transformation")
    ops.numberer("RCM" if system != "FullGeneral" else "Plain")
    ops.system(system)
    if integrator == "KR":
        ops.algorithm("Linear")
        ops.integrator("KRAlphaExplicit", RHO)
    else:
        ops.algorithm("Linear", "-factorOnce")
        ops.integrator("Newmark", 0.5, 0.25)
    ops.analysis("Transient")
    t0 = time.perf_counter()
    if ops.analyze(1, DT) != 0:  # the first step includes the set-up (factor, alpha matrices)
        return None, None
    setup = time.perf_counter() - t0
    t0 = time.perf_counter()
    if ops.analyze(steps, DT) != 0:
        return None, None
    return (time.perf_counter() - t0) / steps, setup


def timing(quick):
    targets = [1000, 2000, 4000, 7000, 10000] if not quick else [1000]
    rows = []
    print("### Time per step: ours vs OpenSees on the same frames (bench_fe.c's frames)\n")
    print("Ours: the firmware step (sparse one-solve KR-alpha, OpenSees' form), median of 1000 "
          "steps timed in C.  OpenSees: KRAlphaExplicit + FullGeneral where affordable, and its "
          "best one-solve configuration (Newmark, Linear -factorOnce, fastest sparse system).\n")
    print("| DOF | hinges | ours median us | OpenSees KRAlphaExplicit us (set-up s) | OpenSees best us (system) | ratio |")
    print("|---|---|---|---|---|---|")
    for target in targets:
        S, B, H = frames.bench_shape_near(target, target // 7)
        fe = frames.bench_frame(S, B, H)
        m = fm.FeModel(fe)
        info = m.prepare(kind="KR", dt=DT, rho=RHO, weighting="displacement")
        ns = m.run(1000, timing=True)["ns"]
        ours = float(np.median(ns[100:])) / 1e3
        hinges = sum(1 for e in fe["elements"] if e["type"] == "zeroLength")
        kr, kr_setup = (None, None)
        if info["n_eq"] <= 1100:
            kr, kr_setup = opensees_time(fe, "FullGeneral", "KR", 20)
        best, best_sys = None, None
        steps = 100 if info["n_eq"] <= 4000 else 30
        for system in ("SparseSYM", "ProfileSPD", "BandSPD", "UmfPack"):
            t, _ = opensees_time(fe, system, "NM", steps)
            if t is not None and (best is None or t < best):
                best, best_sys = t, system
        cand = [x for x in (kr, best) if x is not None]
        os_best = min(cand) if cand else None
        ratio = os_best * 1e6 / ours if os_best else None
        kr_txt = f"{kr * 1e6:.0f} ({kr_setup:.1f})" if kr else "not run (dense set-up O(n^3))"
        print(f"| {info['n_eq']} | {hinges} | {ours:.1f} | {kr_txt} | "
              f"{best * 1e6:.0f} ({best_sys}) | {ratio:.0f}x |" if best else
              f"| {info['n_eq']} | {hinges} | {ours:.1f} | {kr_txt} | failed | - |")
        rows.append({"dof": info["n_eq"], "hinges": hinges, "ours_median_us": ours,
                     "opensees_kralpha_us": kr * 1e6 if kr else None,
                     "opensees_kralpha_setup_s": kr_setup,
                     "opensees_best_us": os_best * 1e6 if os_best else None,
                     "opensees_best_config": ("KRAlphaExplicit FullGeneral" if os_best == kr
                                              else f"Newmark Linear -factorOnce {best_sys}"),
                     "ratio": ratio})
    print()
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    if osf.ops is None:
        print("bench_fe_opensees: openseespy not installed: skipped")
        return 0
    if not fm.available():
        print(f"bench_fe_opensees: {fm.SO} missing (make build): skipped")
        return 0
    print("## FE frames: OpenSees side by side and time per step\n")
    acc = side_by_side(args.quick)
    tim = timing(args.quick)
    data = {}
    if JSON.exists():
        try:
            data = json.loads(JSON.read_text())
        except ValueError:
            data = {}
    data["opensees_side_by_side"] = acc
    data["opensees_time_per_step"] = tim
    JSON.parent.mkdir(parents=True, exist_ok=True)
    JSON.write_text(json.dumps(data, indent=2) + "\n")
    print(f"(updated {JSON.relative_to(ROOT)})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
