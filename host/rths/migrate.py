"""`rths migrate`: rewrite a test description of an older schema version for this one.

Schema 1 -> 2 (firmware/schema/records.toml):
- every quantity whose unit a person could mistake (any field with a unit and
  `bare = false`) must carry its unit: a bare number N (which schema 1 took as SI) becomes
  the string "N <SI unit>", so the numbers are unchanged;
- MR `max` / `safe` get A (bang-bang) or V (clipped-voltage);
- `[test] schema = 2` is written.
Matrices keep their bare numbers (their unit key beside them defaults to SI).  Comments,
order and layout of the file are kept: only the changed values are rewritten.
"""
from __future__ import annotations

import re
import tomllib

from . import schema
from .tomlread import TestFileError

_TABLE = re.compile(r"^\s*(\[\[?)\s*([A-Za-z0-9_.\-]+)\s*\]\]?\s*(#.*)?$")
_KV = re.compile(r"^(\s*)([A-Za-z0-9_\-]+)(\s*=\s*)(.*?)(\s*(#.*)?)$")
_NUM = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")

_MATRIX_KEYS = {"structure.mass_matrix", "structure.stiffness_matrix", "structure.damping.matrix"}


def _unit_rules():
    """TOML key template -> [(condition, unit, bare)]; condition = (variant key, name) or
    None."""
    rules: dict = {}
    for r in schema.S.RECORDS:
        vf = r["variant_field"]
        vkey = None
        if vf:
            f = next(x for x in r["fields"] if x["name"] == vf)
            vkey = f["toml"]
        for f in r["fields"]:
            if f["toml"] and not f["derive"] and f["type"] == "f64":
                rules.setdefault(f["toml"], []).append((None, f["unit"], f["bare"]))
        for vn, fl in r["variants"].items():
            for f in fl:
                if f["toml"] and not f["derive"] and f["type"] == "f64":
                    rules.setdefault(f["toml"], []).append(((vkey, vn), f["unit"], f["bare"]))
        for i in r["inputs"]:
            unit = i.get("unit", "")
            if i.get("type") in ("f64", "f64[]", "f64[2]", "f64|auto") and unit:
                rules.setdefault(i["key"], []).append((None, unit, i.get("bare", unit in ("", "1"))))
    return rules


def _template(path: str) -> str:
    return re.sub(r"\[\d+\]", "[]", path)


def _lookup(data: dict, path: str):
    cur = data
    for part in re.findall(r"[^.\[\]]+|\[\d+\]", path):
        if part.startswith("["):
            i = int(part[1:-1])
            if not isinstance(cur, list) or i >= len(cur):
                return None
            cur = cur[i]
        else:
            if not isinstance(cur, dict) or part not in cur:
                return None
            cur = cur[part]
    return cur


def migrate_text(text: str) -> tuple[str, list[str]]:
    """(new text, list of changes).  Raises TestFileError for a file that is not TOML."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise TestFileError(f"not valid TOML ({e})") from None
    rules = _unit_rules()
    changes: list[str] = []
    out = []
    table, counts = "", {}
    lines = text.split("\n")
    for ln in lines:
        m = _TABLE.match(ln)
        if m:
            name = m.group(2)
            if m.group(1) == "[[":
                counts[name] = counts.get(name, -1) + 1
            table = _indexed(name, counts)
            out.append(ln)
            continue
        kv = _KV.match(ln)
        if not kv:
            out.append(ln)
            continue
        indent, key, eq, val, tail = kv.group(1), kv.group(2), kv.group(3), kv.group(4), kv.group(5) or ""
        path = f"{table}.{key}" if table else key
        tmpl = _template(path)
        if tmpl in _MATRIX_KEYS:
            out.append(ln)
            continue
        unit, bare = _rule(rules, tmpl, data, path)
        if tmpl in ("actuator[].mr.max", "actuator[].mr.safe"):
            kind = _lookup(data, path.rsplit(".", 1)[0] + ".kind") or "bang-bang"
            unit, bare = ("A" if kind == "bang-bang" else "V"), False
        if unit is None or bare:
            out.append(ln)
            continue
        new = _convert(val.strip(), unit)
        if new is not None and new != val.strip():
            changes.append(f"{path}: {val.strip()} -> {new}")
            ln = f"{indent}{key}{eq}{new}{tail}"
        out.append(ln)
    text2 = "\n".join(out)
    if "schema" not in (data.get("test") or {}):
        text2, ch = _set_schema(text2)
        changes.append(ch)
    return text2, changes


def _indexed(name: str, counts: dict) -> str:
    """'actuator.limits' -> 'actuator[2].limits': every prefix that is an array of tables
    gets its current index."""
    parts = name.split(".")
    out = []
    for i, p in enumerate(parts):
        prefix = ".".join(parts[: i + 1])
        out.append(f"{p}[{counts[prefix]}]" if prefix in counts else p)
    return ".".join(out)


def _rule(rules, tmpl, data, path):
    cands = rules.get(tmpl)
    if not cands:
        return None, True
    base = path.rsplit(".", 1)[0]
    for cond, unit, bare in cands:
        if cond is None:
            return unit, bare
        vkey, vn = cond
        vval = _lookup(data, base + "." + vkey.rsplit(".", 1)[-1])
        if isinstance(vval, str) and vval.lower() == vn:
            return unit, bare
    return None, True


def _convert(val: str, unit: str):
    """A bare number (or a one-line array of them) -> quoted quantities in `unit`."""
    if "{" in unit:
        return None
    if _NUM.match(val):
        if float(val) == 0.0:
            return None
        return f'"{val} {unit}"'
    if val.startswith("[") and val.endswith("]"):
        items = [x.strip() for x in val[1:-1].split(",") if x.strip()]
        if items and all(_NUM.match(x) or x.startswith('"') for x in items):
            conv = [f'"{x} {unit}"' if _NUM.match(x) and float(x) != 0.0 else x for x in items]
            return "[" + ", ".join(conv) + "]"
    return None


def _set_schema(text: str) -> tuple[str, str]:
    lines = text.split("\n")
    for i, ln in enumerate(lines):
        if re.match(r"^\s*\[test\]\s*(#.*)?$", ln):
            lines.insert(i + 1, f"schema = {schema.SCHEMA_VERSION}")
            return "\n".join(lines), f"test.schema = {schema.SCHEMA_VERSION} (added)"
    return f"[test]\nschema = {schema.SCHEMA_VERSION}\n\n" + text, f"[test] schema = {schema.SCHEMA_VERSION} (added)"
