"""Where the host finds the files it reads from the project's tree.

In a source checkout (editable install) that is the repository: build/lib/librthssil.so
(the SIL runner) and build/gen/python (the lcm-gen types).
An installed wheel (`make wheel`, deploy/build-wheel.sh) carries copies of exactly those
files under rths/_bundle/, laid out with the same relative paths, and a MANIFEST; then
the bundle is the root. $RTHS_SIL_LIB and $RTHS_LCM_GEN still override single paths.
"""
from __future__ import annotations

from pathlib import Path

PKG = Path(__file__).resolve().parent
BUNDLE = PKG / "_bundle"
REPO = PKG.parents[1]


def root() -> Path:
    """The folder that holds build/... and firmware/... for this installation."""
    return BUNDLE if (BUNDLE / "MANIFEST").is_file() else REPO
