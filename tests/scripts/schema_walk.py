#!/usr/bin/env python3
"""Write the schema walk (host/rths/schema_walk.py) as the C corpus file that
tests/firmware/test_schema_walk.c replays:  schema_walk.py OUT.bin
Standard library only: the build runs it before any venv exists."""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "host" / "rths"))
sys.path.insert(0, str(ROOT / "host"))
from rths import schema_walk  # noqa: E402

out = Path(sys.argv[1])
out.parent.mkdir(parents=True, exist_ok=True)
n = schema_walk.write_corpus(out, (ROOT / "firmware/include/rths/status.h").read_text())
print(f"schema walk: {n} cases -> {out}")
