"""Run files: one HDF5 file per run (real or SIL), optionally a MATLAB .mat beside it.

Layout (every dataset in SI; h5py):

    /                       attrs: format = "rths-run", format_version = 1, kind = "run" | "sil",
                                   test_name, created (UTC ISO 8601), rate_hz, dt (s, tick),
                                   rths_version, git_describe (or ""), lcm_url (runs)
    /channels/<name>        one float64 dataset per telemetry channel the configuration
                            uses (the channel table sent by the target, rths/telem_select.h:
                            t, state, act0.target, act0.cmd, act0.disp, act0.force, mon0.. ;
                            plus truth.* for SIL), gzip-compressed (shuffle), attrs: unit,
                            description (DOFs and actuators numbered as in the TOML, from 1);
                            group attrs: dt (s), n_samples
    /channels/seq           telemetry sequence numbers (int64) of the samples
    /config/test_toml       the TOML text of the test description (string)
    /config/blob            the configuration blob bytes (uint8), attrs: crc32, config_id
    /summary                attrs: samples_expected (RUNNING samples, duration x rate),
                                   samples_received (RUNNING samples in the file),
                                   samples_total, samples_lost (gaps in the sequence numbers,
                                   whole recording), gaps (JSON list [first_seq, count]),
                                   duplicates, final_state, fault, fault_name, NPE_pct, RMS_pct,
                                   peak_drift_m (JSON: per monitored story), and more (emulator and
                                   target counters when known, JSON in attrs 'target_status',
                                   'emulator_stats')

A loss is recorded (samples_lost, gaps), never hidden: the channels hold exactly the
samples received.

Writing (docs/faults.md "A full disk"): the HDF5 file is built in memory and written to
``.<name>.partial`` beside the target name, fsync'ed and renamed into place: a run file is
either whole or absent, and HDF5 never sees a failing disk.  During a run the samples go
to an append-only **spool** first (``<name>.spool``, RunSpool): a header, then rows of
little-endian float64 (seq + the channels), fsync'ed at least every second, so after a
crash or a power loss everything up to the last flush can be read back with
``read_spool``.  The spool is removed once the run file is written.  When the disk is full
(ENOSPC) the spool keeps every whole row written before that and is left in place; the
writer raises DiskFull naming it and how many samples it holds (the CLI exits 5).
  ``host/rths/report.py``'s ``report_from_h5`` reads it directly
(desired = act0.target, measured = act0.disp, force = act0.force; /channels/x_d, x_m, f_m
are soft links to them, the names report_from_h5 looks for first).
"""
from __future__ import annotations

import datetime as _dt
import errno
import json
import os
import struct
import subprocess
import time
import zlib
from pathlib import Path

import numpy as np

from . import __version__, channels

FORMAT_VERSION = 1
DESIRED, MEASURED, FORCE = "act0.target", "act0.disp", "act0.force"
TRUTH_UNITS = {"disp": ("m", "emulator truth: noise-free displacement"),
               "force": ("N", "emulator truth: noise-free force"),
               "vel": ("m/s", "emulator truth: actuator velocity")}
REPO = Path(__file__).resolve().parents[2]


_GIT = {}


