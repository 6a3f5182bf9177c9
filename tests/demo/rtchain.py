"""Helpers of the real-time chain tests (rths-emu + rths-target + rths run); the fixtures
are in conftest.py (a module name of its own: several test folders have a conftest).

Every LCM process runs inside a private network namespace that holds only `lo`
(tests/link/privnet.py: holder, checks, setns), so every subprocess the test starts
(rths-target, rths-emu, `rths run`) lives in it.  udpm URLs use ttl=0.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "host"))

BIN = ROOT / "build" / "bin"
# RTHS_TARGET_BIN / RTHS_EMU_BIN: e.g. the sanitizer builds under build/asan/bin
TARGET_BIN = Path(os.environ.get("RTHS_TARGET_BIN", BIN / "rths-target"))
EMU_BIN = Path(os.environ.get("RTHS_EMU_BIN", BIN / "rths-emu"))
sys.path.insert(0, str(ROOT / "tests" / "link"))
from privnet import URL, inside, links  # noqa: E402,F401  the one private-namespace implementation


from privnet import KEY  # noqa: E402  the session key (RTHS_KEY is set to it)
def rths(*args, timeout=120, env=None):
    """Run the rths CLI of this tree as a subprocess: CompletedProcess."""
    e = dict(os.environ)
    e["PYTHONPATH"] = str(ROOT / "host") + (":" + e["PYTHONPATH"] if e.get("PYTHONPATH") else "")
    e.update(env or {})
    return subprocess.run([sys.executable, "-m", "rths.cli", *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, env=e, cwd=ROOT)
