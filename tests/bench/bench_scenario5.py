"""make bench: scenario 5 on the RTHS benchmark's own data, all 21 plants x 5 controllers in
the lockstep SIL (tests/sil/test_scenario_benchmark.py runs a subset in `make test` with the
same assertions).  Prints the markdown tables of docs/scenarios.md and the acceptance of
issue 16 (check verdict = SIL outcome for the non-adaptive controllers on every plant, the
robust controller stable on all 21 with a smaller worst-case J2 than MFF); exit status 1
when an acceptance fails.  Takes a few minutes."""
import importlib.util
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path[:0] = [str(ROOT / "host"), str(ROOT / "tests" / "sil")]
spec = importlib.util.spec_from_file_location("scen5", ROOT / "tests/sil/test_scenario_benchmark.py")
T = importlib.util.module_from_spec(spec)
spec.loader.exec_module(T)

KEYS = ["J1", "J2", "J3", "J4", "J5", "J6", "J7", "J8", "J9", "peak_force_N"]
NAMES = {"none": "none", "gt_pi": "G_T + PI (LTI block)", "mff": "MFF (states)", "ats": "ATS",
         "robust": "robust H-inf + FF (LTI block)"}


def fmt(x):
    if not math.isfinite(x):
        return "-"
    return f"{x:.0f}" if abs(x) >= 1000 else f"{x:.2f}"


def main():
    t0 = time.time()
    res = T.case1_data()
    n = len(res["plants"])
    rows = T.all_rows(res, range(n))
    wall = time.time() - t0
    print("## Scenario 5 on the benchmark's data: 21 plants x 5 controllers (lockstep SIL)")
    print()
    s = res["sweep"]
    print(f"Characterized (nominal, log sweep): equivalent delay {', '.join(f'{1e3 * d:.2f}' for d in s['equivalent_delay_s'])} ms "
          f"at {', '.join(f'{f:g}' for f in s['f_hz'])} Hz; first mode {res['f1']:.3f} Hz, delay there "
          f"{1e3 * res['tau_meas']:.2f} ms; MFF tuned tau = {1e3 * res['tau_mff']:.1f} ms "
          f"({1e3 * (res['tau_mff'] - res['tau_meas']):+.2f} ms); ATS initial a0 = {res['ats_init'][0]:.4f}, "
          f"a1 = {1e3 * res['ats_init'][1]:.2f} ms, a2 = {res['ats_init'][2]:.3e} s^2; robust gamma = "
          f"{res['robust'].gamma:.3f}, K {res['robust'].K.nstates} states.  Wall {wall:.0f} s (shared VM).")
    print()
    print("| controller | SIL DONE | check stable | agree | | " + " | ".join(KEYS[:-1]) + " | peak force (N) |")
    print("|---|---|---|---|---|" + "---|" * len(KEYS))
    ok = True
    for name in T.CONTROLLERS:
        rs = [rows[(name, i)] for i in range(n)]
        done = sum(T._sil_ok(J) for J in rs)
        stable = sum(bool(J["verdict"]) for J in rs)
        agree = sum(J["verdict"] == T._sil_ok(J) for J in rs)
        if name in T.NON_ADAPTIVE and agree != n:
            ok = False
        head = f"| {NAMES[name]} | {done}/{n} | {stable}/{n} | {agree}/{n}" + (" (frozen)" if name == "ats" else "")
        for label, f in (("nominal", lambda v: v[0]), ("mean", np.mean), ("worst", np.max)):
            vals = [f([J[k] for J in rs]) for k in KEYS]
            print((head if label == "nominal" else "| | | | ") + f" | {label} | " + " | ".join(fmt(v) for v in vals) + " |")
    faults = {}
    for (name, i), J in rows.items():
        if not T._sil_ok(J):
            faults.setdefault(name, []).append((i, J["fault"], round(J["t_end_s"], 2)))
    print()
    print("Runs that did not finish (plant, safety reason, time): " +
          "; ".join(f"{NAMES[k]}: {v}" for k, v in faults.items()))
    wr = max(rows[("robust", i)]["J2"] for i in range(n))
    wm = max(rows[("mff", i)]["J2"] for i in range(n))
    robust_ok = all(T._sil_ok(rows[("robust", i)]) and rows[("robust", i)]["verdict"] for i in range(n))
    ok = ok and robust_ok and wr < wm
    print()
    print(f"Acceptance (issue 16): verdicts agree for the non-adaptive controllers on all {n} plants, robust "
          f"stable on all and worst-case J2 {wr:.2f} % < MFF's {wm:.2f} %: {'ok' if ok else 'FAILED'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
