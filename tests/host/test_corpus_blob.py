"""Property tests of the host blob writer/reader (host/rths/blob.py), the Python side of
the bad-input corpus: round trip, CRC (the firmware's bitwise CRC-32 and zlib agree),
every bit flip and every truncation rejected with BlobError.

Uses hypothesis when it is importable; otherwise the same properties run over a fixed
number of seeded random cases (SEEDED_CASES)."""
import random
import struct
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "host"))  # this tree's host package, not an installed one
from rths import blob, schema  # noqa: E402

TAG_RUN = schema.RECORDS["run"]["tag"]

try:
    from hypothesis import given, settings, strategies as st
    HAVE_HYPOTHESIS = True
except ImportError:  # pragma: no cover - depends on the venv
    HAVE_HYPOTHESIS = False

SEEDED_CASES = 200
CRC_CHECK_VALUE = 0xCBF43926  # CRC-32/IEEE of b"123456789" (the standard check value)


def crc32_bitwise(data: bytes) -> int:
    """The firmware's CRC (firmware/src/cfg/config_blob.c), bit by bit."""
    c = 0xFFFFFFFF
    for b in data:
        c ^= b
        for _ in range(8):
            c = (c >> 1) ^ (0xEDB88320 & (-(c & 1) & 0xFFFFFFFF))
    return c ^ 0xFFFFFFFF


def build(records):
    w = blob.BlobWriter()
    for tag, payload in records:
        w.add(tag, payload)
    return w.finish()


# ---- the properties (each takes plain data) -----------------------------------------
def prop_round_trip(records):
    b = build(records)
    blob.check(b)
    assert len(b) % 8 == 0
    magic, (version, total, crc, nrec) = b[:8], struct.unpack_from("<IIII", b, 8)
    assert magic == blob.MAGIC and version == blob.VERSION
    assert total == len(b) and nrec == len(records)
    assert crc == zlib.crc32(b[blob.HEADER:]) & 0xFFFFFFFF
    assert list(blob.records(b)) == [(t, bytes(p)) for t, p in records]


def prop_crc_agrees(data):
    assert crc32_bitwise(data) == zlib.crc32(data) & 0xFFFFFFFF


def prop_bit_flip_rejected(records, pos_frac, bit):
    b = bytearray(build(records))
    pos = min(int(pos_frac * len(b)), len(b) - 1)
    if 20 <= pos < 24:
        return  # the record count is outside the CRC (see test_nrec_not_checked_by_host)
    b[pos] ^= 1 << bit
    with pytest.raises(blob.BlobError):
        blob.check(bytes(b))


def prop_truncation_rejected(records, cut_frac):
    b = build(records)
    cut = int(cut_frac * (len(b) - 1))  # 0 .. len-1 bytes kept
    with pytest.raises(blob.BlobError):
        blob.check(b[:cut])
    with pytest.raises(blob.BlobError):
        list(blob.records(b[:cut]))


def prop_f64_column_major(rows, cols, seed):
    A = np.random.default_rng(seed).standard_normal((rows, cols))
    b = blob.BlobWriter().add_f64(0x0011, A).finish()
    (tag, payload), = list(blob.records(b))
    assert tag == 0x0011 and len(payload) == 8 * rows * cols
    back = np.frombuffer(payload, dtype="<f8").reshape((rows, cols), order="F")
    assert np.array_equal(back, A)  # bit-exact: A[i + j*n] as firmware/include/rths/la.h


# ---- drivers --------------------------------------------------------------------------
if HAVE_HYPOTHESIS:
    tags = st.integers(min_value=0, max_value=0xFFFF)
    payloads = st.binary(min_size=0, max_size=80)
    record_lists = st.lists(st.tuples(tags, payloads), min_size=0, max_size=6)
    nonempty = st.lists(st.tuples(tags, payloads), min_size=1, max_size=6)
    fracs = st.floats(min_value=0.0, max_value=1.0)

    @settings(max_examples=200, deadline=None)
    @given(record_lists)
    def test_round_trip(records):
        prop_round_trip(records)

    @settings(max_examples=200, deadline=None)
    @given(st.binary(max_size=256))
    def test_crc_agrees(data):
        prop_crc_agrees(data)

    @settings(max_examples=300, deadline=None)
    @given(nonempty, fracs, st.integers(min_value=0, max_value=7))
    def test_bit_flip_rejected(records, pos_frac, bit):
        prop_bit_flip_rejected(records, pos_frac, bit)

    @settings(max_examples=200, deadline=None)
    @given(record_lists, fracs)
    def test_truncation_rejected(records, cut_frac):
        prop_truncation_rejected(records, cut_frac)

    @settings(max_examples=50, deadline=None)
    @given(st.integers(1, 9), st.integers(1, 9), st.integers(0, 2**32 - 1))
    def test_f64_column_major(rows, cols, seed):
        prop_f64_column_major(rows, cols, seed)
