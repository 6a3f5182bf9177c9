"""Python LCM client of rths-target (see docs/target-pc.md).

One `Target` object owns one LCM instance and a background thread that receives
acknowledgements, heartbeats, telemetry batches and fault events.  Every request
(chunk, command, gains) carries a request id and is answered by the target with a
code (rths_status, 0 = ok) and a human message.

Authentication (docs/security.md): `Target(url, key=PATH)` (or key=auth.Signer) signs
every config chunk, command and gains message with HMAC-SHA256; without a key they are
sent unauthenticated, which a target started with --key rejects (804).
"""
from __future__ import annotations

import random
import re
import struct
import threading
import time
import zlib
from dataclasses import dataclass, field, fields
from typing import Callable, Optional

import numpy as np

from . import _gen
from . import auth as _auth

DEFAULT_URL = "udpm://239.255.76.67:7667?ttl=0"
RECV_BUF = 8 * 1024 * 1024  # udpm socket buffer, bytes: ~8 s of 4096 Hz telemetry


def with_recv_buf(url: str, size: int = RECV_BUF) -> str:
    """Add recv_buf_size to a udpm URL that has none (the kernel default, ~200 KiB,
    holds only ~0.2 s of telemetry if the receiving thread is delayed)."""
    if not url.startswith("udpm:") or "recv_buf_size=" in url:
        return url
    return url + ("&" if "?" in url else "?") + f"recv_buf_size={size}"

CH_CONFIG, CH_CONFIG_ACK = "RTHS_CONFIG", "RTHS_CONFIG_ACK"
CH_COMMAND, CH_GAINS, CH_ACK = "RTHS_COMMAND", "RTHS_GAINS", "RTHS_ACK"
CH_STATUS, CH_TELEM, CH_FAULT = "RTHS_STATUS", "RTHS_TELEM", "RTHS_FAULT"
CH_CHANNELS = "RTHS_CHANNELS"  # channel_table: names/units/descriptions of telemetry batches
TELEM_HEADER = 24  # fingerprint 8, first_seq 8, table_id 4, n_samples 2, n_channels 2

COMMANDS = {"load": 1, "arm": 2, "start": 3, "stop": 4, "hold": 5, "abort": 6,
            "reset": 7, "disarm": 8, "ping": 100}
STATES = ("IDLE", "CONFIGURED", "ARMED", "RUNNING", "DONE", "HOLD", "ABORTED")
GAINS_KINDS = {"comp_tau": 1, "ats_freeze": 2}
CHUNK_MAX = 32768
E_LINK_CHECKSUM = 803
E_LINK_UNSUPPORTED = 807
E_LINK_AUTH, E_LINK_REPLAY, E_LINK_STALE_BOOT = 804, 805, 808
URGENT = ("hold", "abort", "ping")  # sent on the urgent path (urgent_url) when the target has one


def urgent_url(url: str) -> Optional[str]:
    """The target's urgent command path: the udpm URL with port + 1 (rths-target derives
    it the same way, firmware/target/target_comm.c); None for other providers."""
    m = re.match(r"^udpm://([^:?/]+)(?::(\d+))?(\?.*)?$", url)
    if not m:
        return None
    port = int(m.group(2) or 7667)
    return f"udpm://{m.group(1)}:{port + 1}{m.group(3) or ''}"
KEEPALIVE_S = 0.25   # keep-alive ping period while this client's run is in progress (docs/faults.md)


def telemetry_channels() -> list[str]:
    """Channel names in telemetry order (the schema's channel table, rths.channels)."""
    from .. import channels
    return channels.names()


def __getattr__(name):  # CHANNELS: read from the library on first use, not at import
    if name == "CHANNELS":
        return telemetry_channels()
    raise AttributeError(name)


class LinkError(RuntimeError):
    """A request failed (the target answered with an error code, or not at all)."""


class SchemaMismatch(LinkError):
    """The target's configuration schema version differs from this host's."""


class TargetTimeout(LinkError):
    """The target did not answer in time."""


class CommandError(LinkError):
    def __init__(self, ack: "Ack"):
        super().__init__(f"{ack.cmd_name}: error {ack.code}: {ack.message} (state {ack.state_name})")
        self.ack = ack
        self.code = ack.code


class UploadError(LinkError):
    def __init__(self, code: int, message: str, index: int = -1):
        super().__init__(f"upload failed at chunk {index}: error {code}: {message}")
        self.code, self.message, self.index = code, message, index


