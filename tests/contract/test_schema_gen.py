"""The configuration schema (firmware/schema/records.toml) is the one place a record's
layout is written:
  - the generated files are up to date (regenerating changes nothing);
  - no hand-written code reads or writes record payloads by position (the generated
    structs, decoder and encoders do).  Patterns of positional access that existed before
    the schema: raw.<rec>[k], r->safe[k], F64(k) / f64(p, k) payload reads, positional
    double arrays handed to bb_add_f64 / add_f64 with a record tag."""
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
GENERATED = {"firmware/src/cfg/cfg_gen.c", "firmware/include/rths/cfg_gen.h",
             "tests/firmware/support/cfg_enc_gen.c", "tests/firmware/support/cfg_enc_gen.h",
             "host/rths/_schema.py"}
POSITIONAL = [
    (re.compile(r"\braw\.[a-z_]+\[\d+\]"), "raw.<record>[k]"),
    (re.compile(r"->(?:comp|ats|mr|iff|safe|io|integ|safe_global)\[\d+\]"), "r-><record>[k]"),
    (re.compile(r"\bF64\(\s*\d+\s*\)"), "F64(k) payload read"),
    (re.compile(r"\bf64\(\s*[a-z]+\s*,\s*\d+\s*\)"), "f64(p, k) payload read"),
    (re.compile(r"rths_cfg_f64\("), "rths_cfg_f64 (removed)"),
    (re.compile(r"bb_add_f64\(\s*&?\w+\s*,\s*0x[0-9A-Fa-f]{4}"), "bb_add_f64 with a literal tag"),
    (re.compile(r"add_f64\(\s*(?:B\.)?TAG_[A-Z_]+\s*,\s*\["), "add_f64(TAG_*, [...])"),
]


def test_generated_files_are_up_to_date():
    r = subprocess.run([sys.executable, "firmware/schema/gen.py", "--check"], cwd=ROOT,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def _sources():
    for top in ("firmware", "hil", "tests", "host"):
        for p in (ROOT / top).rglob("*"):
            if p.suffix not in (".c", ".h", ".py") or not p.is_file():
                continue
            rel = str(p.relative_to(ROOT))
            if rel in GENERATED or rel.startswith(("build/", "tests/contract/")) or "/.venv/" in rel:
                continue
            yield rel, p


def test_no_positional_record_access_outside_generated_code():
    hits = []
    for rel, p in _sources():
        for i, line in enumerate(p.read_text(errors="replace").splitlines(), 1):
            for pat, what in POSITIONAL:
                if pat.search(line):
                    hits.append(f"{rel}:{i}: {what}: {line.strip()}")
    assert not hits, "positional record access (use the schema's structs/encoders):\n" + "\n".join(hits)


def test_the_check_sees_a_planted_positional_read(tmp_path):
    """A test of the test: the patterns catch the old style."""
    bad = "const double rate = F64(0);\nL->x_min = r->safe[1];\n"
    found = [what for line in bad.splitlines() for pat, what in POSITIONAL if pat.search(line)]
    assert len(found) == 2, found
