"""Host start-up (issue 17 item 2): the common path (`rths compile`, `rths sil` of a test
whose quantities use the schema's units) imports no general unit library and none of the
heavy libraries other commands need; a command registers only its own group's parsers.
(Times are benchmarks: tests/bench/bench_startup.py, never asserted here.)"""
from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCEN = ROOT / "hil" / "scenarios" / "seed001_damped.toml"
NOT_ON_THE_COMMON_PATH = ("pint", "scipy", "matplotlib", "pandas", "dask", "distributed", "pyarrow",
                          "control", "lcm", "aiohttp", "tqdm")


def test_command_table_is_what_the_groups_register():
    import rths.cli as cli
    seen = {}
    for g in cli.GROUPS:
        p = argparse.ArgumentParser()
        g.register(p.add_subparsers())
        for name in p._subparsers._group_actions[0].choices:
            assert name not in seen, f"{name} registered twice"
            seen[name] = g.__name__
    assert seen == cli.COMMANDS
    assert tuple(g.__name__ for g in cli.GROUPS) == cli.GROUP_MODULES
    # one command: its group only; no command / --help: all of them
    assert set(cli.build_parser(["sil", "x.toml"])._subparsers._group_actions[0].choices) == \
        {"compile", "sil", "migrate"}
    assert set(cli.build_parser(["--help"])._subparsers._group_actions[0].choices) == set(cli.COMMANDS)


@pytest.mark.parametrize("cmd", ["compile", "sil"])
def test_common_path_imports_no_general_library(cmd, tmp_path):
    out = tmp_path / ("x.blob" if cmd == "compile" else "x.h5")
    args = [cmd, str(SCEN), str(out)] if cmd == "compile" else [cmd, str(SCEN), "-o", str(out)]
    code = ("import sys, json\nfrom rths.cli import main\nrc = main(%r)\n"
            "print(json.dumps([rc, sorted(m for m in sys.modules if m.split('.')[0] in %r)]))"
            % (args, NOT_ON_THE_COMMON_PATH))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    rc, loaded = json.loads(r.stdout.strip().splitlines()[-1])
    assert rc == 0 and loaded == [], f"rths {cmd} imported {loaded}"
    assert out.exists()
    if cmd == "sil":
        # wall time with 4 significant figures and the factor over real time
        m = re.search(r": (\d[\d.e+-]*) s wall for 15 s simulated \((\d[\d.e+-]*)x real time\)", r.stdout)
        assert m, r.stdout
        secs, factor = float(m.group(1)), float(m.group(2))
        assert len(m.group(1).replace(".", "").lstrip("0")) <= 4
        assert factor == pytest.approx(15.0 / secs, rel=2e-3)    # both rounded to 4 figures