@dataclass(frozen=True)
class Ack:
    request_id: int
    cmd: int
    code: int
    state: int
    message: str

    @property
    def ok(self) -> bool:
        return self.code == 0

    @property
    def state_name(self) -> str:
        return STATES[self.state] if 0 <= self.state < len(STATES) else str(self.state)

    @property
    def cmd_name(self) -> str:
        for k, v in COMMANDS.items():
            if v == self.cmd:
                return k
        return f"gains({self.cmd - 1000})" if self.cmd >= 1000 else str(self.cmd)


@dataclass(frozen=True)
class Status:
    """One heartbeat (fields as in firmware/msg/status.lcm) + host receive time."""
    received_at: float  # host time.monotonic() when received, s
    utime: int
    uptime_us: int
    state: int
    state_name: str
    tick: int
    run_tick: int
    rate_hz: float
    overruns: int
    last_tick_ns: int
    worst_tick_ns: int
    mean_tick_ns: float
    worst_wake_ns: int
    mean_wake_ns: float
    fault: int
    fault_tick: int
    last_error: int
    telem_seq: int
    telem_dropped: int
    telem_sent: int
    ats_amp: float
    ats_delay: float
    config_id: int      # unsigned CRC of the active configuration (0 = none)
    staged_id: int      # unsigned CRC of the staged configuration (0 = none)
    upload_id: int
    upload_received: int
    upload_count: int
    rt_fifo: bool
    rt_mlock: bool
    rt_priority: int
    cpu: int
    io: str
    hal_errors: int
    stale_reads: int
    heap_calls: int
    publish_errors: int
    auth_enabled: bool = False  # the target requires a MAC (--key); False: UNAUTHENTICATED
    auth_key_id: int = 0        # key id of the target's key (0 = none)
    auth_rejected: int = 0      # messages rejected for a missing/bad MAC or key id (804)
    replay_rejected: int = 0    # messages rejected for a replayed/reordered counter (805)
    boot_id: int = 0            # this boot's random id (signed into every message)
    boot_rejected: int = 0      # authentic messages signed for an earlier boot (808)
    auth_unanswered: int = 0    # rejected messages not answered (flood rate limit)
    urgent_commands: int = 0    # HOLD/ABORT/PING taken on the urgent path
    schema_version: int = 0     # configuration schema of the target's firmware

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class ChannelTable:
    """One channel_table message (firmware/msg/channel_table.lcm): the layout of the
    telemetry batches with this table_id."""
    table_id: int       # unsigned CRC-32 of `index` (little-endian int16)
    config_id: int      # unsigned CRC of the configuration (0 = none: the whole table)
    schema_version: int
    n_table: int        # channels of the firmware's whole table
    index: tuple        # position of each channel in the whole table
    names: tuple
    units: tuple
    descriptions: tuple

    @staticmethod
    def table_id_of(index) -> int:
        """CRC-32 of the index list as little-endian 16-bit integers (rths_exec_telem_table_id)."""
        return zlib.crc32(b"".join(int(i).to_bytes(2, "little") for i in index)) & 0xFFFFFFFF

    @classmethod
    def whole(cls) -> "ChannelTable":
        """The whole table of this host's schema (what a target without a configuration sends)."""
        global _WHOLE
        if _WHOLE is None:
            _WHOLE = cls._whole()
        return _WHOLE

    @classmethod
    def _whole(cls) -> "ChannelTable":
        from .. import channels
        tab = channels.table()
        idx = tuple(range(len(tab)))
        from ..schema import SCHEMA_VERSION
        return cls(cls.table_id_of(idx), 0, SCHEMA_VERSION, len(tab), idx,
                   tuple(r[0] for r in tab), tuple(r[1] for r in tab), tuple(r[2] for r in tab))

    @classmethod
    def decode(cls, m) -> "ChannelTable":
        n = int(m.n)
        return cls(_u32(m.table_id), _u32(m.config_id), int(m.schema_version), int(m.n_table),
                   tuple(int(i) for i in m.index[:n]), tuple(m.name[:n]), tuple(m.unit[:n]),
                   tuple(m.description[:n]))


_WHOLE: Optional[ChannelTable] = None


class Batch(tuple):
    """One telemetry batch as received: (first_seq, n_samples, n_channels, raw big-endian
    doubles) with .table_id (None: a batch of unknown layout, e.g. built by a test)."""

    def __new__(cls, first, ns, nc, raw, table_id=None):
        b = super().__new__(cls, (first, ns, nc, raw))
        b.table_id = table_id
        return b


