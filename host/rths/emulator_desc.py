"""The [emulator] section of a test description (SIL / HIL only) -> emulator records.

Keys, units, bounds: firmware/schema/records.toml (records emu_global, emu_act, emu_spec,
emu_sensor, emu_fault).  A parameter of a nominal set (benchmark, servo, Maxwell, MR,
CUREE) that is not given travels as NaN: the emulator uses its own nominal value
(hil/emu/emu.c), so the numbers live in one place.
"""
from __future__ import annotations

import math

from . import schema
from .tomlread import Section, TestFileError

# the specimen the SIL uses when a test has no [emulator] section (hil/emu/emu.c
# rths_emu_config_default): stated to the user, never silent
DEFAULT_SPECIMEN = "a delay_lag actuator (no delay, 5 ms first-order lag) with no specimen (free actuator)"


def _act(a: Section) -> tuple[dict, dict, dict]:
    kind = a.field("emu_act", "kind")
    vn = schema.enum_name("emu_act", kind)
    r = {"kind": kind}
    r.update(a.fields("emu_act", skip=("kind",)))
    vf = a.fields("emu_act", vn)
    for k in list(vf):
        if k in r:
            continue
        r[k] = vf[k]
    if vn == "delay_lag":
        if a.has("lag"):
            r["T"] = a.q("lag", "s")
        else:
            r["T"] = 0.005 if int(r["order"]) == 1 else 0.0
    for f in schema.fields("emu_act", vn):  # variant fields without a key in the file
        r.setdefault(f["name"], schema.default_value(f))
    sp = a.sub("specimen", {"model": "none"})
    skind = sp.field("emu_spec", "kind")
    sv = schema.enum_name("emu_spec", skind)
    s = {"kind": skind, "toggle_c0": sp.field("emu_spec", "toggle_c0"),
         "toggle_f": sp.field("emu_spec", "toggle_f")}
    if sv == "maxwell":
        alpha = sp.field("emu_spec", "alpha", sv)
        s["alpha"] = alpha
        unit = "N*(s/m)**" + repr(0.4 if math.isnan(alpha) else alpha)
        s["c_d"] = sp.field("emu_spec", "c_d", sv, unit=unit)
        s["k_d"] = sp.field("emu_spec", "k_d", sv)
    else:
        s.update(sp.fields("emu_spec", sv))
    sp.finish()
    se = a.sub("sensors", {})
    sens = se.fields("emu_sensor")
    daq = se.fields("emu_daq") if se.has("force_offset") or se.has("disp_offset") else None
    se.finish()
    return r, s, sens, daq


def _coupled_act(ca: Section | None, desc, k: int, a: Section) -> dict:
    """Geometry of emulated actuator k of the coupled plant: [emulator.actuator.coupled]
    base / attach, by default the firmware's [actuator.setup] geometry (the lab as the
    controller knows it)."""
    su = desc.actuators[k].get("setup") if k < len(desc.actuators) else None
    out = {}
    for name in ("base", "attach"):
        if ca is not None and ca.has(name):
            out[name] = ca.field("emu_coupled_act", name)
        elif su is not None and name in su:
            out[name] = schema.read_value(su[name], schema.field("setup_act", name),
                                          f"actuator[{k}].setup.{name}")
        else:
            raise TestFileError(f"{a.key('coupled')}.{name}: missing (no actuator[{k}].setup.{name} to default to)")
    if ca is not None:
        ca.finish()
    return out


def emulator_records(desc, cfg: dict) -> None:
    if desc.emulator is None:
        desc.warnings.append(f"no [emulator] section: the SIL emulates {DEFAULT_SPECIMEN}")
        return
    e = Section(desc.emulator, "emulator", desc.raw_keys)
    cfg["emu_global"] = e.fields("emu_global")
    acts = e.subs("actuator")
    if len(acts) > len(desc.actuators):
        raise TestFileError(f"emulator.actuator: {len(acts)} emulated actuators for "
                            f"{len(desc.actuators)} [[actuator]] entries")
    cp = e.sub("coupled", None)
    for k, a in enumerate(acts):
        r, s, sens, daq = _act(a)
        ca = a.sub("coupled", None)
        if ca is not None or cp is not None:
            cfg.setdefault("emu_coupled_act", {})[k] = _coupled_act(ca, desc, k, a)
        a.finish()
        cfg.setdefault("emu_act", {})[k] = r
        cfg.setdefault("emu_spec", {})[k] = s
        cfg.setdefault("emu_sensor", {})[k] = sens
        if daq is not None:
            cfg.setdefault("emu_daq", {})[k] = daq
    if cp is not None:
        cfg["emu_coupled"] = cp.fields("emu_coupled")
        cp.finish()
        if len(acts) != len(desc.actuators):
            raise TestFileError(f"emulator.coupled: every [[actuator]] needs its [[emulator.actuator]] "
                                f"(the coupled plant drives the node with all of them)")
    elif "emu_coupled_act" in cfg:
        raise TestFileError("emulator.actuator[].coupled: given without an [emulator.coupled] table")
    faults = []
    for f in e.subs("fault"):
        r = {"kind": f.field("emu_fault", "kind")}
        at = f.q("at", "s")
        schema.check_input(at, "emulator.fault[].at", f.key("at"))
        r["tick"] = int(round(at * desc.rate_hz))
        r["duration"] = f.field("emu_fault", "duration")
        act = f.integer("actuator", 1)
        if not 1 <= act <= len(desc.actuators):
            raise TestFileError(f"{f.key('actuator')} = {act}: expected an actuator number in 1..{len(desc.actuators)}")
        r["act"] = act - 1
        r["channel"] = f.field("emu_fault", "channel")
        r["value"] = f.field("emu_fault", "value")
        f.finish()
        faults.append(r)
    if faults:
        cfg["emu_fault"] = faults
    e.finish()
