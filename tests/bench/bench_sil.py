"""SIL speed: simulated seconds per wall-clock second for every scenario in hil/scenarios
(lockstep firmware tick + emulator on one core, in-process).  Goal: >= 100x real time for
every scenario of <= 300 DOF.

Wall clock: median (and best) of 5 runs of sil.run_blob (configuration staging included).
Instructions (valgrind --tool=callgrind, noise-free; skipped without valgrind or with
RTHS_BENCH_NO_CALLGRIND=1): the whole rths_sil_run and the emulator's rths_emu_step, per
tick, from the rths-sil runner on the same blob."""
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "host"))

from rths import sil, testdesc  # noqa: E402

SIL_BIN = ROOT / "build" / "bin" / "rths-sil"
MAX_DOF = 300


def callgrind(blob_path: Path, func: str) -> int | None:
    """Instructions executed inside `func` (callees included) in one rths-sil run."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "cg.out"
        r = subprocess.run(
            ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
             f"--toggle-collect={func}", str(SIL_BIN), str(blob_path), str(Path(tmp) / "o.csv")],
            capture_output=True, text=True, timeout=900)
        m = re.search(r"Collected : (\d+)", r.stderr)
        return int(m.group(1)) if m else None


def main():
    print("## SIL speed (bench_sil.py)\n")
    print("Lockstep runner, one process, one core: every tick of the firmware and of the "
          "emulated lab, every scenario in hil/scenarios (sweep files excluded).\n")
    use_cg = (shutil.which("valgrind") is not None and SIL_BIN.exists()
              and not os.environ.get("RTHS_BENCH_NO_CALLGRIND"))
    hdr = "| scenario | DOF | tick rate | simulated s | wall s (median) | best | x real time (median) |"
    sep = "|---|---|---|---|---|---|---|"
    if use_cg:
        hdr += " instr/tick (SIL) | instr/tick (emulator) |"
        sep += "---|---|"
    print(hdr)
    print(sep)
    slow = []
    with tempfile.TemporaryDirectory() as tmp:
        for p in sorted((ROOT / "hil" / "scenarios").glob("*.toml")):
            try:
                d = testdesc.load(p)
            except Exception:  # sweep definitions and other non-test files
                continue
            blob = testdesc.compile_blob(d)
            walls = []
            for _ in range(5):
                t0 = time.perf_counter()
                out = sil.run_blob(blob, duration_hint=d.duration + 5)
                walls.append(time.perf_counter() - t0)
            ticks = len(out["t"])
            simulated = ticks / d.rate_hz
            med = statistics.median(walls)
            factor = simulated / med
            if d.n <= MAX_DOF and factor < 100.0:
                slow.append(p.stem)
            row = (f"| {p.stem} | {d.n} | {d.rate_hz:.0f} Hz | {simulated:.1f} | {med:.4f} | "
                   f"{min(walls):.4f} | {factor:.0f} |")
            if use_cg:
                bp = Path(tmp) / f"{p.stem}.blob"
                bp.write_bytes(blob)
                total = callgrind(bp, "rths_sil_run")
                emu = callgrind(bp, "rths_emu_step")
                fmt = (lambda v: f"{v / ticks:.0f}" if v else "?")
                row += f" {fmt(total)} | {fmt(emu)} |"
            print(row)
    print("\nWall: median and best of 5 runs of sil.run_blob, configuration staging (model "
          "preparation, factorizations) and the Python-side array copies included.")
    if use_cg:
        print("Instructions per tick: callgrind over rths-sil on the same blob (rths_sil_run: "
              "firmware + emulator + runner; rths_emu_step: the emulated lab alone).")
    if slow:
        print(f"\nBelow 100x real time (<= {MAX_DOF} DOF): {', '.join(slow)} (shared machine: "
              "check the medians against the instruction counts)")
    else:
        print(f"\nEvery scenario of <= {MAX_DOF} DOF ran at >= 100x real time (median).")


if __name__ == "__main__":
    main()
