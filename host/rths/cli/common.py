"""What the command groups share: exit codes, link and --set options, loading a test."""
from __future__ import annotations

import sys
import time
from pathlib import Path

EXIT_OK, EXIT_FAIL, EXIT_USAGE, EXIT_TIMEOUT = 0, 1, 2, 3
EXIT_UNSTABLE = 4     # rths check: the loop is predicted unstable
EXIT_DISK = 5         # the run file could not be finished (disk full, I/O error): data kept
DEFAULT_URL = "udpm://239.255.76.67:7667?ttl=0"
EPILOG = ("exit codes: 0 ok, 1 rejected/failed, 2 usage, invalid test file or key file, "
          "3 target timeout, 5 disk full or write error (the run data written so far is kept)")


class OutputExists(ValueError):
    """An output file exists and --overwrite was not given (exit 2)."""


def check_output(path, a) -> None:
    """Refuse to overwrite an existing output file unless --overwrite."""
    if path is not None and Path(path).exists() and not getattr(a, "overwrite", False):
        raise OutputExists(f"{path} exists: refusing to overwrite it (give --overwrite, or another -o)")


def overwrite_opt(p):
    p.add_argument("--overwrite", action="store_true", help="replace existing output files")


def link_opts(p):
    p.add_argument("--lcm-url", default=DEFAULT_URL, help=f"LCM provider (default {DEFAULT_URL})")
    p.add_argument("--timeout", type=float, default=3.0,
                   help="seconds to wait for the target's first heartbeat (default 3); exit 3 then")
    p.add_argument("--key", metavar="FILE",
                   help="link key file (mode 0600) signing every message; default: $RTHS_KEY, then "
                        "~/.config/rths/link.key if it exists; none: unauthenticated (docs/security.md)")


def set_opt(p):
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a key of the test file (dotted path, TOML value), e.g. "
                        "--set 'test.duration=\"20 s\"' --set safety.overrun_budget=100; repeatable")


AUTH_CODES = (804, 805, 808)
_key_used = "none"     # what this process signs with (set by target()), for the messages


def key_hint(code: int) -> str:
    """What to do about an authentication refusal, naming the key used."""
    if code not in AUTH_CODES:
        return ""
    if _key_used == "none":
        return ("; this command had no key: give --key FILE, set $RTHS_KEY, or install "
                "~/.config/rths/link.key (docs/security.md)")
    if code == 804:
        return f"; key used: {_key_used} (wrong key or key id for this target?)"
    if code == 808:
        return f"; key used: {_key_used}; the target restarted: run the command again"
    return f"; key used: {_key_used}"


def link_exit(e) -> int:
    """Exit code and message of a link error (LinkError and its kinds)."""
    from ..link import CommandError, TargetTimeout, UploadError
    if isinstance(e, TargetTimeout):
        print(f"rths: target timeout: {e}", file=sys.stderr)
        return EXIT_TIMEOUT
    if isinstance(e, CommandError):
        a = e.ack
        print(f"rths: {a.cmd_name} refused: code {a.code} ({a.message}), state {a.state_name}"
              + key_hint(a.code), file=sys.stderr)
    elif isinstance(e, UploadError):
        print(f"rths: upload rejected: code {e.code} ({e.message})" + key_hint(e.code), file=sys.stderr)
    else:
        print(f"rths: link error: {e}", file=sys.stderr)
    return EXIT_FAIL


def parse_sets(sets):
    """--set KEY=VALUE -> override ops (VALUE is a TOML value; a bare word is a string)."""
    import tomllib
    from .. import testdesc
    ops = []
    for item in sets or []:
        key, eq, value = item.partition("=")
        if not eq or not key.strip():
            raise testdesc.TestFileError(f"--set {item!r}: expected KEY=VALUE, e.g. "
                                         f"test.duration='\"20 s\"' or safety.overrun_budget=100")
        try:
            v = tomllib.loads(f"v = {value}")["v"]
        except tomllib.TOMLDecodeError:
            v = value
        ops.append(["set", key.strip(), v])
    return ops


def load_test(path, sets=None, real_target: bool = False):
    """(TestDesc, blob, toml text); TestFileError (exit 2) when invalid.  `sets`: --set
    KEY=VALUE overrides applied to the file's keys before validation (recorded in the
    text kept in the run file).  The description's warnings go to stderr (never silent).
    real_target: a test for a real target must state every actuator's stroke, velocity
    and force limits (the SIL may run on their defaults: it says so)."""
    import tomllib
    from .. import testdesc
    from ..blob import BlobError
    text = Path(path).read_text() if Path(path).exists() else None
    ops = parse_sets(sets)
    if not ops or text is None:          # a missing file: testdesc names it
        desc = testdesc.load(path)
    else:
        from ..overrides import OverrideError, apply_overrides
        try:
            data = apply_overrides(tomllib.loads(text), ops)
        except OverrideError as e:
            raise testdesc.TestFileError(str(e)) from None
        desc = testdesc.parse(data, Path(path).resolve())
        text += "\n# rths --set overrides applied to this file:\n" + "".join(
            f"#   {k} = {v!r}\n" for _, k, v in ops)
    try:
        blob = testdesc.compile_blob(desc)
    except BlobError as e:
        raise testdesc.TestFileError(f"{path}: {e}") from None
    for w in desc.warnings:
        print(f"rths: warning: {w}", file=sys.stderr)
    if desc.defaulted_limits:
        keys = ", ".join(desc.defaulted_limits)
        if real_target:
            raise testdesc.TestFileError(
                f"{path}: a test for a real target must state every actuator limit: {keys} "
                "missing (e.g. stroke = \"0.25 m\", velocity = \"0.5 m/s\", force = \"50 kN\")")
        print(f"rths: note: limits left at their defaults (the SIL accepts them, rths run will "
              f"not): {keys}", file=sys.stderr)
    return desc, blob, text


