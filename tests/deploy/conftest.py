"""Fixtures of the deployment suite: `packages` builds the Debian package and the wheel
once per session with the real targets (`make deb wheel`), as CI does."""
from __future__ import annotations

import glob
import subprocess
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

from deploy_support import BUILD, ROOT, record_time, require_tools, version


@pytest.fixture(scope="session")
def packages():
    require_tools("dpkg-buildpackage", "dh", "lintian", "help2man")
    t0 = time.monotonic()
    r = subprocess.run(["make", "--no-print-directory", "deb", "wheel"], cwd=ROOT, capture_output=True,
                       text=True, timeout=3600)
    assert r.returncode == 0, f"make deb wheel failed:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    record_time("make deb wheel", time.monotonic() - t0)
    debs = glob.glob(str(BUILD / "pkg" / "deb" / "rths-target_*.deb"))
    whls = glob.glob(str(BUILD / "pkg" / "wheel" / "rths-*.whl"))
    assert len(debs) == 1 and len(whls) == 1, (debs, whls)
    return SimpleNamespace(deb=Path(debs[0]), wheel=Path(whls[0]), out=r.stdout + r.stderr,
                           lintian=(BUILD / "pkg" / "deb" / "lintian.txt").read_text(),
                           deb_version=version("--deb"), pep440=version("--pep440"),
                           obj=BUILD / "pkg" / "build")
