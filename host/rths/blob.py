"""The configuration blob: the one configuration format on the wire.

Mirror of firmware/include/rths/config_blob.h (framing only: the records are declared
in firmware/schema/records.toml and encoded by rths.schema).  The host compiles a test
description into these bytes; the target receives them in LCM chunks and the SIL runner
reads the very same bytes.
"""
from __future__ import annotations

import struct
import zlib

import numpy as np

from ._schema import LIMITS, SCHEMA_VERSION

MAGIC = b"RTHSCFG\0"
VERSION = SCHEMA_VERSION   # the header's version is the configuration schema's
HEADER = 24
BLOB_MAX = LIMITS["RTHS_BLOB_MAX"]
TAG_PAD = 0xFFFF  # padding, ignored everywhere
# record tags and layouts: firmware/schema/records.toml (rths._schema, rths.schema)


class BlobError(ValueError):
    pass


class BlobWriter:
    def __init__(self):
        self._records: list[tuple[int, bytes]] = []

    def add(self, tag: int, payload: bytes) -> "BlobWriter":
        self._records.append((int(tag), bytes(payload)))
        return self

    def add_f64(self, tag: int, values) -> "BlobWriter":
        arr = np.ascontiguousarray(np.asarray(values, dtype="<f8").ravel(order="F"))
        return self.add(tag, arr.tobytes())

    def finish(self) -> bytes:
        body = bytearray()
        for tag, payload in self._records:
            body += struct.pack("<HHI", tag, 0, len(payload)) + payload
            body += b"\0" * ((-len(payload)) % 8)
        total = HEADER + len(body)
        if total > BLOB_MAX:
            raise BlobError(f"configuration is {total} bytes, the target accepts at most {BLOB_MAX}")
        crc = zlib.crc32(bytes(body)) & 0xFFFFFFFF
        return MAGIC + struct.pack("<IIII", VERSION, total, crc, len(self._records)) + bytes(body)


def check(blob: bytes) -> None:
    if len(blob) < HEADER or blob[:8] != MAGIC:
        raise BlobError("not an RTHS configuration blob (bad magic)")
    version, total, crc, nrec = struct.unpack_from("<IIII", blob, 8)
    if version != VERSION:
        raise BlobError(f"blob version {version}, expected {VERSION}")
    if total != len(blob):
        raise BlobError(f"blob declares {total} bytes, has {len(blob)}")
    if zlib.crc32(blob[HEADER:]) & 0xFFFFFFFF != crc:
        raise BlobError("blob CRC mismatch")
    # the records must tile the blob exactly, as rths_blob_check requires
    off, count = HEADER, 0
    while off < len(blob):
        if len(blob) - off < 8:
            raise BlobError(f"record header cut off at byte {off}")
        _, _, plen = struct.unpack_from("<HHI", blob, off)
        padded = plen + (-plen) % 8
        if padded > len(blob) - off - 8:
            raise BlobError(f"record at byte {off} runs past the end")
        off += 8 + padded
        count += 1
    if count != nrec:
        raise BlobError(f"blob declares {nrec} records, has {count}")


def records(blob: bytes):
    """Yield (tag, payload bytes)."""
    check(blob)
    off = HEADER
    while off < len(blob):
        tag, _, plen = struct.unpack_from("<HHI", blob, off)
        yield tag, blob[off + 8: off + 8 + plen]
        off += 8 + plen + ((-plen) % 8)


