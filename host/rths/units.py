"""Physical quantities in test descriptions, converted to SI for the firmware.

Values are strings with a unit ("8.82 kip/in", "5 %", "1/1024 s", "N*(s/m)**0.4").  The
common path needs no general unit library: the unit table of the configuration schema
(firmware/schema/records.toml [units], generated into rths._schema.UNITS) and the SI
prefixes cover every unit the shipped tests use.  A symbol outside that table loads pint
(a general registry, about half a second) once.  In an acceleration field a bare "g"
means standard gravity (9.80665 m/s^2), as every ground-motion file and paper uses it;
elsewhere it is the gram.

Bare numbers: whether a plain number is accepted (as SI) is declared per field in the
schema (`bare`); where it is not, the error shows the accepted forms.  A bare 0 is always
accepted: it is zero in every unit.
"""
from __future__ import annotations

import math
import re

from . import _schema

G0 = 9.80665
_DIMS = ("m", "kg", "s", "A")  # dimension vector order
_PREFIX = {"G": 1e9, "M": 1e6, "k": 1e3, "h": 1e2, "d": 1e-1, "c": 1e-2, "m": 1e-3,
           "u": 1e-6, "\u00b5": 1e-6, "\u03bc": 1e-6, "n": 1e-9, "p": 1e-12}
_PREFIXABLE = {"m", "s", "N", "Hz", "A", "V", "g", "Pa", "J", "W", "rad"}
_ACCEL = (1, 0, -2, 0)


class UnitError(ValueError):
    pass


class Q:
    """A quantity in SI: magnitude and dimension vector (m, kg, s, A)."""
    __slots__ = ("magnitude", "dims")

    def __init__(self, magnitude: float, dims=(0, 0, 0, 0)):
        self.magnitude, self.dims = float(magnitude), tuple(dims)

    def to_base_units(self):  # pint-compatible for callers that only want the SI number
        return self

    @property
    def dimensionless(self):
        return self.dims == (0, 0, 0, 0)


def _mul(a, b, sign=1):
    return tuple(x + sign * y for x, y in zip(a, b))


def _scale(d, p):
    return tuple(x * p for x in d)


# ---- the unit expression parser --------------------------------------------------------
_TOK = re.compile(r"\s*(?:(\*\*|\^)|([*/()\u00b7])|(-?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?)|"
                  r"([A-Za-z\u00b5\u03bc_%][A-Za-z0-9\u00b5\u03bc_]*))")


class _Unknown(Exception):
    pass


def _tokens(s):
    pos, out = 0, []
    s = s.strip()
    while pos < len(s):
        m = _TOK.match(s, pos)
        if not m or m.end() == pos:
            raise UnitError(f"cannot read the unit {s!r} (at {s[pos:]!r})")
        pos = m.end()
        if m.group(1):
            out.append(("pow", None))
        elif m.group(2):
            out.append(("op", "*" if m.group(2) == "\u00b7" else m.group(2)))
        elif m.group(3):
            out.append(("num", float(m.group(3))))
        else:
            out.append(("sym", m.group(4)))
    return out


_BASE_SI = {"m": (1.0, (1, 0, 0, 0)), "kg": (1.0, (0, 1, 0, 0)), "s": (1.0, (0, 0, 1, 0)),
            "A": (1.0, (0, 0, 0, 1)), "1": (1.0, (0, 0, 0, 0))}
_TABLE: dict | None = None


def _table():
    """symbol -> (factor, dims) from the schema's unit table (built once, no pint)."""
    global _TABLE
    if _TABLE is None:
        t = dict(_BASE_SI)
        for sym, spec in _schema.UNITS.items():
            num, expr = spec.split(None, 1)
            f, d = _expr(expr.strip(), t)
            t[sym] = (float(num) * f, d)
        t["g"] = (1e-3, (0, 1, 0, 0))        # gram (gravity in acceleration fields: below)
        t["%"] = t["percent"]
        t["gram"] = t["g"]
        _TABLE = t
    return _TABLE


def _symbol(sym, table, accel):
    if accel and sym == "g":
        return G0, _ACCEL
    if sym in table:
        return table[sym]
    for p, f in _PREFIX.items():
        if sym.startswith(p) and len(sym) > len(p):
            base = sym[len(p):]
            if base in _PREFIXABLE and base in table:
                bf, bd = table[base]
                return f * bf, bd
    raise _Unknown(sym)


def _expr(s, table, accel=False):
    toks = _tokens(s)
    pos = 0

    def peek():
        return toks[pos] if pos < len(toks) else (None, None)

    def atom():
        nonlocal pos
        kind, v = peek()
        if kind == "op" and v == "(":
            pos += 1
            r = product()
            if peek() != ("op", ")"):
                raise UnitError(f"cannot read the unit {s!r}: missing ')'")
            pos += 1
        elif kind == "sym":
            pos += 1
            r = _symbol(v, table, accel)
        elif kind == "num":
            pos += 1
            r = (v, (0, 0, 0, 0))
        else:
            raise UnitError(f"cannot read the unit {s!r}")
        if peek()[0] == "pow":
            pos += 1
            k, e = peek()
            if k == "op" and e == "(":  # (s/m)**(0.4)
                pos += 1
                k, e = peek()
                pos += 1
                if peek() != ("op", ")"):
                    raise UnitError(f"cannot read the exponent in {s!r}")
                pos += 1
            else:
                pos += 1
            if k != "num":
                raise UnitError(f"cannot read the exponent in {s!r}")
            r = (r[0] ** e, _scale(r[1], e))
        return r

    def product():
        nonlocal pos
        f, d = atom()
        while pos < len(toks):
            kind, v = peek()
            if kind == "op" and v in "*/":
                pos += 1
                g, e = atom()
                if v == "*":
                    f, d = f * g, _mul(d, e)
                else:
                    if g == 0:
                        raise UnitError(f"cannot read {s!r}: division by zero")
                    f, d = f / g, _mul(d, e, -1)
            elif kind in ("sym", "num") or (kind == "op" and v == "("):
                g, e = atom()  # juxtaposition: "N s/m"
                f, d = f * g, _mul(d, e)
            else:
                break
        return f, d

    r = product()
    if pos != len(toks):
        raise UnitError(f"cannot read the unit {s!r}")
    return r