def default_out(test, kind):
    return Path("runs") / f"{Path(test).stem}-{kind}-{time.strftime('%Y%m%d-%H%M%S')}.h5"


def target(a, timeout=None, *, warn: bool = True):
    """A connected Target client (its first heartbeat received), or TargetTimeout.
    It signs with the key of keys.find_key (--key, $RTHS_KEY, the per-user default);
    KeyFileError (exit 2) when that file is refused.  Warns on stderr when the target
    runs unauthenticated, or requires a key this command does not have."""
    global _key_used
    from ..keys import find_key, load_key
    from ..link import Target
    from ..link.auth import Signer
    path, source = find_key(getattr(a, "key", None))
    signer = None
    if path is not None:
        kid, key = load_key(path)                 # KeyFileError names the file
        signer = Signer(key, kid)
        _key_used = f"{path} (from {source}, key id {kid})" if source != str(path) else \
            f"{path} (key id {kid})"
    else:
        _key_used = "none"
    t = Target(a.lcm_url, key=signer)
    try:
        st = t.status(timeout=timeout if timeout is not None else a.timeout)
    except BaseException:
        t.close()
        raise
    if warn and not st.auth_enabled:
        print("rths: WARNING: the target runs UNAUTHENTICATED (no --key): anyone on its network can "
              "command it (docs/security.md)", file=sys.stderr)
    elif warn and signer is None:
        print(f"rths: WARNING: the target requires a key (key id {st.auth_key_id}) and this command "
              "has none: its requests will be refused (--key FILE, $RTHS_KEY, ~/.config/rths/link.key)",
              file=sys.stderr)
    elif warn and signer is not None and st.auth_key_id != signer.key_id:
        print(f"rths: WARNING: the target's key id is {st.auth_key_id}, this command signs with key id "
              f"{signer.key_id} ({path}): its requests will be refused", file=sys.stderr)
    return t


class SpoolPump:
    """While a Target client records, copy its telemetry batches to a run spool every
    0.25 s (rths.runfile.RunSpool: fsync'ed at least every second), so a crash, a power
    loss or a full disk keeps every sample up to the last flush."""

    def __init__(self, t, path, attrs=None, period: float = 0.25):
        import threading
        from .. import runfile
        from ..link.client import telemetry_channels
        self.t = t
        self.names = telemetry_channels()
        self.spool = runfile.RunSpool(path, ["seq"] + self.names, attrs=attrs)
        self.k = 0
        self.period = period
        self._stop = threading.Event()
        self._th = threading.Thread(target=self._run, name="rths-spool", daemon=True)
        self._th.start()

    def _run(self):
        while not self._stop.wait(self.period):
            self.drain()

    def drain(self):
        import numpy as np
        with self.t._cv:
            rec = self.t._rec
            new = rec[self.k:] if rec is not None else []
            self.k += len(new)
        pos = {n: j + 1 for j, n in enumerate(self.names)}
        for i, b in enumerate(new):
            first, ns, nc, raw = b
            cols = self._columns(b, nc, pos)
            if cols is None:                      # its channel table has not arrived yet: next time
                with self.t._cv:
                    self.k -= len(new) - i
                break
            a = np.full((ns, 1 + len(self.names)), np.nan)
            a[:, 0] = first + np.arange(ns)
            a[:, cols] = np.frombuffer(raw, dtype=">f8").reshape(ns, nc)[:, :len(cols)]
            self.spool.append(a)

    def _columns(self, b, nc, pos):
        """Spool columns of batch b's channels (its channel table: the configuration's
        channels, docs/target-pc.md "Channels with names on the bus"); None when unknown."""
        tid = getattr(b, "table_id", None)
        tab = self.t.table(tid) if tid is not None else None
        if tab is not None:
            return [pos[n] for n in tab.names if n in pos][:nc]
        from ..link.client import ChannelTable
        if tid is None or tid == ChannelTable.whole().table_id:
            return list(range(1, 1 + min(nc, len(self.names))))
        return None

    def stop(self):
        """Stop copying (after a last drain); the spool stays open for runfile.finish."""
        self._stop.set()
        self._th.join(timeout=2.0)
        self.drain()
        self.spool.flush()
        return self.spool


class DeferInterrupts:
    """Within the block a Ctrl-C only prints that the run file is being written (the
    first Ctrl-C already asked for HOLD): a second one 0.3 s later must not lose the run."""

    def __init__(self, what="rths"):
        self.what = what

    def __enter__(self):
        import signal
        self.old = signal.getsignal(signal.SIGINT)
        try:
            signal.signal(signal.SIGINT, lambda *_: print(
                f"\n{self.what}: still writing the run file; Ctrl-C is ignored until it is done",
                file=sys.stderr))
        except ValueError:                       # not the main thread: nothing to defer
            self.old = None
        return self

    def __exit__(self, *exc):
        import signal
        if self.old is not None:
            signal.signal(signal.SIGINT, self.old)
        return False


def report_disk_full(e) -> int:
    """Message of a runfile.DiskFull and exit code 5."""
    print(f"rths: DISK FULL or write error: {e}", file=sys.stderr)
    return EXIT_DISK
