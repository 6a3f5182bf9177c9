"""The telemetry channel table, declared once in the configuration schema
(firmware/schema/records.toml [[channel]]) and generated into rths._schema.CHANNELS
(the same generator writes the firmware's rths/telem_gen.h)."""
from __future__ import annotations

from ._schema import CHANNELS

N_CHANNELS = len(CHANNELS)  # RTHS_TELEM_CHANNELS at the default RTHS_MAX_ACT


def table():
    """[(name, unit, description)] in sample order."""
    return [(c[0], c[1], c[2]) for c in CHANNELS]


def names():
    return [c[0] for c in CHANNELS]


def index(name: str) -> int:
    return names().index(name)
