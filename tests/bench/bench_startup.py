"""Benchmark of the host's start-up (issue 17 item 2): whole commands as processes, the
way a user types them, beside `python -c "import numpy"` and `python -c pass` measured in
the same run.  Prints the markdown section "Host start-up" (make bench collects it into
docs/benchmarks.md).

Two ways of finding the byte code, each measured:
- "source": the package's own modules compiled at every start, as in this sandbox
  (PYTHONDONTWRITEBYTECODE=1 and an editable install without __pycache__; the
  libraries in the venv have their .pyc from pip; a __pycache__ in host/rths is named);
- ".pyc": every module's byte code cached (PYTHONPYCACHEPREFIX, filled by one warm-up
  run), as an installed wheel has it.
The median of REPEAT runs; the machine is shared, so the load average is printed."""
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PY = sys.executable
RTHS = str(Path(PY).parent / "rths")
REPEAT = 7
SCEN = ROOT / "hil" / "scenarios" / "seed001_damped.toml"
HEAVY = ("pint", "scipy", "matplotlib", "pandas", "dask", "distributed", "pyarrow", "control", "lcm", "aiohttp")


def wall(cmd, env):
    t = time.perf_counter()
    r = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    dt = time.perf_counter() - t
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: exit {r.returncode}: {r.stdout[-400:]}")
    return dt, r.stdout


def main():
    tmp = Path(tempfile.mkdtemp(prefix="bench_startup_"))
    h5, blob = str(tmp / "run.h5"), str(tmp / "run.blob")
    cmds = {
        "`python -c pass`": [PY, "-c", "pass"],
        "`python -c \"import numpy\"`": [PY, "-c", "import numpy"],
        "`rths --version`": [RTHS, "--version"],
        "`rths compile` seed 001": [RTHS, "compile", str(SCEN), blob, "--overwrite"],
        "`rths sil` seed 001 (15 s simulated, run file written)": [RTHS, "sil", str(SCEN), "-o", h5, "--overwrite"],
    }
    print("## Host start-up\n")
    print("Whole commands as processes (tests/bench/bench_startup.py), median of "
          f"{REPEAT}; load average at the start {' '.join(f'{x:.2f}' for x in os.getloadavg())} on "
          f"{os.cpu_count()} cores.\n")
    base = {k: v for k, v in os.environ.items() if k not in ("PYTHONPYCACHEPREFIX",)}
    src_env = dict(base, PYTHONDONTWRITEBYTECODE="1")   # the sandbox: rths from source each start
    stale = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "host" / "rths").rglob("__pycache__"))
    pyc_env = {k: v for k, v in base.items() if k != "PYTHONDONTWRITEBYTECODE"}
    pyc_env["PYTHONPYCACHEPREFIX"] = str(tmp / "pyc")
    for c in cmds.values():
        wall(c, pyc_env)                    # fills the .pyc cache
    res = {}
    sil_line = ""
    for name, c in cmds.items():
        for mode, env in (("source", src_env), (".pyc", pyc_env)):
            ts = []
            for _ in range(REPEAT):
                dt, out = wall(c, env)
                ts.append(dt)
                if c[1:2] == ["sil"]:
                    sil_line = out.splitlines()[0]
            res[(name, mode)] = statistics.median(ts)
    print("| command | package from source (no .pyc), s | all .pyc cached, s |")
    print("|---|---|---|")
    for name in cmds:
        print(f"| {name} | {res[(name, 'source')]:.3f} | {res[(name, '.pyc')]:.3f} |")
    print(f"\nLast `rths sil` said: \"{sil_line}\".\n")
    # what the common path imports (python -X importtime of rths sil)
    r = subprocess.run([PY, "-X", "importtime", "-m", "rths.cli", "sil", str(SCEN), "-o", h5, "--overwrite"],
                       env=pyc_env, capture_output=True, text=True)
    tops = {}
    for ln in r.stderr.splitlines():
        if not ln.startswith("import time:") or "|" not in ln:
            continue
        _, cum, name = ln.split(":", 1)[1].split("|")
        if not name[1:].startswith(" ") and cum.strip().isdigit():
            tops[name.strip()] = int(cum)
    mods = {ln.split("|")[-1].strip() for ln in r.stderr.splitlines() if ln.startswith("import time:")}
    heavy = sorted(m for m in mods if m.split(".")[0] in HEAVY)
    print("Top-level imports of `rths sil` (python -X importtime, .pyc cached): " +
          ", ".join(f"{k} {v / 1000:.0f} ms" for k, v in sorted(tops.items(), key=lambda kv: -kv[1])[:6]) + ".")
    print(f"General libraries imported on that path ({', '.join(HEAVY)}): {', '.join(heavy) or 'none'}.\n")
    print("\"package from source\": PYTHONDONTWRITEBYTECODE=1 as in this sandbox, the editable "
          "install's modules compiled at every start (the libraries in the venv have pip's .pyc)" +
          (f"; NOTE: {', '.join(stale)} exist, so part of the package was read from .pyc" if stale else "") +
          ". \"all .pyc cached\": the installed wheel's case. Goals (idle machine): `rths sil` "
          "seed 001 <= 0.4 s, `rths --version` <= 0.15 s.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
