"""Reading a test description's TOML tables by the configuration schema's declarations.

A `Section` is one TOML table with its key path; it records which keys were read, so
`finish()` can refuse unknown keys.  `Section.field(rec, name)` reads the key a schema
field declares (type, unit, bare-number rule, default) and returns its wire value.
Every error is a TestFileError naming the key and the value.
"""
from __future__ import annotations

from . import schema
from .schema import ConfigError, TestFileError  # noqa: F401 (TestFileError is public here)


class Section:
    """A TOML table with its key path; records which keys were read."""

    def __init__(self, data: dict, path: str, raw: dict | None = None):
        if not isinstance(data, dict):
            raise TestFileError(f"{path or '<top>'}: expected a table, got {data!r}")
        self.d, self.path, self.used = data, path, set()
        self.raw = raw if raw is not None else {}   # shared: TOML key -> value as written

    def key(self, k: str) -> str:
        return f"{self.path}.{k}" if self.path else k

    def has(self, k: str) -> bool:
        return k in self.d

    def raw_value(self, k: str, default=..., required: bool = False):
        if k in self.d:
            self.used.add(k)
            self.raw[self.key(k)] = self.d[k]
            return self.d[k]
        if required or default is ...:
            raise TestFileError(f"{self.key(k)}: missing (required)")
        return default

    # kept for the callers of schema 1
    raw_get = raw_value

    def q(self, k: str, unit: str, default=..., bare: bool | None = None, lo=None, hi=None,
          lo_open=False) -> float:
        """A quantity in `unit`; bare numbers only where the unit is dimensionless or
        `bare` says so.  lo/hi: host-side bounds of keys the schema does not carry."""
        if bare is None:
            bare = unit in ("1", "")
        v = self.raw_value(k, default)
        if v is None:
            return None
        try:
            x = schema.quantity(v, unit, self.key(k), bare=bare)
        except ConfigError as e:
            raise TestFileError(str(e)) from None
        if x != x or x in (float("inf"), float("-inf")):
            raise TestFileError(f"{self.key(k)} = {v!r}: expected a finite value")
        if lo is not None and (x < lo or (lo_open and x <= lo)):
            raise TestFileError(f"{self.key(k)} = {v!r}: expected {'>' if lo_open else '>='} {lo:g} {unit}")
        if hi is not None and x > hi:
            raise TestFileError(f"{self.key(k)} = {v!r}: expected <= {hi:g} {unit}")
        return x

    def integer(self, k: str, default=..., lo=None, hi=None) -> int:
        v = self.raw_value(k, default)
        if isinstance(v, bool) or not isinstance(v, int):
            raise TestFileError(f"{self.key(k)} = {v!r}: expected an integer")
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise TestFileError(f"{self.key(k)} = {v!r}: expected an integer in [{lo}, {hi}]")
        return v

    def boolean(self, k: str, default=...) -> bool:
        v = self.raw_value(k, default)
        if not isinstance(v, bool):
            raise TestFileError(f"{self.key(k)} = {v!r}: expected true or false")
        return v

    def string(self, k: str, default=...) -> str:
        v = self.raw_value(k, default)
        if not isinstance(v, str):
            raise TestFileError(f"{self.key(k)} = {v!r}: expected a string")
        return v

    def choice(self, k: str, choices, default=...) -> str:
        v = self.raw_value(k, default)
        if not isinstance(v, str) or v.lower() not in choices:
            raise TestFileError(f"{self.key(k)} = {v!r}: expected one of {', '.join(sorted(choices))}")
        return v.lower()

    def sub(self, k: str, default=...):
        v = self.raw_value(k, default)
        if v is None:
            return None
        return Section(v, self.key(k), self.raw)

    def subs(self, k: str):
        v = self.raw_value(k, [])
        if isinstance(v, dict):
            v = [v]
        if not isinstance(v, list):
            raise TestFileError(f"{self.key(k)}: expected an array of tables")
        return [Section(t, f"{self.key(k)}[{i}]", self.raw) for i, t in enumerate(v)]

    def field(self, rec: str, name: str, variant: str | None = None, unit: str | None = None,
              default=...):
        """The wire value of schema field rec.name from this table's key of the same last
        path component (the schema's `toml`), or its schema default."""
        f = schema.field(rec, name, variant)
        k = f["toml"].rsplit(".", 1)[-1]
        if k not in self.d:
            if default is not ...:
                return default
            d = schema.default_value(f)
            if d is None:
                raise TestFileError(f"{self.key(k)}: missing (required)")
            return d
        v = self.raw_value(k)
        try:
            return schema.read_value(v, f, self.key(k), unit)
        except ConfigError as e:
            raise TestFileError(str(e)) from None

    def fields(self, rec: str, variant: str | None = None, skip=()) -> dict:
        """Every directly mapped field of a record (those with a `toml` key and no
        `derive`), from this table."""
        out = {}
        for f in schema.fields(rec, variant):
            if f["derive"] or not f["toml"] or f["name"] in skip:
                continue
            out[f["name"]] = self.field(rec, f["name"], variant)
        return out

    def finish(self):
        unknown = sorted(set(self.d) - self.used)
        if unknown:
            raise TestFileError(
                f"{self.path or '<top>'}: unknown key(s) {', '.join(unknown)}")
