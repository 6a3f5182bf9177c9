"""The telemetry channel table (name, unit, description of every channel in sample
order).  Declared once in the configuration schema (firmware/schema/records.toml
[[channel]]); the generator writes it into the firmware (rths/telem_gen.h) and into
rths._schema.CHANNELS.  The table of a built SIL library is the one compiled into that
firmware (rths_sil_channel_info, hil/sil/sil_channels.c): it wins when the library is
there (a build with another RTHS_MAX_ACT has another table); never a header of the
source tree."""
from __future__ import annotations

from functools import lru_cache

from ._schema import CHANNELS

N_CHANNELS = len(CHANNELS)  # RTHS_TELEM_CHANNELS of the default build (RTHS_MAX_ACT = 8)


@lru_cache(maxsize=1)
def table():
    """[(name, unit, description)] in sample order."""
    import ctypes as C
    from .sil import SilError, library
    try:
        lib = library()
    except SilError:
        return [(c[0], c[1], c[2]) for c in CHANNELS]
    rows = []
    name, unit, desc = C.c_char_p(), C.c_char_p(), C.c_char_p()
    for k in range(int(lib.rths_sil_channels())):
        if lib.rths_sil_channel_info(k, C.byref(name), C.byref(unit), C.byref(desc)) != 0:
            break
        rows.append((name.value.decode(), unit.value.decode(), desc.value.decode()))
    if not rows:
        raise RuntimeError("the SIL library returned no telemetry channels")
    return rows


def names():
    return [r[0] for r in table()]


def index(name: str) -> int:
    return names().index(name)
