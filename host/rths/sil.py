"""Drive the lockstep SIL runner (build/lib/librthssil.so) from Python.

    from rths import sil
    data = sil.run_blob(blob)          # dict: channel name -> numpy array, plus 'truth.*'
"""
from __future__ import annotations

import ctypes as C
import os
import threading
from pathlib import Path

import numpy as np

from . import _paths, channels

REPO = _paths.root()  # the repository, or the bundle of an installed wheel
TRUTH = ["truth.act0.disp", "truth.act0.force", "truth.act0.vel",
         "truth.act1.disp", "truth.act1.force", "truth.act1.vel"]
STATES = ["IDLE", "CONFIGURED", "ARMED", "RUNNING", "DONE", "HOLD", "ABORTED"]


class IoCounts(C.Structure):
    """rths_sil_io_counts (hil/include/rths_sil.h): the real-time loop's I/O counters,
    the ones rths-target reports in its status (hal_errors, stale_reads)."""
    _fields_ = [("ticks", C.c_uint64), ("hal_errors", C.c_uint64), ("read_errors", C.c_uint64),
                ("write_errors", C.c_uint64), ("stale", C.c_uint64)]


class SilError(RuntimeError):
    def __init__(self, msg, code=0):
        super().__init__(msg)
        self.code = code


_lib = None


def library_path() -> str:
    """RTHS_SIL_LIB, else the build of this source tree, else an installed librthssil."""
    env = os.environ.get("RTHS_SIL_LIB")
    if env:
        return env
    built = REPO / "build" / "lib" / "librthssil.so"
    if built.exists():
        return str(built)
    import ctypes.util
    return ctypes.util.find_library("rthssil") or str(built)


def library():
    global _lib
    if _lib is None:
        path = library_path()
        if "/" in path and not Path(path).exists():
            raise SilError(f"SIL runner library not built: {path} (run 'make build')")
        lib = C.CDLL(path)
        lib.rths_sil_create.restype = C.c_void_p
        lib.rths_sil_create.argtypes = [C.c_char_p, C.c_uint32, C.POINTER(C.c_char_p),
                                        C.POINTER(C.c_int)]
        lib.rths_sil_run.restype = C.c_long
        lib.rths_sil_run.argtypes = [C.c_void_p, C.POINTER(C.c_double), C.POINTER(C.c_double),
                                     C.c_size_t, C.c_uint32, C.POINTER(C.c_int),
                                     C.POINTER(C.c_char_p)]
        lib.rths_sil_rate.restype = C.c_double
        lib.rths_sil_rate.argtypes = [C.c_void_p]
        lib.rths_sil_destroy.argtypes = [C.c_void_p]
        lib.rths_sil_channels.restype = C.c_uint32
        lib.rths_sil_channel_subset.restype = C.c_uint32
        lib.rths_sil_channel_subset.argtypes = [C.c_void_p, C.POINTER(C.c_uint16), C.c_uint32]
        lib.rths_sil_io.argtypes = [C.c_void_p, C.POINTER(IoCounts)]
        lib.rths_sil_io.restype = None
        lib.rths_sil_check.restype = C.c_int
        lib.rths_sil_check.argtypes = [C.c_char_p, C.c_uint32, C.c_char_p, C.c_uint32]
        lib.rths_sil_channel_info.restype = C.c_int
        lib.rths_sil_channel_info.argtypes = [C.c_uint32] + [C.POINTER(C.c_char_p)] * 3
        _lib = lib
    return _lib


_NCH = None
_NAMES = None
_LOCAL = threading.local()   # the sample buffers of each thread (ctypes releases the GIL)


def _nch() -> int:
    global _NCH
    if _NCH is None:
        _NCH = int(library().rths_sil_channels())
    return _NCH


def _names():
    global _NAMES
    if _NAMES is None:
        _NAMES = channels.names()
    return _NAMES


def _buffers(max_samples: int, nch: int):
    """The run's sample buffers, kept for the next run of this process (a sweep worker
    runs case after case; one set per thread): allocated (and their pages faulted in) once, grown when a run
    needs more.  run_blob copies the used columns out, so reuse is safe."""
    buf = getattr(_LOCAL, "buf", None)
    if buf is None or buf[0].shape[0] < max_samples or buf[0].shape[1] != nch:
        buf = _LOCAL.buf = (np.empty((max_samples, nch)), np.empty((max_samples, len(TRUTH))))
    return buf[0][:max_samples], buf[1][:max_samples]


def firmware_check(blob: bytes) -> str | None:
    """None when the firmware's and the emulator's configuration code accept `blob`, else
    their message (naming the TOML key).  Without a built library: None (the schema's
    own validation has run already)."""
    try:
        lib = library()
    except SilError:
        return None
    buf = C.create_string_buffer(512)
    code = lib.rths_sil_check(blob, len(blob), buf, len(buf))
    return buf.value.decode(errors="replace") if code else None


def run_blob(blob: bytes, max_seconds: float | None = None, tail_ticks: int = 0,
             duration_hint: float | None = None):
    """Run a configuration blob; returns dict of arrays (the telemetry channels the
    configuration uses, as rths-target sends them: rths/telem_select.h; and the emulator
    truth channels), 'final_state', 'rate_hz', 'channel_index' (positions in the whole
    table) and 'io' (the loop's I/O counters: ticks, hal_errors, read_errors, write_errors,
    stale)."""
    lib = library()
    err = C.c_char_p()
    code = C.c_int(0)
    h = lib.rths_sil_create(blob, len(blob), C.byref(err), C.byref(code))
    if not h:
        raise SilError(f"configuration rejected: {err.value.decode() if err.value else '?'}",
                       code.value)
    try:
        rate = lib.rths_sil_rate(h)
        # RUNNING time + room for the ARM ramp and the tail (a longer ramp just ends the
        # buffer early: the runner never writes past max_samples)
        secs = max_seconds if max_seconds is not None else (duration_hint or 600.0) + 10.0
        max_samples = int(secs * rate) + tail_ticks + 16
        nch = _nch()
        chan, truth = _buffers(max_samples, nch)
        state = C.c_int(0)
        sub = (C.c_uint16 * nch)()
        nsub = lib.rths_sil_channel_subset(h, sub, nch)
        index = [int(sub[k]) for k in range(min(nsub, nch))]
        n = lib.rths_sil_run(h, chan.ctypes.data_as(C.POINTER(C.c_double)),
                             truth.ctypes.data_as(C.POINTER(C.c_double)), max_samples,
                             tail_ticks, C.byref(state), C.byref(err))
        if n < 0:
            raise SilError(f"SIL run failed: {err.value.decode() if err.value else '?'}")
        io = IoCounts()
        lib.rths_sil_io(h, C.byref(io))
    finally:
        lib.rths_sil_destroy(h)
    names = _names()
    out = {names[k]: chan[:n, k].copy() for k in index}
    for k, name in enumerate(TRUTH):
        if name.split(".")[1] + ".disp" in out:  # truth of the configured actuators only
            out[name] = truth[:n, k].copy()
    out["final_state"] = STATES[state.value] if 0 <= state.value < len(STATES) else str(state.value)
    out["rate_hz"] = rate
    out["channel_index"] = index
    out["io"] = {k: int(getattr(io, k)) for k, _ in IoCounts._fields_}
    return out


def run_test(desc):
    """Compile a TestDesc and run it on the SIL runner."""
    from .testdesc import compile_blob
    return run_blob(compile_blob(desc), duration_hint=desc.duration)