@dataclass(frozen=True)
class Fault:
    received_at: float
    fault: int
    tick: int
    state: int
    message: str


@dataclass
class UploadResult:
    upload_id: int
    config_id: int      # CRC of the staged blob (= its header CRC field)
    chunks: int
    resent: int         # chunks sent more than once (missing ack or rejected)
    rejected: list      # (index, code) of chunks the target refused
    seconds: float


@dataclass
class Recording:
    """Telemetry gathered between start_recording() and stop_recording().

    seq: sample sequence numbers (sorted, unique); data: one row per sample, columns
    in `channels` order; lost: samples missing between the first and the last one
    received (by sequence number); gaps: (first missing seq, count)."""
    seq: np.ndarray
    data: np.ndarray
    channels: list
    lost: int
    gaps: list
    batches: int
    duplicates: int = 0
    units: list = field(default_factory=list)         # per channel, SI (channel_table)
    descriptions: list = field(default_factory=list)  # per channel (channel_table)
    table: Optional["ChannelTable"] = None            # the layout of the recording

    def __len__(self) -> int:
        return int(self.seq.size)

    def column(self, name: str) -> np.ndarray:
        return self.data[:, self.channels.index(name)]


def _u32(v: int) -> int:
    return v & 0xFFFFFFFF


def _i32(v: int) -> int:
    v &= 0xFFFFFFFF
    return v - (1 << 32) if v & 0x80000000 else v


