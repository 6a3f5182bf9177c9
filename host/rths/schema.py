"""The configuration schema on the host: read TOML values by the schema's declarations,
validate records exactly as the firmware will, and encode them into the blob.

The declarations are generated from firmware/schema/records.toml into rths._schema (a
plain module: tables plus the generated validator).  A configuration here is a dict of
records in wire values (enum codes, 0/1 booleans, SI floats):
    {"run": {...}, "comp": {0: {...}, 1: {...}}, "element": [{...}, ...], ...}
`validate` raises ConfigError naming the TOML key (with the actuator / list index filled
in) for the first error, in the firmware decoder's order; `encode` writes the blob.
"""
from __future__ import annotations

import math

from . import _schema as S
from .units import UnitError, si

SCHEMA_VERSION = S.SCHEMA_VERSION
RECORDS = S.BY_NAME
LIMITS = S.LIMITS


class TestFileError(ValueError):
    """A test description is invalid: the message names the key and the value."""


class ConfigError(TestFileError):
    """A value the firmware would refuse: .key (TOML key), .code (rths_status name)."""

    def __init__(self, msg: str, key: str = "", code: str = "", index: int = -1):
        super().__init__(msg)
        self.key, self.code, self.index = key, code, index


# ---- vocabulary -----------------------------------------------------------------------
def enum_names(enum: str) -> list[str]:
    return list(S.ENUMS[enum])


def enum_code(enum: str, name: str) -> int:
    return S.ENUMS[enum][name]


def enum_name(enum: str, code: int) -> str:
    return next(n for n, c in S.ENUMS[enum].items() if c == int(code))


def fields(rec: str, variant: str | None = None) -> list[dict]:
    r = RECORDS[rec]
    out = list(r["fields"])
    if variant is not None:
        out += r["variants"][variant]
    return out


def field(rec: str, name: str, variant: str | None = None) -> dict:
    for f in fields(rec, variant):
        if f["name"] == name:
            return f
    for vf in RECORDS[rec]["variants"].values():
        for f in vf:
            if f["name"] == name:
                return f
    raise KeyError(f"{rec}.{name}")


def default_value(f: dict):
    """Wire default of a field (None: required or derived)."""
    if f["nan"] == "nominal":
        return float("nan")
    d = f["default"]
    if d is None:
        return None
    if f["type"] == "enum":
        return S.ENUMS[f["enum"]][d]
    if f["type"] == "bool":
        return 1.0 if d else 0.0
    if isinstance(d, list):
        return [float(x) for x in d]
    if isinstance(d, (int, float)):
        return float(d) if f["type"] == "f64" else int(d)
    return None


def defaults(rec: str, variant: str | None = None) -> dict:
    """A record filled with its schema defaults (None where there is none)."""
    out = {}
    r = RECORDS[rec]
    for f in r["fields"]:
        out[f["name"]] = default_value(f)
    if r["variant_field"]:
        vf = next(f for f in r["fields"] if f["name"] == r["variant_field"])
        vn = variant or vf["default"] or next(iter(r["variants"]))
        out[r["variant_field"]] = S.ENUMS[vf["enum"]][vn]
        for f in r["variants"][vn]:
            out[f["name"]] = default_value(f)
    return out


def key(template: str, index: int | None) -> str:
    """'actuator[].ats.window', 0 -> 'actuator[0].ats.window'."""
    if index is None or index < 0 or "[]" not in template:
        return template
    return template.replace("[]", f"[{index}]", 1)


# ---- reading TOML values by their declaration ------------------------------------------
def read_value(v, f: dict, where: str, unit: str | None = None):
    """One TOML value -> wire value, by the field's declared type and unit.  Strict: a
    boolean only where a boolean is meant, a number or quantity where a quantity is
    meant, an integer where an integer is meant, an enum name where a choice is meant."""
    t = f["type"]
    if t == "bool":
        if not isinstance(v, bool):
            raise ConfigError(f"{where} = {v!r}: expected true or false", where)
        return 1.0 if v else 0.0
    if t == "enum":
        names = S.ENUMS[f["enum"]]
        if not isinstance(v, str) or v.lower() not in names:
            raise ConfigError(f"{where} = {v!r}: expected one of {', '.join(names)}", where)
        return names[v.lower()]
    if t == "int":
        if f["arr"]:
            if not isinstance(v, list):
                raise ConfigError(f"{where} = {v!r}: expected a list of integers", where)
            return [read_value(x, {**f, "arr": None}, f"{where}[{i}]") for i, x in enumerate(v)]
        if isinstance(v, bool) or not isinstance(v, int):
            raise ConfigError(f"{where} = {v!r}: expected an integer", where)
        return v
    # f64
    if f["arr"] == "fixed":
        if not isinstance(v, list) or len(v) != f["n"]:
            raise ConfigError(f"{where} = {v!r}: expected {f['n']} values", where)
        return [read_value(x, {**f, "arr": None}, f"{where}[{i}]", unit) for i, x in enumerate(v)]
    if f["arr"]:
        if not isinstance(v, list):
            raise ConfigError(f"{where} = {v!r}: expected a list", where)
        return [read_value(x, {**f, "arr": None}, f"{where}[{i}]", unit) for i, x in enumerate(v)]
    return quantity(v, unit or f["unit"], where, bare=f["bare"])


