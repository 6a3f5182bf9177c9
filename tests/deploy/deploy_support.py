"""Helpers of the deployment suite (tests/deploy/, docs/target-pc.md); conftest.py's
`packages` fixture builds the Debian package and the wheel once per session with the real
targets (`make deb wheel`: debhelper, lintian, pip), as CI does, and returns where
they are. The chroot and image-tree tests use deploy/rootfs.sh (mmdebstrap, apt).
"""
from __future__ import annotations

import shutil
import subprocess
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BUILD = ROOT / "build"
EX_TEMPFAIL = 75  # deploy/rootfs.sh: the Debian registry cannot be reached
NEED_FREE_GIB = 6.0  # two root trees (clean ~0.5 GiB, image ~1.5 GiB) + tarballs + caches
TIMINGS = BUILD / "deploy" / "timings.txt"


def version(kind: str) -> str:
    return subprocess.run([str(ROOT / "deploy" / "version.sh"), kind], capture_output=True, text=True,
                          check=True).stdout.strip()


def record_time(what: str, seconds: float) -> None:
    """Measured durations (make test prints none; the report and docs quote these)."""
    TIMINGS.parent.mkdir(parents=True, exist_ok=True)
    with TIMINGS.open("a") as f:
        f.write(f"{time.strftime('%Y-%m-%d %H:%M:%S')} {what}: {seconds:.1f} s\n")


def require_disk_space():
    BUILD.mkdir(exist_ok=True)
    free = shutil.disk_usage(BUILD).free / 2**30
    if free < NEED_FREE_GIB:
        pytest.fail(f"not enough free disk space for the Debian root trees: {free:.1f} GiB free in "
                    f"{BUILD}, need {NEED_FREE_GIB} GiB (delete build/deploy-cache/ or free space)")
    return free


def require_tools(*tools):
    missing = [t for t in tools if shutil.which(t) is None]
    if missing:
        pytest.fail(f"missing tools {missing}: run `make setup` (tests/scripts/setup.sh APT_PKGS)")


def rootfs(*args, timeout=3600, check=True):
    """deploy/rootfs.sh ARGS; skips the test (with the reason) when Debian is unreachable."""
    r = subprocess.run([str(ROOT / "deploy" / "rootfs.sh"), *args], cwd=ROOT, capture_output=True,
                       text=True, timeout=timeout)
    if r.returncode == EX_TEMPFAIL:
        pytest.skip("SKIPPED: the Debian package registry cannot be reached from this machine; "
                    f"the clean-Debian proof did not run ({r.stderr.strip()[-300:]})")
    if check and r.returncode != 0:
        pytest.fail(f"rootfs.sh {' '.join(args[:2])} failed (exit {r.returncode}):\n"
                    f"{r.stdout[-2000:]}\n{r.stderr[-3000:]}")
    return r