def prefetch_git_describe() -> None:
    """Start `git describe` in the background (a command calls this before its run, so
    the answer is there when the run file is written)."""
    if "proc" in _GIT or "value" in _GIT:
        return
    try:
        _GIT["proc"] = subprocess.Popen(["git", "-C", str(REPO), "describe", "--always", "--dirty", "--tags"],
                                        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    except OSError:
        _GIT["value"] = ""


def git_describe() -> str:
    """`git describe --always --dirty --tags` of the package's checkout ("" outside git),
    asked once per process."""
    if "value" in _GIT:
        return _GIT["value"]
    prefetch_git_describe()
    p = _GIT.pop("proc", None)
    v = ""
    if p is not None:
        try:
            out, _ = p.communicate(timeout=5)
            v = out.strip() if p.returncode == 0 else ""
        except (OSError, subprocess.SubprocessError):
            p.kill()
            p.wait()
    _GIT["value"] = v
    return v


def _units() -> dict:
    u = {name: (unit, desc) for name, unit, desc in channels.table()}
    for k in range(2):
        for q, (unit, desc) in TRUTH_UNITS.items():
            u[f"truth.act{k}.{q}"] = (unit, desc)
    return u


# ---- content (units, descriptions, compression, the .mat layout) --------------------------
COMPRESSION = {"compression": "gzip", "compression_opts": 4, "shuffle": True}


def dataset_options(n: int) -> dict:
    """h5py create_dataset options of a channel: gzip level 4 with shuffle, chunked, no
    object time stamps (the same samples give the same bytes)."""
    return dict(COMPRESSION, chunks=(min(max(n, 1), 65536),), track_times=False) if n > 0 else {"track_times": False}


def channel_descriptions(names, monitor=None) -> dict:
    """name -> (unit, description), numbered as in the TOML: actuators and monitored DOFs
    from 1 (the schema's channel table counts actuators from 0 in its names: act0 is the
    test file's first [[actuator]]).  monitor: the monitored DOFs, 0-based (TestDesc.monitor)."""
    import re
    u = _units()
    out = {}
    for name in names:
        unit, desc = u.get(name, ("1", "sequence number" if name == "seq" else ""))
        m = re.match(r"^act(\d+)\.", name)
        if m:
            k = int(m.group(1))
            desc = re.sub(rf"\b(actuator|MR damper) {k}\b", lambda g: f"{g.group(1)} {k + 1}", desc)
        m = re.match(r"^mon(\d+)$", name)
        if m:
            k = int(m.group(1))
            if monitor is not None and k < len(monitor):
                desc = f"displacement of DOF {int(monitor[k]) + 1} (monitor.dofs entry {k + 1})"
            else:
                desc = f"displacement of the monitored DOF number {k + 1} of monitor.dofs (in file order)"
        m = re.match(r"^truth\.act(\d+)\.(\w+)$", name)
        if m:
            desc = f"{desc} (actuator {int(m.group(1)) + 1})"
        out[name] = (unit, desc)
    return out


def _matval(v):
    """A summary/metadata value for savemat: numbers stay numbers, lists of numbers become
    arrays, lists of strings cell arrays, dicts structs, None an empty array."""
    if v is None:
        return np.zeros((0, 0))
    if isinstance(v, (bool, np.bool_)):
        return int(v)
    if isinstance(v, dict):
        return {_matkey(k): _matval(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        if all(isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool) for x in v):
            return np.asarray(v, dtype=float)
        if all(isinstance(x, str) for x in v):
            return np.asarray(v, dtype=object)
        if all(isinstance(x, (list, tuple)) for x in v):
            try:
                return np.asarray(v, dtype=float)
            except (TypeError, ValueError):
                pass
        return np.asarray([_matval(x) for x in v], dtype=object)
    return v


def _h5attr(v):
    """A summary value as an HDF5 attribute: numbers as numbers, a list of numbers as an
    array, a list of strings as a string array; dicts and mixed lists as JSON text."""
    if v is None:
        return ""
    if isinstance(v, (list, tuple)) and v and all(
            isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool) for x in v):
        return np.asarray(v, dtype=float)
    if isinstance(v, (list, tuple)) and v and all(isinstance(x, str) for x in v):
        import h5py
        return np.asarray(v, dtype=h5py.string_dtype())
    if isinstance(v, (dict, list, tuple)):
        return json.dumps(v)
    return v


def _matkey(k: str) -> str:
    import re
    k = re.sub(r"\W", "_", str(k))
    return k if k[:1].isalpha() else "x" + k


class DiskFull(OSError):
    """The run file could not be written (ENOSPC or another write error).  .spool: the
    spool that holds the samples written so far (None if there is none), .rows: how many."""

    def __init__(self, msg, spool=None, rows=0, err=errno.ENOSPC):
        super().__init__(err, msg)
        self.spool, self.rows, self.msg = spool, rows, msg

    def __str__(self):
        return self.msg


def _write_all(fd: int, data) -> int:
    """os.write until done; returns the bytes written (OSError carries how far it got)."""
    mv = memoryview(data).cast("B")
    done = 0
    while done < len(mv):
        try:
            done += os.write(fd, mv[done:])
        except InterruptedError:
            continue
        except OSError as e:
            e.written = done
            raise
    return done


def _atomic_write(path: Path, image: bytes) -> None:
    """path gets image, or stays as it was: .<name>.partial, fsync, rename, fsync folder."""
    tmp = path.with_name(f".{path.name}.partial")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_CLOEXEC, 0o644)
    try:
        _write_all(fd, image)
        os.fsync(fd)
    except OSError:
        os.close(fd)
        tmp.unlink(missing_ok=True)
        raise
    os.close(fd)
    os.replace(tmp, path)
    try:
        dfd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except OSError:
        pass


