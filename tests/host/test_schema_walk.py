"""The schema walk (rths.schema_walk): every field of every record at its bounds, just
outside them, NaN and +-Inf.  The generated Python validator (host, `rths compile`) and
the generated C decoder (firmware, rths_cfg_decode through librthssil) must accept and
reject exactly the same values, and name the same field and record index.  Generated
code is compared with generated code, so a mismatch is a generator bug."""
import ctypes as C
import struct
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "host"))
from rths import _schema as S, schema_walk as W  # noqa: E402

LIB = ROOT / "build" / "lib" / "librthssil.so"


@pytest.fixture(scope="module")
def lib():
    if not LIB.exists():
        pytest.fail(f"{LIB} not built (make build)")
    lib = C.CDLL(str(LIB))
    lib.rths_sil_decode.restype = C.c_int
    lib.rths_sil_decode.argtypes = [C.c_char_p, C.c_uint32, C.c_char_p, C.c_uint32,
                                    C.POINTER(C.c_int)]
    return lib


@pytest.fixture(scope="module")
def codes():
    return W.status_codes((ROOT / "firmware/include/rths/status.h").read_text())


def c_verdict(lib, blob):
    key = C.create_string_buffer(256)
    idx = C.c_int(-1)
    code = lib.rths_sil_decode(blob, len(blob), key, len(key), C.byref(idx))
    return None if code == 0 else (code, key.value.decode(), idx.value)


def test_base_configuration_accepted_by_both(lib):
    base = W.base_config()
    assert W.verdict(base) is None
    assert c_verdict(lib, W.encode(base)) is None


def test_every_field_boundary_agrees(lib, codes):
    n = rejected = 0
    mismatches = []
    for name, cfg, v in W.cases():
        n += 1
        c = c_verdict(lib, W.encode(cfg))
        p = None if v is None else (codes[v[0]], v[1], v[2])
        if p is not None:
            rejected += 1
        if c != p:
            mismatches.append(f"{name}: python {v} vs C {c}")
    assert not mismatches, f"{len(mismatches)} of {n} cases differ:\n" + "\n".join(mismatches[:30])
    # every field is walked and the walk rejects more than it accepts
    assert n > 2000 and rejected > n / 2, (n, rejected)


def test_every_field_is_walked():
    """Each field of each record (and variant) appears in the walk."""
    walked = {name.split(" =")[0].split(".", 1)[1] if "." in name else name
              for name, _, _ in W.cases()}
    want = set()
    for r in S.RECORDS:
        fields = list(r["fields"]) + [f for v in r["variants"].values() for f in v]
        want |= {f["name"] for f in fields}
    missing = want - walked
    assert not missing, sorted(missing)