def quantity(v, unit: str, where: str, bare: bool = False) -> float:
    """A number or quantity string in `unit` (SI); bare numbers only when `bare`."""
    if isinstance(v, bool) or not isinstance(v, (int, float, str)):
        raise ConfigError(f"{where} = {v!r}: expected a quantity in {unit}", where)
    try:
        x = si(v, unit, bare=bare)
    except UnitError as e:
        raise ConfigError(f"{where} = {v!r}: {e}", where) from None
    except (OverflowError, ValueError) as e:
        raise ConfigError(f"{where} = {v!r}: {e}", where) from None
    return x


def input_decl(k: str) -> dict:
    """The declaration of a host-only input key ('actuator[].ats.expected_delay')."""
    for r in S.RECORDS:
        for i in r["inputs"]:
            if i["key"] == k:
                return i
    raise KeyError(k)


def check_input(x: float, k: str, where: str) -> float:
    """Bounds of a host-only input key (numbers only; expressions are checked where used)."""
    d = input_decl(k)
    lo, hi, gt, lt = d.get("min"), d.get("max"), d.get("gt"), d.get("lt")
    unit = d.get("unit", "")
    if not math.isfinite(x):
        raise ConfigError(f"{where}: not a finite number", where)
    bad = ((isinstance(lo, (int, float)) and x < lo) or (isinstance(hi, (int, float)) and x > hi) or
           (isinstance(gt, (int, float)) and x <= gt) or (isinstance(lt, (int, float)) and x >= lt))
    if bad:
        parts = []
        if lo is not None and isinstance(lo, (int, float)):
            parts.append(f">= {lo:g}")
        if gt is not None and isinstance(gt, (int, float)):
            parts.append(f"> {gt:g}")
        if hi is not None and isinstance(hi, (int, float)):
            parts.append(f"<= {hi:g}")
        if lt is not None and isinstance(lt, (int, float)):
            parts.append(f"< {lt:g}")
        raise ConfigError(f"{where} = {x:g}{(' ' + unit) if unit not in ('', '1') else ''}: must be "
                          + " and ".join(parts), where)
    return x


# ---- validation and encoding ------------------------------------------------------------
def validate(cfg: dict, scopes=("firmware", "emulator"), raw: dict | None = None) -> None:
    """The generated validator; raises ConfigError (first error, firmware order).  raw:
    TOML key -> value as written, to quote it in the message."""
    try:
        S.validate(cfg, scopes)
    except S.Err as e:
        k = key(e.key, e.index)
        shown = f" = {raw[k]!r}" if raw and k in raw else ""
        msg = e.msg.replace(e.key, k + shown, 1) if e.msg.startswith(e.key) else f"{k}{shown}: {e.msg}"
        raise ConfigError(msg, k, e.code, e.index) from None


def records_in_order(cfg: dict):
    """(name, act or None, values) in the schema's record order."""
    for r in S.RECORDS:
        v = cfg.get(r["name"])
        if v is None:
            continue
        if r["count"] == "one":
            yield r["name"], None, v
        elif r["count"] == "actuator":
            for k in sorted(v):
                yield r["name"], k, v[k]
        else:
            for x in v:
                yield r["name"], None, x


def payloads(cfg: dict):
    """(tag, [float64...]) of every record."""
    for name, act, values in records_in_order(cfg):
        yield RECORDS[name]["tag"], S.payload(name, values, act)


def encode(cfg: dict) -> bytes:
    from .blob import BlobWriter
    w = BlobWriter()
    for tag, vals in payloads(cfg):
        w.add_f64(tag, vals)
    return w.finish()


def actuator_only_blob(rate_hz: float, duration_s: float, arm_velocity: float, init_cmd=(0.0,),
                       stroke: float = 0.1, v_max: float = 1.0, v_hold: float | None = None,
                       overrun_budget: int = 0, check: bool = True) -> bytes:
    """A configuration without a model: the actuators hold their initial commands (link
    and real-time tests).  Validated like any other (check=False: tests that send a bad
    one to the firmware on purpose)."""
    n = len(init_cmd)
    cfg = {"run": {**defaults("run"), "rate_hz": rate_hz, "duration_s": duration_s,
                   "arm_velocity": arm_velocity, "n_act": n, "init_cmd": [float(x) for x in init_cmd]},
           "safety": {k: {**defaults("safety"), "x_min": -stroke, "x_max": stroke, "v_max": v_max}
                      for k in range(n)},
           "safety_global": {**defaults("safety_global"), "v_hold": v_hold or arm_velocity,
                             "overrun_budget": overrun_budget}}
    if check:
        validate(cfg)
    return encode(cfg)
