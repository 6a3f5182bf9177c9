"""The overrides path language: dotted key paths into a parsed TOML dict and the
override operations applied to it (`rths sweep` axes, `--set KEY=VALUE`).

    parse_path("emulator.actuator[0].delay") -> ['emulator', 'actuator', 0, 'delay']
    apply_overrides(data, [["set", path, value] | ["del", path] | ["scale", path, f, unit]])

A missing key is created by "set"; an index out of range or a path through a non-table
is an OverrideError naming the path.  A single [table] is read as [[table]] at index 0.
"""
from __future__ import annotations

import copy
import hashlib
import json
import re


class OverrideError(ValueError):
    """An invalid key path or override: the message names the path."""


_TOKEN = re.compile(r"([A-Za-z_][A-Za-z0-9_\-]*)((?:\[\d+\])*)")


def parse_path(path: str):
    """"emulator.actuator[0].delay" -> ['emulator', 'actuator', 0, 'delay']."""
    if not isinstance(path, str) or not path:
        raise OverrideError(f"key path {path!r}: expected a dotted path like 'integrator.rho_inf'")
    out = []
    for part in path.split("."):
        m = _TOKEN.fullmatch(part)
        if not m:
            raise OverrideError(f"key path {path!r}: cannot read {part!r} (expected name or name[i])")
        out.append(m.group(1))
        out.extend(int(i) for i in re.findall(r"\[(\d+)\]", m.group(2)))
    return out


def _walk(data, path: str, create: bool):
    """Parent container and last token of `path` in `data`."""
    toks = parse_path(path)
    cur, done = data, []
    for i, t in enumerate(toks[:-1]):
        nxt = toks[i + 1]
        where = _fmt(done) or "<top>"
        if isinstance(t, int):
            if isinstance(cur, dict) and t == 0:
                pass                    # a single [table] read as [[table]]: index 0 is itself
            elif not isinstance(cur, list):
                raise OverrideError(f"override {path}: {where} is not an array of tables")
            elif t >= len(cur):
                raise OverrideError(f"override {path}: {where} has {len(cur)} entr"
                                 f"{'y' if len(cur) == 1 else 'ies'}, no index {t}")
            else:
                cur = cur[t]
        else:
            if not isinstance(cur, dict):
                raise OverrideError(f"override {path}: {where} is not a table")
            if t not in cur:
                if not create or isinstance(nxt, int):
                    raise OverrideError(f"override {path}: {_fmt(done + [t])} does not exist")
                cur[t] = {}
            cur = cur[t]
        done.append(t)
    last = toks[-1]
    if isinstance(last, int):
        if not isinstance(cur, list) or last >= len(cur):
            raise OverrideError(f"override {path}: {_fmt(done) or '<top>'} has no index {last}")
    elif not isinstance(cur, dict):
        raise OverrideError(f"override {path}: {_fmt(done) or '<top>'} is not a table")
    return cur, last


def _fmt(toks):
    s = ""
    for t in toks:
        s += f"[{t}]" if isinstance(t, int) else (f".{t}" if s else t)
    return s


def get_path(data, path: str, default=...):
    try:
        cur, last = _walk(data, path, create=False)
        if isinstance(last, str) and last not in cur:
            raise OverrideError(f"key {path}: does not exist")
        return cur[last]
    except OverrideError:
        if default is ...:
            raise
        return default


def apply_overrides(data: dict, ops) -> dict:
    """A deep copy of the TOML dict `data` with the override ops applied in order.

    ops: [["set", path, value] | ["del", path] | ["scale", path, factor, unit]].
    'scale' multiplies the SI value of the key (or of every element of an array at it)."""
    from .units import UnitError, si
    d = copy.deepcopy(data)
    for op in ops:
        kind, path = op[0], op[1]
        if kind == "set":
            cur, last = _walk(d, path, create=True)
            cur[last] = copy.deepcopy(op[2])
        elif kind == "del":
            try:
                cur, last = _walk(d, path, create=False)
            except OverrideError:
                continue
            if isinstance(cur, dict):
                cur.pop(last, None)
        elif kind == "scale":
            cur, last = _walk(d, path, create=False)
            if isinstance(last, str) and last not in cur:
                raise OverrideError(f"override {path}: does not exist (nothing to scale)")
            f, unit = float(op[2]), op[3]

            def sc(v, where):
                if isinstance(v, list):
                    return [sc(x, f"{where}[{i}]") for i, x in enumerate(v)]
                try:
                    x = si(v, unit) * f
                    # schema 2: a quantity carries its unit (bare numbers only where dimensionless)
                    return x if unit in ("1", "") else f"{x!r} {unit}"
                except UnitError as e:
                    raise OverrideError(f"override {where} = {v!r}: cannot scale ({e})") from None
            cur[last] = sc(cur[last], path)
        else:
            raise OverrideError(f"override {op!r}: unknown operation {kind!r}")
    return d


def case_id(ops) -> str:
    """Stable id of a case: SHA-256 of the canonical JSON of its override list."""
    s = json.dumps(ops, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(s.encode()).hexdigest()[:16]