else:
    def _records(rng, min_size=0):
        return [(rng.randrange(0x10000), rng.randbytes(rng.randrange(81)))
                for _ in range(rng.randrange(min_size, 7))]

    def test_round_trip():
        rng = random.Random(1)
        for _ in range(SEEDED_CASES):
            prop_round_trip(_records(rng))

    def test_crc_agrees():
        rng = random.Random(2)
        for _ in range(SEEDED_CASES):
            prop_crc_agrees(rng.randbytes(rng.randrange(257)))

    def test_bit_flip_rejected():
        rng = random.Random(3)
        for _ in range(SEEDED_CASES):
            prop_bit_flip_rejected(_records(rng, 1), rng.random(), rng.randrange(8))

    def test_truncation_rejected():
        rng = random.Random(4)
        for _ in range(SEEDED_CASES):
            prop_truncation_rejected(_records(rng), rng.random())

    def test_f64_column_major():
        rng = random.Random(5)
        for _ in range(50):
            prop_f64_column_major(rng.randrange(1, 10), rng.randrange(1, 10), rng.randrange(2**32))


# ---- fixed cases ------------------------------------------------------------------------
def test_crc_check_value():
    assert crc32_bitwise(b"123456789") == CRC_CHECK_VALUE
    assert zlib.crc32(b"123456789") == CRC_CHECK_VALUE


def test_firmware_layout_of_a_run_record():
    """Byte layout of config_blob.h: header, u16 tag, u16 0, u32 length, payload, pad;
    the RUN record's field order as records.toml declares it."""
    run = {"rate_hz": 1024, "n_sub": 1, "duration_s": 0.5, "arm_velocity": 0.01, "n_act": 1,
           "init_cmd": [0.001]}
    b = blob.BlobWriter().add_f64(TAG_RUN, schema.S.payload("run", run)).finish()
    assert b[:8] == b"RTHSCFG\0"
    assert struct.unpack_from("<I", b, 8) == (schema.SCHEMA_VERSION,)
    assert struct.unpack_from("<HHI", b, 24) == (TAG_RUN, 0, 48)
    assert struct.unpack_from("<6d", b, 32) == (1024.0, 1.0, 0.5, 0.01, 1.0, 0.001)
    assert len(b) == 24 + 8 + 48


@pytest.mark.parametrize("name,mutate,msg", [
    ("empty", lambda b: b"", "bad magic"),
    ("short header", lambda b: b[:23], "bad magic"),
    ("wrong magic", lambda b: b"X" + b[1:], "bad magic"),
    ("version 1", lambda b: b[:8] + struct.pack("<I", 1) + b[12:], "version 1"),
    ("length field + 8", lambda b: b[:12] + struct.pack("<I", len(b) + 8) + b[16:], "declares"),
    ("truncated by 8", lambda b: b[:-8], "declares"),
    ("CRC flipped", lambda b: b[:16] + bytes([b[16] ^ 1]) + b[17:], "CRC"),
    ("payload flipped", lambda b: b[:-1] + bytes([b[-1] ^ 0x40]), "CRC"),
])
def test_bad_blob_messages(name, mutate, msg):
    b = build([(TAG_RUN, struct.pack("<6d", 1024, 1, 0.5, 0.01, 1, 0.0))])
    with pytest.raises(blob.BlobError, match=msg):
        blob.check(mutate(b))


def test_oversize_rejected_by_writer():
    w = blob.BlobWriter().add(0x8001, bytes(blob.BLOB_MAX))  # header makes it too large
    with pytest.raises(blob.BlobError, match="at most"):
        w.finish()


def _fix(b: bytearray) -> bytes:
    struct.pack_into("<I", b, 12, len(b))
    struct.pack_into("<I", b, 16, zlib.crc32(bytes(b[24:])) & 0xFFFFFFFF)
    return bytes(b)


def test_record_length_beyond_end_rejected_by_host():
    """H1 (fixed): the host checks the record tiling like rths_blob_check."""
    b = bytearray(build([(TAG_RUN, bytes(48))]))
    struct.pack_into("<I", b, 28, 4096)  # record length beyond the end, CRC fixed up
    with pytest.raises(blob.BlobError):
        blob.check(_fix(b))


def test_nrec_checked_by_host():
    """H1 (fixed): the host compares the record count with the header."""
    b = bytearray(build([(TAG_RUN, bytes(48))]))
    struct.pack_into("<I", b, 20, 2)
    with pytest.raises(blob.BlobError):
        blob.check(bytes(b))
