"""Signing of state-changing LCM messages (host side of firmware/include/rths/link_auth.h).

Every message on RTHS_CONFIG, RTHS_COMMAND and RTHS_GAINS ends with the tail
``int32 auth_key_id | int32 auth_sender | int64 auth_boot | int64 auth_seq |
byte auth_mac[32]``;

    auth_mac = HMAC-SHA256(key, be32(key_id) || be64(seq) || u8(len(channel)) || channel
                                || encoded message with auth_mac zeroed)

seq is this host's CLOCK_REALTIME in microseconds, made strictly increasing per
sender (a Signer is one sender; its id is random per session unless given).  The
target accepts a known sender's message only with a larger seq than its last one, and
a new sender's (a restarted host) only when seq is within RTHS_AUTH_WINDOW_US (60 s)
of the newest counter it has accepted or of its own clock.  auth_boot is the boot id the
target announces in its status (Signer.boot, kept current by the Target client): a
message signed for an earlier boot is refused (808).  See docs/security.md.
"""
from __future__ import annotations

import hashlib
import hmac
import random
import struct
import threading
import time
from typing import Callable, Optional

KEY_BYTES = 32
MAC_BYTES = 32
TAIL_BYTES = 56          # key id, sender, boot, seq, mac
WINDOW_US = 60_000_000   # the target's new-sender window (RTHS_AUTH_WINDOW_US), us
AUTH_CHANNELS = ("RTHS_CONFIG", "RTHS_COMMAND", "RTHS_GAINS")


def mac(key: bytes, key_id: int, seq: int, channel: str, encoded: bytes) -> bytes:
    """HMAC-SHA256 of one encoded message (its last 32 bytes are taken as zero)."""
    if len(key) != KEY_BYTES:
        raise ValueError(f"key must be {KEY_BYTES} bytes")
    ch = channel.encode()
    if len(ch) > 64 or len(encoded) < TAIL_BYTES + 8:
        raise ValueError("channel too long or message too short")
    h = hmac.new(key, digestmod=hashlib.sha256)
    h.update(struct.pack(">IqB", key_id & 0xFFFFFFFF, seq, len(ch)))
    h.update(ch)
    h.update(encoded[:-MAC_BYTES])
    h.update(bytes(MAC_BYTES))
    return h.digest()


class Signer:
    """One sender: key, key id, sender id and a strictly increasing counter.

    clock: returns microseconds (default CLOCK_REALTIME; tests shift it)."""

    def __init__(self, key: bytes, key_id: int, *, sender: Optional[int] = None,
                 clock: Optional[Callable[[], int]] = None):
        if len(key) != KEY_BYTES:
            raise ValueError(f"key must be {KEY_BYTES} bytes")
        if not 0 < key_id <= 0xFFFFFFFF:
            raise ValueError("key id must be 1 .. 2^32-1")
        self.key = bytes(key)
        self.key_id = int(key_id)
        self.sender = random.randint(1, 0x7FFFFFFF) if sender is None else int(sender)
        self._clock = clock or (lambda: time.time_ns() // 1000)
        self._last = 0
        self._lock = threading.Lock()
        self.boot = 0            # the target's boot id (status.boot_id) signed into auth_boot

    @classmethod
    def from_file(cls, path, **kw) -> "Signer":
        from ..keys import load_key
        key_id, key = load_key(path)
        return cls(key, key_id, **kw)

    def next_seq(self) -> int:
        with self._lock:
            self._last = max(self._clock(), self._last + 1)
            return self._last

    def sign(self, channel: str, m, *, seq: Optional[int] = None) -> bytes:
        """Fill m's auth fields, return the encoded, signed message."""
        m.auth_key_id = self.key_id - (1 << 32) if self.key_id & 0x80000000 else self.key_id
        m.auth_sender = self.sender
        m.auth_boot = int(self.boot)
        m.auth_seq = self.next_seq() if seq is None else int(seq)
        m.auth_mac = bytes(MAC_BYTES)
        enc = m.encode()
        return enc[:-MAC_BYTES] + mac(self.key, self.key_id, m.auth_seq, channel, enc)


def unsigned(m) -> bytes:
    """m encoded with a zero authentication tail (what an unauthenticated host sends)."""
    m.auth_key_id = 0
    m.auth_sender = 0
    m.auth_boot = 0
    m.auth_seq = 0
    m.auth_mac = bytes(MAC_BYTES)
    return m.encode()