def write(path, data: dict, *, toml_text: str = "", blob: bytes = b"", summary: dict | None = None,
          attrs: dict | None = None, mat: bool = False, monitor=None) -> Path:
    """Write a run file.  data: channel name -> 1-D array (all the same length; 'seq'
    optional).  summary: figures for /summary (numbers and lists of numbers as numbers;
    dicts as JSON).  monitor: the monitored DOFs (0-based) for the descriptions of mon*.
    Returns the path; with mat=True also writes <path>.mat (scipy.io.savemat).  Atomic
    (built in memory, .partial + rename); OSError (e.g. ENOSPC) leaves no partial file behind."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    image, cols = _image(data, toml_text=toml_text, blob=blob, summary=summary, attrs=attrs,
                         monitor=monitor)
    _atomic_write(path, image)
    if mat:
        write_mat(path.with_suffix(".mat"), cols, summary or {}, toml_text,
                  metadata=run_metadata(attrs), monitor=monitor)
    return path


def run_metadata(attrs: dict | None) -> dict:
    """The run's metadata for the .mat (numbers as numbers): format, versions, rate, dt,
    and the attributes of the run (test name, kind, LCM URL, ...)."""
    from .schema import SCHEMA_VERSION
    rate = float((attrs or {}).get("rate_hz", 0.0) or 0.0)
    meta = {"format": "rths-run", "format_version": FORMAT_VERSION, "rths_version": __version__,
            "git_describe": git_describe(), "schema_version": SCHEMA_VERSION,
            "dt": 1.0 / rate if rate > 0 else None}
    meta.update(attrs or {})
    return meta


def _image(data: dict, *, toml_text: str = "", blob: bytes = b"", summary: dict | None = None,
           attrs: dict | None = None, monitor=None):
    """(bytes of the HDF5 file, the channel columns), built in memory (h5py core driver)."""
    import h5py
    units = _units()
    cols = {k: np.asarray(v) for k, v in data.items() if np.ndim(v) == 1}
    n = len(next(iter(cols.values()))) if cols else 0
    rate = float((attrs or {}).get("rate_hz", 0.0))
    f = h5py.File(f"rths-run-{os.getpid()}-{time.monotonic_ns()}.h5", "w", driver="core",
                  backing_store=False)
    with f:
        f.attrs["format"] = "rths-run"
        f.attrs["format_version"] = FORMAT_VERSION
        f.attrs["created"] = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
        f.attrs["rths_version"] = __version__
        f.attrs["git_describe"] = git_describe()
        for k, v in (attrs or {}).items():
            f.attrs[k] = v
        if rate > 0:
            f.attrs["dt"] = 1.0 / rate
        g = f.create_group("channels", track_order=True)  # table order
        g.attrs["n_samples"] = n
        if rate > 0:
            g.attrs["dt"] = 1.0 / rate
        units = channel_descriptions(cols, monitor)
        for name, v in cols.items():
            if len(v) != n:
                raise ValueError(f"channel {name}: {len(v)} samples, expected {n}")
            d = g.create_dataset(name, data=v.astype(np.int64 if name == "seq" else np.float64),
                                 **dataset_options(n))
            unit, desc = units[name]
            d.attrs["unit"] = unit
            d.attrs["description"] = desc
        # aliases report_from_h5 finds by default (soft links, no copy)
        for alias, name in (("x_d", DESIRED), ("x_m", MEASURED), ("f_m", FORCE)):
            if name in cols:
                g[alias] = h5py.SoftLink(f"/channels/{name}")
        c = f.create_group("config")
        c.create_dataset("test_toml", data=toml_text, dtype=h5py.string_dtype())
        b = c.create_dataset("blob", data=np.frombuffer(blob, dtype=np.uint8))
        b.attrs["crc32"] = zlib.crc32(blob) & 0xFFFFFFFF
        if len(blob) >= 20:
            b.attrs["config_id"] = int.from_bytes(blob[16:20], "little")
        s = f.create_group("summary")
        for k, v in (summary or {}).items():
            s.attrs[k] = _h5attr(v)
        f.flush()
        image = f.id.get_file_image()
    return image, cols


# ---- the spool: run data on disk while the run goes on ---------------------------------
SPOOL_MAGIC = b"RTHSSPL1"
SPOOL_FLUSH_S = 1.0   # fsync at least this often while appending


def spool_path(path) -> Path:
    p = Path(path)
    return p.with_name(p.name + ".spool")


class RunSpool:
    """Append-only spool of one run: SPOOL_MAGIC, u32 header length, a JSON header
    ({"format": "rths-spool", "version": 1, "columns": [...], "attrs": {...}}) padded
    to 8 bytes, then rows of len(columns) little-endian float64.  A row is whole or
    absent (the file is cut back to whole rows after a failed write).  After ENOSPC the
    spool stops growing (.full; later rows are counted in .dropped) and keeps what it has."""

    def __init__(self, path, columns, attrs: dict | None = None, flush_s: float = SPOOL_FLUSH_S):
        self.final = Path(path)
        self.final.parent.mkdir(parents=True, exist_ok=True)
        self.path = spool_path(self.final)
        self.columns = list(columns)
        self.ncols = len(self.columns)
        self.rows = 0
        self.dropped = 0
        self.full = None            # the OSError that stopped it
        self.flush_s = flush_s
        self._t_flush = time.monotonic()
        head = json.dumps({"format": "rths-spool", "version": 1, "columns": self.columns,
                           "attrs": attrs or {}}, default=str).encode()
        head += b" " * (-(len(SPOOL_MAGIC) + 4 + len(head)) % 8)
        self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_CLOEXEC, 0o644)
        self._base = len(SPOOL_MAGIC) + 4 + len(head)
        self._header_ok = False
        try:
            _write_all(self._fd, SPOOL_MAGIC + struct.pack("<I", len(head)) + head)
            os.fsync(self._fd)
            self._header_ok = True
        except OSError as e:
            self._stop(e, 0)

    def _stop(self, e: OSError, partial_bytes: int) -> None:
        """A write failed: cut back to whole rows, flush what is there, stop growing."""
        self.full = e
        try:
            size = self._base + self.rows * 8 * self.ncols if self._header_ok else 0
            os.ftruncate(self._fd, size)
            os.fsync(self._fd)
        except OSError:
            pass

    def append(self, rows) -> None:
        """Rows (n x len(columns)) at the end; fsync when the last one is > flush_s ago."""
        a = np.ascontiguousarray(np.asarray(rows, dtype="<f8").reshape(-1, self.ncols))
        if self.full is not None:
            self.dropped += len(a)
            return
        try:
            _write_all(self._fd, a)
            self.rows += len(a)
        except OSError as e:
            whole = getattr(e, "written", 0) // (8 * self.ncols)
            self.rows += whole
            self.dropped += len(a) - whole
            self._stop(e, getattr(e, "written", 0))
            return
        if time.monotonic() - self._t_flush >= self.flush_s:
            self.flush()

    def flush(self) -> None:
        if self.full is None:
            try:
                os.fsync(self._fd)
            except OSError as e:
                self._stop(e, 0)
        self._t_flush = time.monotonic()

    def close(self, remove: bool = False) -> None:
        if self._fd is not None:
            self.flush()
            os.close(self._fd)
            self._fd = None
        if remove:
            self.path.unlink(missing_ok=True)


def read_spool(path) -> dict:
    """A spool read back: {'columns': {name: array}, 'attrs': {...}, 'rows': n} (every
    whole row on disk, in the order written; a torn last row is ignored)."""
    raw = Path(path).read_bytes()
    if raw[:8] != SPOOL_MAGIC:
        raise ValueError(f"{path}: not an rths spool")
    (hl,) = struct.unpack_from("<I", raw, 8)
    head = json.loads(raw[12:12 + hl].decode())
    cols = head["columns"]
    body = raw[12 + hl:]
    n = len(body) // (8 * len(cols))
    a = np.frombuffer(body[:n * 8 * len(cols)], dtype="<f8").reshape(n, len(cols))
    return {"columns": {c: a[:, k].copy() for k, c in enumerate(cols)}, "attrs": head["attrs"], "rows": n}


def write_spooled(path, data: dict, *, columns=None, **kw) -> Path:
    """A whole run at once, the spool way (rths sil): the samples go to the spool in
    one-second blocks, then the run file is written and the spool removed.  DiskFull
    (spool kept, naming it and its rows) when the disk fills."""
    path = Path(path)
    cols = columns or [k for k, v in data.items() if np.ndim(v) == 1]
    n = len(data[cols[0]]) if cols else 0
    rate = float((kw.get("attrs") or {}).get("rate_hz", 0.0)) or 1024.0
    sp = RunSpool(path, cols, attrs=kw.get("attrs"))
    step = max(1, int(rate))
    for k in range(0, n, step):
        sp.append(np.stack([np.asarray(data[c][k:k + step], dtype=float) for c in cols], 1))
    return finish(sp, data, **kw)


def finish(sp: RunSpool, data: dict, **kw) -> Path:
    """End a spooled run: write the run file (atomic), then remove the spool.  DiskFull
    when the spool or the run file hit a write error: the spool stays, holding sp.rows
    whole samples."""
    sp.close()
    if sp.full is not None:
        raise DiskFull(f"{sp.final}: {sp.full.strerror or sp.full}: the run file was not written; "
                       f"{sp.rows} samples (every one before the disk filled) are kept in {sp.path} "
                       f"(rths.runfile.read_spool)", spool=sp.path, rows=sp.rows,
                       err=sp.full.errno or errno.EIO)
    try:
        p = write(sp.final, data, **kw)
    except OSError as e:
        raise DiskFull(f"{sp.final}: {e.strerror or e}: the run file was not written; all {sp.rows} "
                       f"samples are kept in {sp.path} (rths.runfile.read_spool)",
                       spool=sp.path, rows=sp.rows, err=e.errno or errno.EIO) from None
    sp.close(remove=True)
    return p


def write_mat(path, cols: dict, summary: dict, toml_text: str = "", metadata: dict | None = None,
              monitor=None) -> Path:
    """MATLAB .mat: structs 'channels' (field names with '.' -> '_': channels.act0_disp),
    'units' and 'descriptions' with the same field names (units.act0_disp = 'm'),
    'metadata' (test name, versions, rate, ...) and 'summary' with numbers as numbers
    (lists as arrays, labels as cell arrays), and the test's TOML text 'test_toml'."""
    from scipy.io import savemat
    ch = {k.replace(".", "_"): np.asarray(v, dtype=float) for k, v in cols.items()}
    ud = channel_descriptions(cols, monitor)
    units = {k.replace(".", "_"): ud[k][0] for k in cols}
    descs = {k.replace(".", "_"): ud[k][1] for k in cols}
    meta = {_matkey(k): _matval(v) for k, v in (metadata or {}).items()}
    sm = {_matkey(k): _matval(v) for k, v in summary.items()}
    savemat(str(path), {"channels": ch, "units": units, "descriptions": descs, "metadata": meta,
                        "summary": sm, "test_toml": toml_text},
            long_field_names=True, do_compression=True)
    return Path(path)