_NUM = re.compile(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(?:/\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?))?\s*(.*)$")


def parse(value, accel: bool = False) -> Q:
    """A quantity string (or number) -> Q in SI."""
    if isinstance(value, bool):
        raise UnitError("a boolean is not a quantity")
    if isinstance(value, (int, float)):
        return Q(float(value))
    if not isinstance(value, str):
        raise UnitError(f"expected a quantity string or number, got {type(value).__name__}")
    s = value.strip().replace("\u00b1", "")
    m = _NUM.match(s)
    if not m:
        raise UnitError(f"cannot read {value!r} as a quantity (a number and a unit, e.g. \"8 ms\")")
    num = float(m.group(1))
    if m.group(2) is not None:
        den = float(m.group(2))
        if den == 0:
            raise UnitError(f"cannot read {value!r}: division by zero")
        num /= den
    unit = m.group(3).strip()
    if not unit:
        return Q(num)
    if unit == "%":
        return Q(num * 0.01)
    try:
        f, d = _expr(unit, _table(), accel)
    except _Unknown:
        return _pint(value, num, unit, accel)
    return Q(num * f, tuple(round(x, 12) for x in d))


_PINT = None


def _pint(value, num, unit, accel):
    """A unit outside the schema's table: pint, loaded on first use."""
    global _PINT
    try:
        if _PINT is None:
            import pint
            _PINT = pint.UnitRegistry()
        q = _PINT.Quantity(num, unit.replace("%", "percent")).to_base_units()
    except ImportError:
        raise UnitError(f"unknown unit {unit!r} in {value!r}") from None
    except Exception as e:  # pint raises several types
        raise UnitError(f"cannot read {value!r} as a quantity ({e})") from None
    dims = [0.0, 0.0, 0.0, 0.0]
    for name, p in q.dimensionality.items():
        key = {"[length]": 0, "[mass]": 1, "[time]": 2, "[current]": 3}.get(name)
        if key is None:
            raise UnitError(f"{value!r}: dimension {name} is not used by the firmware")
        dims[key] = float(p)
    return Q(float(q.magnitude), tuple(dims))


def dims_of(unit: str):
    """(factor, dims) of an SI unit string such as "N*s/m" ("1" = dimensionless)."""
    if unit in ("1", ""):
        return 1.0, (0, 0, 0, 0)
    return _expr(unit, _table())


EXAMPLES = {  # accepted forms shown when a bare number is refused
    "m/s**2": '"0.4 g", "3.9 m/s**2"', "N": '"12 kN", "2.7 kip"', "m": '"25 mm", "1 in"',
    "N/m": '"1.5e6 N/m", "8.8 kip/in"', "kg": '"4536 kg", "10 t"', "s": '"13 ms", "0.5 s"',
    "Hz": '"1024 Hz", "20 Hz"', "m/s": '"1.27 m/s", "50 in/s"', "N*s/m": '"113.7 kN*s/m"',
    "A": '"2 A"', "V": '"2.25 V"', "rad/s": '"6.28 rad/s"', "s**2": '"0.0032 s**2"',
}


def si(value, unit: str, accel: bool = False, bare: bool = True) -> float:
    """Convert `value` to the SI unit `unit` ("m", "N/m", "1" for dimensionless...).

    A plain number is taken as already being in `unit` when `bare`; otherwise refused.
    With accel=True (or a unit of m/s**2) a unit of "g" means standard gravity."""
    if isinstance(value, bool):
        raise UnitError("a boolean is not a quantity")
    f, d = dims_of(unit)
    if tuple(d) == _ACCEL:
        accel = True
    if isinstance(value, (int, float)):
        if not bare and value != 0:  # zero is zero in every unit
            ex = EXAMPLES.get(unit.replace("^", "**"), f'"{value} {unit}"')
            raise UnitError(f"a bare number is not accepted here: write the unit, e.g. {ex}")
        return float(value)
    q = parse(value, accel)
    if q.dimensionless and tuple(d) != (0, 0, 0, 0) and _NUM.match(value) and not _NUM.match(value).group(3).strip():
        ex = EXAMPLES.get(unit.replace("^", "**"), f'"{value} {unit}"')
        raise UnitError(f"{value!r} has no unit: write it with its unit, e.g. {ex}")
    if q.dimensionless and tuple(d) == (0, 0, 0, 0):
        return q.magnitude / f
    if tuple(round(x, 9) for x in q.dims) != tuple(round(x, 9) for x in d):
        raise UnitError(f"{value!r} is not convertible to {unit}")
    return q.magnitude / f


def _parse(value):
    """Compatibility: a quantity with .to_base_units().magnitude (SI)."""
    return parse(value)


def is_finite_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