class Target:
    """Client of one rths-target over LCM.

    url: LCM provider URL (udpm with ttl=0 keeps traffic on this machine).
    heartbeat_timeout: s without a heartbeat after which status() raises TargetTimeout.
    key: key file path (rths key new) or an auth.Signer: sign every state-changing
    message; None: send them unauthenticated.
    keepalive: after this client's ARM/START succeeded and while the target reports
    ARMED/RUNNING, ping every KEEPALIVE_S s (unanswered, fire and forget) so the
    target's host-lost watch (--host-timeout, default 2 s) sees the host alive.
    """

    def __init__(self, url: str = DEFAULT_URL, *, heartbeat_timeout: float = 1.0, key=None,
                 keepalive: bool = True):
        import lcm  # the wheel; imported here so `rths` works without it for offline tasks

        self.msg = _gen.load()
        self.signer = None if key is None else (
            key if isinstance(key, _auth.Signer) else _auth.Signer.from_file(key))
        self.url = with_recv_buf(url)
        self.heartbeat_timeout = float(heartbeat_timeout)
        from . import sockfilter
        before = sockfilter.udp_sockets()
        self._lc = lcm.LCM(self.url)
        u = urgent_url(url)
        self._urg = lcm.LCM(u) if u else None   # HOLD/ABORT out, their acks in (docs/faults.md)
        self._cv = threading.Condition()
        self._tx_lock = threading.Lock()
        self._acks: dict[int, Ack] = {}
        self._chunk_acks: dict[int, object] = {}
        self._pending: set[int] = set()  # request ids awaited: late acks are dropped
        self._status: Optional[Status] = None
        self._faults: list[Fault] = []
        self._rec: Optional[list] = None
        self._telem_listeners: list = []
        self._req = random.getrandbits(40) << 16
        self.keepalive = bool(keepalive)
        self._ka_armed = None   # monotonic time of this client's last successful ARM/START
        self._ka_next = 0.0
        self._telem_fp = self.msg.telemetry._get_packed_fingerprint()
        self._tables: dict[int, ChannelTable] = {}  # table_id -> channel table (RTHS_CHANNELS)
        self._table: Optional[ChannelTable] = None  # the newest one received
        self._subs = [
            self._lc.subscribe(CH_ACK, self._on_ack),
            self._lc.subscribe(CH_CONFIG_ACK, self._on_chunk_ack),
            self._lc.subscribe(CH_STATUS, self._on_status),
            self._lc.subscribe(CH_TELEM, self._on_telem),
            self._lc.subscribe(CH_FAULT, self._on_fault),
            self._lc.subscribe(CH_CHANNELS, self._on_channels),
        ]
        if self._urg is not None:
            self._urg_sub = self._urg.subscribe(CH_ACK, self._on_ack)
        # the request channels are dropped in the kernel at our receive sockets (created by
        # the first subscription): a flood of the command channel costs this host nothing
        pm = re.match(r"^udpm://[^:?/]+(?::(\d+))?", url)
        port = int(pm.group(1) or 7667) if pm else None
        self.kernel_filter = port is not None and sockfilter.attach_to_new(before, port) > 0
        if self._urg is not None:
            sockfilter.attach_to_new(before, port + 1)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._pump, name="rths-link", daemon=True)
        self._thread.start()

    # ---- lifecycle ----
    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        for s in self._subs:
            try:
                self._lc.unsubscribe(s)
            except Exception:
                pass
        self._subs = []
        if self._urg is not None:
            try:
                self._urg.unsubscribe(self._urg_sub)
            except Exception:
                pass
        # drop the LCM instances: their sockets and pipes (~6 fds each) are released only
        # when the objects go (a long-running host creating clients would otherwise run
        # out of descriptors; tests/link/test_link_client_fds.py)
        self._urg_sub = None
        self._lc = None
        self._urg = None

    def __enter__(self) -> "Target":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _pump(self) -> None:
        import select
        fds = [self._lc.fileno()] + ([self._urg.fileno()] if self._urg is not None else [])
        poll = select.poll()  # not select(): no FD_SETSIZE (1024) limit on descriptor numbers
        for fd in fds:
            poll.register(fd, select.POLLIN)
        while not self._stop.is_set():
            ready = [fd for fd, _ in poll.poll(20)]
            if self._urg is not None and fds[1] in ready:
                self._urg.handle_timeout(0)       # urgent acks first
            if fds[0] in ready:
                for _ in range(64):               # bounded: the urgent socket is looked at again
                    if self._lc.handle_timeout(0) <= 0:
                        break
            self._keepalive_tick()

    def _keepalive_tick(self) -> None:
        """Host-lost keep-alive (pump thread): a ping nobody waits for."""
        if not self.keepalive or self._ka_armed is None:
            return
        now = time.monotonic()
        st = self._status
        active = st is not None and st.state_name in ("ARMED", "RUNNING")
        if not active and now - self._ka_armed > 1.0:
            self._ka_armed = None  # the run is over
            return
        if now < self._ka_next:
            return
        self._ka_next = now + KEEPALIVE_S
        m = self.msg.command()
        with self._cv:
            self._req += 1
            m.request_id = self._req  # not in _pending: its ack is dropped
        m.cmd = COMMANDS["ping"]
        try:
            self._publish(CH_COMMAND, m, urgent=True)   # a flood cannot make the host look lost
        except Exception:
            pass

    def _next_id(self) -> int:
        """A new request id, registered as awaited (before its request is sent)."""
        with self._cv:
            self._req += 1
            self._pending.add(self._req)
            return self._req

    # ---- handlers (pump thread) ----
    def _on_ack(self, ch, data):
        try:
            m = self.msg.ack.decode(data)
        except ValueError:
            return
        a = Ack(m.request_id, m.cmd, m.code, m.state, m.message)
        with self._cv:
            if a.request_id not in self._pending:
                return
            self._acks[a.request_id] = a
            self._cv.notify_all()

    def _on_chunk_ack(self, ch, data):
        try:
            m = self.msg.chunk_ack.decode(data)
        except ValueError:
            return
        with self._cv:
            if m.request_id not in self._pending:
                return
            self._chunk_acks[m.request_id] = m
            self._cv.notify_all()

    def _on_status(self, ch, data):
        try:
            m = self.msg.status.decode(data)
        except ValueError:
            return
        kw = {f.name: getattr(m, f.name) for f in fields(Status) if f.name != "received_at"}
        kw["config_id"] = _u32(kw["config_id"])
        kw["staged_id"] = _u32(kw["staged_id"])
        kw["rt_fifo"], kw["rt_mlock"] = bool(kw["rt_fifo"]), bool(kw["rt_mlock"])
        kw["auth_enabled"] = bool(kw["auth_enabled"])
        kw["auth_key_id"] = _u32(kw["auth_key_id"])
        st = Status(received_at=time.monotonic(), **kw)
        with self._cv:
            if self.signer is not None:
                self.signer.boot = st.boot_id  # sign for the boot we hear (docs/security.md)
            self._status = st
            self._cv.notify_all()

    def _on_fault(self, ch, data):
        try:
            m = self.msg.fault.decode(data)
        except ValueError:
            return
        with self._cv:
            self._faults.append(Fault(time.monotonic(), m.fault, m.tick, m.state, m.message))

    def _on_channels(self, ch, data):
        try:
            tab = ChannelTable.decode(self.msg.channel_table.decode(data))
        except (ValueError, AttributeError):
            return
        with self._cv:
            self._tables[tab.table_id] = tab
            self._table = tab
            self._cv.notify_all()

    def _on_telem(self, ch, data):
        # fast path: fingerprint, int64 first_seq, int32 table_id, int16 n_samples,
        # int16 n_channels, doubles
        h = TELEM_HEADER
        if len(data) < h or data[:8] != self._telem_fp:
            return
        first, tid, ns, nc = struct.unpack_from(">qihh", data, 8)
        if not (0 < ns <= 64 and 0 < nc <= 96) or len(data) != h + 8 * ns * nc:  # telemetry.lcm MAX_*
            return
        with self._cv:
            if self._rec is not None:
                self._rec.append(Batch(first, ns, nc, bytes(data[h:]), tid & 0xFFFFFFFF))
            for fn in self._telem_listeners:
                fn(first, ns, nc, data, tid & 0xFFFFFFFF)

    # ---- channel tables (RTHS_CHANNELS) ----
    @property
    def channel_table(self) -> Optional[ChannelTable]:
        """The newest channel table received (None before the first one)."""
        with self._cv:
            return self._table

    def table(self, table_id: int) -> Optional[ChannelTable]:
        with self._cv:
            return self._tables.get(table_id)

    def wait_table(self, timeout: float = 2.5) -> ChannelTable:
        """The next channel table (the target publishes one every second)."""
        deadline = time.monotonic() + timeout
        with self._cv:
            old = self._table
            while self._table is None or self._table is old:
                left = deadline - time.monotonic()
                if left <= 0:
                    if self._table is not None:
                        return self._table
                    raise TargetTimeout(f"no channel table (RTHS_CHANNELS) within {timeout} s")
                self._cv.wait(left)
            return self._table

    def add_telemetry_listener(self, fn) -> None:
        """fn(first_seq, n_samples, n_channels, message bytes, table_id) for every
        telemetry batch, called on the receive thread under the client's lock: it must
        only copy (the doubles start at TELEM_HEADER, big-endian, row-major)."""
        with self._cv:
            self._telem_listeners.append(fn)

    # ---- requests ----
    def _wait(self, table: dict, key: int, timeout: float):
        deadline = time.monotonic() + timeout
        with self._cv:
            try:
                while key not in table:
                    left = deadline - time.monotonic()
                    if left <= 0:
                        return None
                    self._cv.wait(left)
                return table.pop(key)
            finally:
                self._pending.discard(key)

    # ---- authentication (docs/security.md) ----
    def encode(self, channel: str, m) -> bytes:
        """m encoded for `channel`: signed with this client's key, or with a zero
        authentication tail when it has none."""
        return self.signer.sign(channel, m) if self.signer else _auth.unsigned(m)

    def _publish(self, channel: str, m, *, urgent: bool = False) -> None:
        # sign and send under one lock: counters reach the target in increasing order
        # even when several threads send requests (a lower one after a higher is 805)
        if (self.signer is not None and self.signer.boot == 0 and self._status is None
                and threading.current_thread() is not self._thread):
            self.status()  # the boot id comes with the first heartbeat
        with self._tx_lock:
            lc = self._urg if urgent and self._urg is not None else self._lc
            lc.publish(channel, self.encode(channel, m))

    def command_message(self, cmd):
        """A command message with a fresh, awaited request id (for send_raw)."""
        m = self.msg.command()
        m.request_id = self._next_id()
        m.cmd = COMMANDS[cmd] if isinstance(cmd, str) else int(cmd)
        return m

    def send_raw(self, channel: str, data: bytes, request_id: int, *, timeout: float = 1.0):
        """Publish already encoded bytes and wait for the answer to request_id: an Ack
        (command/gains) or a chunk_ack (config), None when none arrives.  For tests of
        forged, replayed and truncated messages."""
        with self._cv:
            self._pending.add(request_id)
        self._lc.publish(channel, bytes(data))
        return self._wait(self._chunk_acks if channel == CH_CONFIG else self._acks,
                          request_id, timeout)

    def request(self, cmd, *, timeout: float = 1.0, check: bool = True) -> Ack:
        """Send a command (name in COMMANDS or its number) and wait for its ack.
        check=True raises CommandError on a nonzero code; TargetTimeout without ack."""
        code = COMMANDS[cmd] if isinstance(cmd, str) else int(cmd)
        m = self.msg.command()
        m.request_id = self._next_id()
        m.cmd = code
        self._publish(CH_COMMAND, m, urgent=code in tuple(COMMANDS[c] for c in URGENT))
        a = self._wait(self._acks, m.request_id, timeout)
        if a is None:
            raise TargetTimeout(f"no ack for {cmd!r} within {timeout} s")
        if a.ok and code in (COMMANDS["arm"], COMMANDS["start"]):
            self._ka_armed = time.monotonic()  # host-lost keep-alive on
        if check and not a.ok:
            raise CommandError(a)
        return a

    def ping(self, timeout: float = 1.0) -> Ack:
        return self.request("ping", timeout=timeout)

    def load(self, **kw) -> Ack:
        return self.request("load", **kw)

    def arm(self, **kw) -> Ack:
        return self.request("arm", **kw)

    def start(self, **kw) -> Ack:
        return self.request("start", **kw)

    def stop(self, **kw) -> Ack:
        return self.request("stop", **kw)

    def hold(self, **kw) -> Ack:
        return self.request("hold", **kw)

    def abort(self, **kw) -> Ack:
        return self.request("abort", **kw)

    def reset(self, **kw) -> Ack:
        return self.request("reset", **kw)

    def disarm(self, **kw) -> Ack:
        return self.request("disarm", **kw)

    def gains(self, kind, values, *, actuator: int = 0, timeout: float = 1.0) -> Ack:
        """Send a gains update (kind: name in GAINS_KINDS or number); returns the ack
        (currently always code 807, "not supported yet")."""
        vals = [float(v) for v in np.atleast_1d(values)]
        if len(vals) > 8:
            raise ValueError("at most 8 gains values")
        if kind in ("comp_tau", 1) and vals:
            from ..schema import field  # the compensator delay's bounds, as the firmware checks them
            f = field("comp", "tau")
            if not (f["min"] <= vals[0] <= f["max"]):
                raise ValueError(f"compensator delay {vals[0]:g} s outside [{f['min']:g}, {f['max']:g}] s "
                                 f"({f['key']})")
        m = self.msg.gains()
        m.request_id = self._next_id()
        m.kind = GAINS_KINDS[kind] if isinstance(kind, str) else int(kind)
        m.actuator = int(actuator)
        m.n = len(vals)
        m.values = vals
        self._publish(CH_GAINS, m)
        a = self._wait(self._acks, m.request_id, timeout)
        if a is None:
            raise TargetTimeout(f"no ack for gains within {timeout} s")
        return a

    # ---- upload ----
    def send_chunk(self, *, upload_id: int, index: int, count: int, chunk_size: int, blob: bytes,
                   data: Optional[bytes] = None, timeout: float = 0.25,
                   blob_crc: Optional[int] = None):
        """Send one chunk (data overrides the blob's bytes, for fault injection; the
        chunk CRC is always that of the blob's bytes) and return its chunk_ack, or
        None when none arrived within timeout."""
        off = index * chunk_size
        part = blob[off: off + chunk_size]
        m = self.msg.config_chunk()
        m.request_id = self._next_id()
        m.upload_id = _i32(upload_id)
        m.index, m.count, m.chunk_size = index, count, chunk_size
        m.total_len = len(blob)
        m.blob_crc = _i32(zlib.crc32(blob) if blob_crc is None else blob_crc)
        m.chunk_crc = _i32(zlib.crc32(part))
        payload = part if data is None else data
        m.n = len(payload)
        m.data = payload
        self._publish(CH_CONFIG, m)
        return self._wait(self._chunk_acks, m.request_id, timeout)

    def check_schema(self, timeout: float = 2.0) -> None:
        """Refuse a target whose configuration schema differs from this host's."""
        from ..schema import SCHEMA_VERSION
        with self._cv:
            st = self._status
        if st is None:
            st = self.status(timeout)
        if st.schema_version != SCHEMA_VERSION:
            raise SchemaMismatch(
                f"the target's firmware speaks configuration schema {st.schema_version}, this rths "
                f"schema {SCHEMA_VERSION}: update the one that is older (rths --version, "
                "rths-target --version)")

    def upload(self, blob: bytes, *, chunk_size: int = CHUNK_MAX, ack_timeout: float = 0.25,
               final_timeout: float = 3.0, retries: int = 8,
               inject: Optional[Callable[[int, int], Optional[str]]] = None) -> UploadResult:
        """Upload a configuration blob in chunks; each chunk is resent when its ack is
        missing or the target rejected it as corrupted (up to `retries` times).  The
        last chunk's ack carries the validation result: a blob the firmware refuses
        raises UploadError and leaves the active configuration unchanged.
        inject(index, attempt) -> None | "drop" | "corrupt": test hook."""
        blob = bytes(blob)
        if not 0 < len(blob) <= 8 * 1024 * 1024:
            raise ValueError("blob must be 1 byte .. 8 MiB")
        self.check_schema()
        if not 0 < chunk_size <= CHUNK_MAX:
            raise ValueError(f"chunk_size must be 1 .. {CHUNK_MAX}")
        count = -(-len(blob) // chunk_size)
        if count > 4096:
            raise ValueError("more than 4096 chunks: use a larger chunk_size")
        upload_id = random.randint(1, 0x7FFFFFFF)
        t0 = time.monotonic()
        blob_crc = zlib.crc32(blob)
        resent, rejected, last = 0, [], None
        for index in range(count):
            final = index == count - 1
            for attempt in range(retries + 1):
                if attempt:
                    resent += 1
                what = inject(index, attempt) if inject else None
                off = index * chunk_size
                data = blob[off: off + chunk_size]
                if what == "drop":
                    time.sleep(ack_timeout)  # as if the datagram was lost
                    continue
                if what == "corrupt":
                    data = bytes([data[0] ^ 0xFF]) + data[1:]
                ack = self.send_chunk(upload_id=upload_id, index=index, count=count,
                                      chunk_size=chunk_size, blob=blob, data=data,
                                      timeout=final_timeout if final else ack_timeout,
                                      blob_crc=blob_crc)
                if ack is None:
                    continue
                if ack.code == E_LINK_CHECKSUM and not ack.complete:
                    rejected.append((index, ack.code))
                    continue
                if ack.code != 0:
                    raise UploadError(ack.code, ack.message, index)
                last = ack
                break
            else:
                raise TargetTimeout(f"chunk {index} of {count}: no ack after {retries + 1} attempts")
        if not last.complete:
            raise UploadError(-1, "target did not report the upload complete", count - 1)
        return UploadResult(upload_id, _u32(last.config_id), count, resent, rejected,
                            time.monotonic() - t0)

    # ---- status ----
    @property
    def last_status(self) -> Optional[Status]:
        with self._cv:
            return self._status

    @property
    def faults(self) -> list:
        with self._cv:
            return list(self._faults)

    def status(self, timeout: Optional[float] = None) -> Status:
        """The first heartbeat received after this call; TargetTimeout when none
        arrives within timeout (default heartbeat_timeout, 1 s)."""
        timeout = self.heartbeat_timeout if timeout is None else timeout
        t0 = time.monotonic()
        deadline = t0 + timeout
        with self._cv:
            while self._status is None or self._status.received_at < t0:
                left = deadline - time.monotonic()
                if left <= 0:
                    age = "never" if self._status is None else \
                        f"{time.monotonic() - self._status.received_at:.2f} s ago"
                    raise TargetTimeout(f"target not answering: no heartbeat within {timeout} s "
                                        f"(last {age})")
                self._cv.wait(left)
            return self._status

    def wait_state(self, *states: str, timeout: float = 5.0) -> Status:
        """Wait until a heartbeat reports one of `states` (names)."""
        deadline = time.monotonic() + timeout
        while True:
            st = self.status(timeout=max(0.05, min(self.heartbeat_timeout, deadline - time.monotonic())))
            if st.state_name in states:
                return st
            if time.monotonic() > deadline:
                raise TargetTimeout(f"state {st.state_name} after {timeout} s, wanted {states}")

    def arm_and_start(self, *, timeout: float = 30.0, poll: float = 0.02) -> Ack:
        """ARM, then START as soon as the arm ramp has finished (START is refused with
        701 while it runs, with no effect, so it is simply retried)."""
        self.arm()
        deadline = time.monotonic() + timeout
        while True:
            a = self.request("start", check=False)
            if a.ok:
                return a
            if a.state_name != "ARMED" or time.monotonic() > deadline:
                raise CommandError(a)
            time.sleep(poll)

    def run(self, blob: Optional[bytes] = None, *, timeout: float = 600.0,
            until: tuple = ("DONE", "HOLD", "ABORTED")) -> tuple:
        """The whole chain: [upload + load], ARM, START once the ramp is done, record
        until a state in `until`.  Returns (UploadResult or None, Recording)."""
        up = None
        if blob is not None:
            up = self.upload(blob)
            self.load()
        self.start_recording()
        try:
            self.arm_and_start()
            rec = self.record(until=until, timeout=timeout)
        except BaseException:
            self.stop_recording()
            raise
        return up, rec

    # ---- telemetry ----
    def start_recording(self) -> None:
        with self._cv:
            self._rec = []

    def stop_recording(self, table_wait: float = 1.5) -> Recording:
        """The recording so far, laid out by the channel table of its last batch (a batch
        whose table has not arrived yet is waited for up to table_wait s: the target
        publishes its table every second)."""
        with self._cv:
            batches, self._rec = self._rec or [], None
        deadline = time.monotonic() + table_wait
        with self._cv:
            while any(_unknown(b, self._tables) for b in batches) and time.monotonic() < deadline:
                self._cv.wait(0.05)
            tables = dict(self._tables)
        return _assemble(batches, tables)

    def record(self, *, until: tuple = ("DONE", "HOLD", "ABORTED"), timeout: float = 600.0,
               settle: float = 0.3) -> Recording:
        """Record (recording must have been started, or starts now) until a heartbeat
        reports a state in `until`, then `settle` s more so the tail arrives."""
        with self._cv:
            if self._rec is None:
                self._rec = []
        self.wait_state(*until, timeout=timeout)
        time.sleep(settle)
        return self.stop_recording()



def _unknown(b, tables) -> bool:
    tid = getattr(b, "table_id", None)
    return tid is not None and tid not in tables and tid != ChannelTable.whole().table_id


def batch_table(b, tables: dict) -> ChannelTable:
    """The channel table of batch b (a batch without a table id, or of the whole table's
    id, is laid out by the whole table of this host)."""
    tid = getattr(b, "table_id", None)
    if tid is not None and tid in tables:
        return tables[tid]
    w = ChannelTable.whole()
    if tid is None or tid == w.table_id:
        return w
    raise LinkError(f"telemetry batch at seq {b[0]} has channel table {tid:08x}, never received "
                    f"on {CH_CHANNELS}")


def _assemble(batches: list, tables: Optional[dict] = None) -> Recording:
    """Batches -> one Recording: sorted by sequence number, duplicates dropped, gaps
    counted.  The layout is the channel table of the last batch (the run's
    configuration); a batch of another table (e.g. sent just before a LOAD) is mapped by
    channel name, NaN where it lacks a channel."""
    tables = tables or {}
    if not batches:
        w = ChannelTable.whole()
        return Recording(np.zeros(0, np.int64), np.zeros((0, len(w.names))), list(w.names), 0, [], 0,
                         0, list(w.units), list(w.descriptions), w)
    last = max(batches, key=lambda b: b[0])
    tab = batch_table(last, tables)
    if getattr(last, "table_id", None) is None:   # a batch of unknown layout (tests): its width
        nc = max(b[2] for b in batches)
        tab = ChannelTable(0, 0, tab.schema_version, tab.n_table, tab.index[:nc], tab.names[:nc],
                           tab.units[:nc], tab.descriptions[:nc])
    nc = len(tab.names)
    seqs, rows = [], []
    for b in batches:
        first, ns, ncb, raw = b
        a = np.frombuffer(raw, dtype=">f8").reshape(ns, ncb).astype(np.float64)
        bt = tab if getattr(b, "table_id", None) is None else batch_table(b, tables)
        if bt.table_id != tab.table_id and getattr(b, "table_id", None) is not None:
            pos = {name: k for k, name in enumerate(bt.names)}
            out = np.full((ns, nc), np.nan)
            for j, name in enumerate(tab.names):
                if name in pos:
                    out[:, j] = a[:, pos[name]]
            a = out
        elif ncb != nc:
            a = np.pad(a, ((0, 0), (0, nc - ncb))) if ncb < nc else a[:, :nc]
        seqs.append(np.arange(first, first + ns, dtype=np.int64))
        rows.append(a)
    seq = np.concatenate(seqs)
    data = np.vstack(rows)
    order = np.argsort(seq, kind="stable")
    seq, data = seq[order], data[order]
    keep = np.concatenate([[True], np.diff(seq) != 0])
    dups = int((~keep).sum())
    seq, data = seq[keep], data[keep]
    d = np.diff(seq)
    gaps = [(int(seq[i] + 1), int(d[i] - 1)) for i in np.nonzero(d > 1)[0]]
    lost = int(sum(g[1] for g in gaps))
    return Recording(seq, data, list(tab.names), lost, gaps, len(batches), dups,
                     list(tab.units), list(tab.descriptions), tab)