def read(path) -> dict:
    """Read a run file back: {'channels': {name: array}, 'units': {name: unit},
    'attrs': {...}, 'summary': {...} (JSON values decoded), 'toml': str, 'blob': bytes}."""
    import h5py
    with h5py.File(path, "r") as f:
        g = f["channels"]
        names = [k for k in g.keys() if k not in ("x_d", "x_m", "f_m")]
        out = {"channels": {k: g[k][()] for k in names},
               "units": {k: g[k].attrs.get("unit", "") for k in names},
               "attrs": {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()},
               "toml": f["config/test_toml"][()].decode() if isinstance(f["config/test_toml"][()], bytes)
               else str(f["config/test_toml"][()]),
               "blob": bytes(f["config/blob"][()].tobytes())}
        sm = {}
        for k, v in f["summary"].attrs.items():
            if isinstance(v, bytes):
                v = v.decode()
            if isinstance(v, np.ndarray):
                v = [x.decode() if isinstance(x, bytes) else (x.item() if hasattr(x, "item") else x) for x in v]
            if isinstance(v, str) and v[:1] in "[{":
                try:
                    v = json.loads(v)
                except ValueError:
                    pass
            sm[k] = v
        out["summary"] = sm
    return out


def report(path, out_dir=None, **kw) -> dict:
    """report_from_h5 with this layout's channel names."""
    from .report import report_from_h5
    return report_from_h5(path, out_dir, desired=DESIRED, measured=MEASURED, force=FORCE, **kw)
