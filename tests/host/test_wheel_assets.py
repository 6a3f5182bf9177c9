"""The monitor page's assets are package data of the host wheel: a wheel built from
host/ (pip wheel, the way `make wheel` builds it) holds the page, its script and style,
and the plotting library that `make setup` installed from the npm registry."""
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
STATIC = ROOT / "host" / "rths" / "monitor" / "static"
ASSETS = ["index.html", "monitor.js", "monitor.css", "vendor/uPlot.iife.min.js", "vendor/uPlot.min.css",
          "vendor/LICENSE"]


def test_wheel_holds_the_monitor_assets(tmp_path):
    if not (STATIC / "vendor" / "uPlot.iife.min.js").exists():
        pytest.skip("monitor assets not installed (make setup: npm)")
    import shutil
    stage = tmp_path / "stage"                  # a copy: the build leaves nothing in host/
    stage.mkdir()
    shutil.copy(ROOT / "host" / "pyproject.toml", stage)
    shutil.copytree(ROOT / "host" / "rths", stage / "rths",
                    ignore=shutil.ignore_patterns("__pycache__", "*.egg-info", "_bundle"))
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q",
                        "-w", str(tmp_path), str(stage)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    whl = next(tmp_path.glob("rths-*.whl"))
    names = set(zipfile.ZipFile(whl).namelist())
    for a in ASSETS:
        assert f"rths/monitor/static/{a}" in names, a
    assert "rths/monitor/server.py" in names
    # the page refers to the local copies only (no CDN)
    page = (STATIC / "index.html").read_text()
    assert "/static/vendor/uPlot.iife.min.js" in page and "http" not in page.replace("http-equiv", "")
