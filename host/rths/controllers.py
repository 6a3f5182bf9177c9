"""Per-actuator controller tables of a test description -> configuration records.

Every key, unit, bound and default is declared in firmware/schema/records.toml (records
comp, ats, iff, mr, act_io, safety) and listed in docs/test-description.md; this module
derives the fields the schema marks `derive` (ATS initial coefficients from the
expected delay, IFF frequencies from f_s, the symmetric stroke, "auto" values) and
checks what spans two tables.
"""
from __future__ import annotations

import math

from . import schema
from .tomlread import Section, TestFileError


def _range(sec: Section, k: str, unit: str, default, bare: bool):
    v = sec.raw_value(k, default)
    if not isinstance(v, list) or len(v) != 2:
        raise TestFileError(f"{sec.key(k)} = {v!r}: expected [min, max]")
    lo = schema.quantity(v[0], unit, f"{sec.key(k)}[0]", bare=bare)
    hi = schema.quantity(v[1], unit, f"{sec.key(k)}[1]", bare=bare)
    return lo, hi


def comp_record(a: dict, path: str, dt_tick: float) -> dict:
    c = Section(dict(a["compensator"]), f"{path}.compensator", a["_raw"])
    r = c.fields("comp", skip=("alpha",))
    if c.has("alpha"):
        r["alpha"] = c.field("comp", "alpha")
    else:  # inverse compensation: delta = the delay, at least one tick
        r["alpha"] = min(1000.0, max(1.0, r["tau"] / dt_tick))
    c.finish()
    return r


def ats_record(a: dict, path: str) -> dict:
    s = Section(dict(a.get("ats") or {}), f"{path}.ats", a["_raw"])
    r = s.fields("ats")
    d = s.q("expected_delay", "s", 0.02)
    schema.check_input(d, "actuator[].ats.expected_delay", s.key("expected_delay"))
    a0 = _range(s, "a0_range", "1", [0.7, 1.3], True)
    a1 = _range(s, "a1_range", "s", ["0 s", "80 ms"], False)
    a2 = _range(s, "a2_range", "s**2", [0.0, 0.0032], True)
    r["a_init"] = [1.0, d, d * d / 2.0]
    r["a_min"] = [a0[0], a1[0], a2[0]]
    r["a_max"] = [a0[1], a1[1], a2[1]]
    s.finish()
    return r


def iff_record(a: dict, path: str) -> tuple[dict, list]:
    """The IFF record and the warnings it gives (c_total vs the c_opt rule)."""
    s = Section(dict(a["iff"]), f"{path}.iff", a["_raw"])
    warn = []
    r = {"kind": s.field("iff", "kind"), "m": s.field("iff", "m"),
         "gamma": s.field("iff", "gamma")}
    m = r["m"]
    c_opt = s.q("c_opt", "N*s/m", None)
    if c_opt is not None:
        schema.check_input(c_opt, "actuator[].iff.c_opt", s.key("c_opt"))
    rule = c_opt * math.sqrt(1.0 - m) if c_opt is not None and m < 1 else None
    if s.has("c_total"):
        r["c_tot"] = s.field("iff", "c_tot")
        if rule is not None and abs(r["c_tot"] - rule) > 1e-6 * rule:
            warn.append(f"{s.key('c_total')} = {r['c_tot']:.6g} N s/m differs from the rule "
                        f"c_opt sqrt(1 - m) = {rule:.6g} N s/m (ALGORITHMS.md 5.3 fact 3)")
    elif rule is not None:
        r["c_tot"] = rule
    else:
        raise TestFileError(f"{s.key('c_total')}: missing (give c_total, or c_opt: c_total = "
                            "c_opt sqrt(1 - m))")
    f_s = s.q("f_s", "Hz")
    schema.check_input(f_s, "actuator[].iff.f_s", s.key("f_s"))
    w_s = 2.0 * math.pi * f_s
    r["omega_s"] = w_s
    r["omega_q"] = s.q("omega_q_ratio", "1", 0.0) * w_s
    tau = s.raw_value("tau", "auto")
    r["tau"] = 0.0 if tau == "auto" else s.q("tau", "s")
    kind = schema.enum_name("iff_kind", r["kind"])
    r["tau_f"] = s.q("tau_f", "s", 1.0 / w_s if kind == "pure-drift-free" else 0.0)
    r["omega_f"] = s.q("omega_f_ratio", "1", 0.0) * w_s
    r["source"] = s.field("iff", "source", default=schema.enum_code(
        "iff_source", "measured" if r["gamma"] > 0 else "numerical"))
    s.finish()
    return r, warn


def mr_record(a: dict, path: str) -> dict:
    s = Section(dict(a["mr"]), f"{path}.mr", a["_raw"])
    r = {"kind": s.field("mr", "kind")}
    unit = "A" if schema.enum_name("mr_kind", r["kind"]) == "bang-bang" else "V"
    r["out_max"] = s.q("max", unit)
    r["out_safe"] = s.q("safe", unit, 0.0)
    ce = s.raw_value("c_e", "auto")
    r["c_e"] = -1.0 if ce == "auto" else s.q("c_e", "N*s/m")
    r["force_scale"] = s.field("mr", "force_scale")
    if s.has("force_scale") and r["force_scale"] != a["force_scale"]:
        raise TestFileError(f"{s.key('force_scale')} = {r['force_scale']:g} differs from "
                            f"{path}.force_scale = {a['force_scale']:g}: the MR law and the "
                            "model must scale the measured force alike")
    if not s.has("force_scale"):
        r["force_scale"] = a["force_scale"]
    s.finish()
    return r


LIMIT_KEYS_RUN = ("stroke", "velocity", "force")  # required by `rths run` (a real target)


def safety_record(a: dict, path: str) -> tuple[dict, list]:
    """The SAFETY record and the limit keys that were left at their defaults."""
    L = Section(dict(a.get("limits") or {}), f"{path}.limits", a["_raw"])
    defaulted = [k for k in LIMIT_KEYS_RUN
                 if not (L.has(k) or (k == "stroke" and (L.has("stroke_min") or L.has("stroke_max"))))]
    r = L.fields("safety", skip=("x_min", "x_max"))
    if L.has("stroke"):
        st = L.q("stroke", "m")
        schema.check_input(st, "actuator[].limits.stroke", L.key("stroke"))
        r["x_min"], r["x_max"] = -st, st
    else:
        r["x_min"] = L.field("safety", "x_min")
        r["x_max"] = L.field("safety", "x_max")
    L.finish()
    return r, [f"{path}.limits.{k}" for k in defaulted]


def actuator_records(desc, k: int, a: dict, cfg: dict) -> None:
    """Fill cfg's per-actuator records for actuator k (wire values)."""
    path = f"actuator[{k}]"
    dt_tick = 1.0 / desc.rate_hz
    comp = comp_record(a, path, dt_tick)
    cfg.setdefault("comp", {})[k] = comp
    if comp["kind"] == schema.enum_code("compensator", "ats") or a.get("ats") is not None:
        cfg.setdefault("ats", {})[k] = ats_record(a, path)
    if a.get("iff") is not None:
        r, warn = iff_record(a, path)
        cfg.setdefault("iff", {})[k] = r
        desc.warnings += warn
    if a.get("mr") is not None:
        cfg.setdefault("mr", {})[k] = mr_record(a, path)
    cfg.setdefault("act_io", {})[k] = {"disp_scale": a["disp_scale"], "use_force": 1.0 if a["use_force"] else 0.0}
    r, defaulted = safety_record(a, path)
    cfg.setdefault("safety", {})[k] = r
    desc.defaulted_limits += defaulted
