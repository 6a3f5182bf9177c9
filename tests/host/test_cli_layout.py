"""The host package by job (issue 12 item 4): the CLI starts without the numeric stack,
the channel table comes from the SIL library (the table compiled into the firmware), and
the overrides language lives on its own."""
from __future__ import annotations

import ctypes as C
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("numpy", "scipy", "matplotlib", "h5py", "pyarrow", "distributed", "lcm")


@pytest.mark.parametrize("args", [["--version"], ["--help"], ["key", "--help"], ["sweep", "--help"]])
def test_cli_starts_without_the_numeric_stack(args):
    code = ("import sys, json\nfrom rths.cli import main\ntry:\n    main(%r)\nexcept SystemExit:\n    pass\n"
            "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in %r)))" % (args, HEAVY))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    loaded = json.loads(r.stdout.strip().splitlines()[-1])
    assert loaded == [], f"rths {' '.join(args)} imported {loaded}"


def test_channel_table_from_the_library_matches_the_firmware_table():
    """Names, units and descriptions of rths_sil_channel_info are the firmware's
    rths_telem_name/unit/desc; compared with the generated X-macro text (rths/telem_gen.h)
    and the generated host table (rths._schema.CHANNELS) as second readings."""
    from rths import _schema, channels, sil
    t = channels.table()
    assert len(t) == channels.N_CHANNELS == sil.library().rths_sil_channels()
    src = (ROOT / "firmware" / "include" / "rths" / "telem_gen.h").read_text()
    rows = re.findall(r'X\((\w+), "([^"]*)", "([^"]*)", "((?:[^"\\]|\\.)*)"\)', src)
    assert t == [(n, u, d.replace('\\"', '"')) for ident, n, u, d in rows if ident != "ID"]
    assert t == [(c[0], c[1], c[2]) for c in _schema.CHANNELS]
    assert channels.index("act0.disp") == 6 and t[6][1] == "m"
    # past the last channel: -1, nothing written
    p = C.c_char_p()
    assert sil.library().rths_sil_channel_info(len(t), C.byref(p), None, None) == -1
    assert p.value is None


def test_overrides_module_stands_alone():
    from rths.overrides import OverrideError, apply_overrides, parse_path
    from rths.sweep import SweepError
    assert parse_path("a.b[1].c") == ["a", "b", 1, "c"]
    with pytest.raises(OverrideError, match=r"actuator has 1 entry, no index 3"):
        apply_overrides({"actuator": [{}]}, [["set", "actuator[3].k_est", 1.0]])
    assert issubclass(SweepError, OverrideError)
