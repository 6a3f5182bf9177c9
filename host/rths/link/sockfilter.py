"""In-kernel drop of the host -> target request channels at the host's LCM socket
(flood defence, docs/faults.md "Commands under a flood").

LCM udpm delivers every datagram of the group to every member.  A host never subscribes
to RTHS_COMMAND, RTHS_CONFIG or RTHS_GAINS, so a classic BPF socket filter drops those
short messages (LCM "LC02" framing) before they are queued: a flood of junk on the
command channel then costs the host nothing and cannot push its telemetry out of the
receive buffer.  Linux only; elsewhere (or if the kernel refuses) nothing changes.

Offsets are from the UDP header (8 bytes): the LCM magic at 8, its sequence number at 12,
the channel name (NUL-terminated) from 16.
"""
from __future__ import annotations

import ctypes
import socket
import sys

LD_W, LD_H, LD_B, JEQ, RET = 0x20, 0x28, 0x30, 0x15, 0x06
SO_ATTACH_FILTER = 26
LC02 = 0x4C433032


def _w(s: str) -> int:
    return int.from_bytes(s.encode("latin1"), "big")


def assemble(prog) -> list[tuple[int, int, int, int]]:
    """[(op, k[, jump-if-true label[, jump-if-false label]]) | "label"] -> (code, jt, jf, k);
    a missing label means the next instruction."""
    labels, n = {}, 0
    for ins in prog:
        if isinstance(ins, str):
            labels[ins] = n
        else:
            n += 1
    out, i = [], 0
    for ins in prog:
        if isinstance(ins, str):
            continue
        op, k, jt, jf = (tuple(ins) + (None, None))[:4]
        rel = (lambda lab: 0 if lab is None else labels[lab] - (i + 1))
        out.append((op, rel(jt), rel(jf), k & 0xFFFFFFFF))
        i += 1
    return out


# accept everything but LC02 messages on RTHS_COMMAND, RTHS_CONFIG, RTHS_GAINS
HOST_DROP_REQUESTS = assemble([
    (LD_W, 8), (JEQ, LC02, None, "accept"),
    (LD_W, 16), (JEQ, _w("RTHS"), None, "accept"),
    (LD_W, 20), (JEQ, _w("_COM"), "com"), (JEQ, _w("_CON"), "con"), (JEQ, _w("_GAI"), "gai", "accept"),
    "com", (LD_W, 24), (JEQ, _w("MAND"), None, "accept"), (LD_B, 28), (JEQ, 0, "drop", "accept"),
    "con", (LD_W, 24), (JEQ, _w("FIG\0"), "drop", "accept"),
    "gai", (LD_H, 24), (JEQ, _w("NS"), None, "accept"), (LD_B, 26), (JEQ, 0, "drop", "accept"),
    "accept", (RET, 0xFFFFFFFF),
    "drop", (RET, 0),
])


class _Filter(ctypes.Structure):
    _fields_ = [("code", ctypes.c_uint16), ("jt", ctypes.c_uint8), ("jf", ctypes.c_uint8),
                ("k", ctypes.c_uint32)]


class _Prog(ctypes.Structure):
    _fields_ = [("len", ctypes.c_uint16), ("filter", ctypes.POINTER(_Filter))]


def attach(fd: int, prog=HOST_DROP_REQUESTS) -> bool:
    """Attach the filter to socket fd; False when not possible (not Linux, refused)."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        arr = (_Filter * len(prog))(*[_Filter(*p) for p in prog])
        fp = _Prog(len(prog), arr)
        return libc.setsockopt(fd, socket.SOL_SOCKET, SO_ATTACH_FILTER, ctypes.byref(fp),
                               ctypes.sizeof(fp)) == 0
    except (OSError, AttributeError):
        return False


def udp_sockets() -> set[int]:
    """File descriptors of this process that are UDP sockets (Linux /proc)."""
    import os
    out = set()
    try:
        names = os.listdir("/proc/self/fd")
    except OSError:
        return out
    for n in names:
        fd = int(n)
        try:
            if not os.readlink(f"/proc/self/fd/{n}").startswith("socket:"):
                continue
            s = socket.socket(fileno=os.dup(fd))
        except OSError:
            continue
        try:
            if s.type == socket.SOCK_DGRAM and s.family == socket.AF_INET:
                out.add(fd)
        finally:
            s.close()
    return out


def attach_to_new(before: set[int], port: int, prog=HOST_DROP_REQUESTS) -> int:
    """Attach prog to every UDP socket created since `before` that is bound to `port`
    (liblcm's udpm receive socket: its fileno() is a notification pipe); returns how
    many got the filter."""
    import os
    n = 0
    for fd in sorted(udp_sockets() - before):
        try:
            s = socket.socket(fileno=os.dup(fd))
        except OSError:
            continue
        try:
            if s.getsockname()[1] == port and attach(fd, prog):
                n += 1
        finally:
            s.close()
    return n
