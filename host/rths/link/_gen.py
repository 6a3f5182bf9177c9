"""Loader for the lcm-gen Python types (package `rths_lcm`, generated at build time).

`make build` writes them to build/gen/python from firmware/msg/*.lcm.  The folder is
found, in this order: $RTHS_LCM_GEN, <repo>/build/gen/python next to this package's
source tree (or the copy in an installed wheel's bundle, rths/_paths.py), ./build/gen/python.
"""
from __future__ import annotations

import importlib
import os
import sys
from pathlib import Path

from .. import _paths


def gen_dir() -> Path:
    cands = []
    if os.environ.get("RTHS_LCM_GEN"):
        cands.append(Path(os.environ["RTHS_LCM_GEN"]))
    cands.append(_paths.root() / "build" / "gen" / "python")  # repository or wheel bundle
    cands.append(Path.cwd() / "build" / "gen" / "python")
    for c in cands:
        if (c / "rths_lcm" / "__init__.py").exists():
            return c
    raise ImportError("generated LCM types not found (run `make build`; looked in "
                      + ", ".join(str(c) for c in cands) + ")")


def load():
    """Import and return the generated `rths_lcm` package."""
    if "rths_lcm" in sys.modules:
        return sys.modules["rths_lcm"]
    d = str(gen_dir())
    if d not in sys.path:
        sys.path.insert(0, d)
    return importlib.import_module("rths_lcm")
