"""The schema walk: every field of every record at and just beyond its bounds.

A base configuration holds every record and every variant (`base_config`); `cases`
mutates one value at a time to its minimum, maximum, the nearest doubles outside them,
NaN, +Inf, -Inf (integers: also a half step; enumerations: codes that do not exist) and
yields the mutated configuration with the generated Python validator's verdict.  The
same cases feed
  - tests/host/test_schema_walk.py: the Python validator and the firmware's generated C
    decoder accept and reject exactly the same values, naming the same field;
  - tests/firmware/test_schema_walk.c: the C decoder replays the cases (also under ASan)
    from the file tests/scripts/schema_walk.py writes (`make` builds it);
  - tests/fuzz/corpus/make_seeds.py: fuzz seeds.
Standard library only (it runs before any venv exists).
"""
from __future__ import annotations

import copy
import math
import re
import struct
import zlib

try:  # inside the package, or imported by path from the tests' scripts
    from . import _schema as S
except ImportError:  # pragma: no cover
    import _schema as S  # type: ignore

N_ACT = 5     # actuators of the base configuration: one per emulated specimen kind
N_DOF = 3


def _defaults(name, variant=None):
    r = S.BY_NAME[name]
    out = {}

    def val(f):
        if f["nan"] == "nominal":
            return float("nan")
        d = f["default"]
        if f["type"] == "enum":
            return S.ENUMS[f["enum"]][d] if d is not None else min(S.ENUMS[f["enum"]].values())
        if f["type"] == "bool":
            return 1.0 if d else 0.0
        if isinstance(d, list):
            return [float(x) for x in d]
        if isinstance(d, (int, float)):
            return d
        return None
    for f in r["fields"]:
        out[f["name"]] = val(f)
    if r["variant_field"]:
        vf = next(f for f in r["fields"] if f["name"] == r["variant_field"])
        vn = variant or vf["default"] or next(iter(r["variants"]))
        out[r["variant_field"]] = S.ENUMS[vf["enum"]][vn]
        for f in r["variants"][vn]:
            out[f["name"]] = val(f)
    return out


def base_config() -> dict:
    """A configuration the generated validator accepts, with every record and variant."""
    n = N_DOF
    c = {"run": {**_defaults("run"), "duration_s": 2.0, "n_act": N_ACT, "init_cmd": [0.0] * N_ACT},
         "monitor": {"count": 2, "dof": [0, n - 1]},
         "model": {**_defaults("model"), "n": n, "damping": 1, "zeta": 0.05, "mode_a": 1, "mode_b": 2},
         "mass": {"values": [1000.0 if i == j else 0.0 for j in range(n) for i in range(n)]},
         "k_lin": {"values": [2e6 if i == j else (-1e6 if abs(i - j) == 1 else 0.0)
                              for j in range(n) for i in range(n)]},
         "c_given": {"values": [100.0 if i == j else 0.0 for j in range(n) for i in range(n)]},
         "iota": {"values": [1.0] * n},
         "ground": {"dt": 0.01, "scale": 1.0, "count": 4, "accel": [0.0, 1.0, -1.0, 0.0]},
         "integrator": _defaults("integrator"), "shaping": _defaults("shaping"),
         "safety_global": {**_defaults("safety_global"), "v_hold": 0.01},
         "emu_global": _defaults("emu_global")}
    c["load"] = []
    for vn in S.BY_NAME["load"]["variants"]:
        L = {**_defaults("load", vn), "dof": n - 1, "amplitude": 100.0, "t0": 0.0}
        if vn == "ramp":
            L["t_ramp"] = 0.5
        elif vn == "sine_train":
            L["period"] = 0.5
        else:
            L.update({"dt": 0.01, "count": 3, "values": [0.0, 1.0, 0.0]})
        c["load"].append(L)
    elem_params = {
        "linear": {"k": 1e5, "c": 10.0},
        "bilinear": {"k0": 1e6, "fy": 1e4, "b": 0.05},
        "boucwen": {"alpha": 0.1, "k0": 1e5, "gamma": 50.0, "beta": 50.0},
        "curee": {"f0": 22241.1, "fi": 2579.97, "du": 0.096774, "k0": 1544600.0, "r1": 0.067,
                  "r2": -0.132, "r3": 1.164, "r4": 0.012, "alpha": 0.75, "beta": 1.1},
        "viscous_toggle": {"c0": 1e4, "f": 2.0},
        "maxwell": {"k_d": 1e6, "c_d": 1e4, "alpha": 0.5},
    }
    c["element"] = []
    for vn in S.BY_NAME["element"]["variants"]:
        c["element"].append({**_defaults("element", vn), "dof_i": 0, "dof_j": 1, **elem_params[vn]})
    emu_act = ["benchmark", "servo", "delay_lag", "delay_lag", "delay_lag"]
    emu_spec = ["msd", "msd", "maxwell", "mr", "curee"]
    for k in range(N_ACT):
        c.setdefault("exp_act", {})[k] = {**_defaults("exp_act"), "dof_i": -1, "dof_j": 0,
                                          "k_est": 1e5}
        c.setdefault("comp", {})[k] = {**_defaults("comp"), "kind": 2, "tau": 0.01, "alpha": 2.0}
        c.setdefault("act_io", {})[k] = _defaults("act_io")
        c.setdefault("safety", {})[k] = {**_defaults("safety"), "x_min": -0.2, "x_max": 0.2}
        c.setdefault("emu_act", {})[k] = {**_defaults("emu_act", emu_act[k]), "m_act": 10.0}
        if emu_act[k] == "delay_lag":
            c["emu_act"][k]["T"] = 0.005
        c.setdefault("emu_spec", {})[k] = {**_defaults("emu_spec", emu_spec[k])}
        if emu_spec[k] == "msd":
            c["emu_spec"][k].update({"m": 1.0, "c": 10.0, "k": 1e5})
        c.setdefault("emu_sensor", {})[k] = _defaults("emu_sensor")
        c.setdefault("act_cal", {})[k] = _defaults("act_cal")
        c.setdefault("emu_daq", {})[k] = _defaults("emu_daq")
    c["ats"] = {0: {**_defaults("ats"), "a_init": [1.0, 0.02, 0.0002], "a_min": [0.7, 0.0, 0.0],
                    "a_max": [1.3, 0.08, 0.0032]}}
    c["comp"][0]["kind"] = 5
    c["mr"] = {1: {**_defaults("mr"), "out_max": 2.0, "c_e": -1.0}}
    c["iff"] = {1: {**_defaults("iff"), "m": -2.0, "c_tot": 500.0, "omega_s": 6.28,
                    "omega_q": 0.8, "tau": 0.0, "tau_f": 0.0, "omega_f": 0.0, "source": 0}}
    c["emu_fault"] = [{**_defaults("emu_fault"), "kind": 1, "tick": 100, "act": 0}]
    # issue 16: an LTI cascade on actuator 2 (a lead between converters, then a PI with
    # back-calculation), an experimental setup of actuators 3 and 4 (ux, rz), the online
    # stability indicator, the coupled emulator plant
    c["comp"][2]["kind"] = S.ENUMS["compensator"]["lti"]
    c["lti"] = {2: {**_defaults("lti"), "n_stages": 2}}
    st0 = {**_defaults("lti_stage"), "act": 2, "stage": 0, "nx": 1, "nu": 1, "ny": 1,
           "src": [0, 0, 0, 0], "saturate": 0.0, "adc_on": 1.0, "adc_q": 2.0 ** -18, "adc_lo": -3.8,
           "adc_hi": 3.8, "dac_on": 1.0, "dac_q": 2.0 ** -18, "dac_lo": -3.8, "dac_hi": 3.8,
           "na": 1, "nb": 1, "nc": 1, "nd": 1, "nl": 0,
           "A": [-0.0226], "B": [1.0], "C": [-24.9], "D": [25.35], "L": []}
    st1 = {**_defaults("lti_stage"), "act": 2, "stage": 1, "nx": 1, "nu": 2, "ny": 1,
           "src": [2, 1, 0, 0], "aw": S.ENUMS["lti_aw"]["backcalc"], "saturate": 1.0,
           "y_lo": -0.1, "y_hi": 0.1, "adc_on": 0.0, "dac_on": 0.0,
           "na": 1, "nb": 2, "nc": 1, "nd": 2, "nl": 1,
           "A": [1.0], "B": [0.0232, -0.0232], "C": [1.0], "D": [2.0116, -2.0116], "L": [0.5]}
    c["lti_stage"] = [st0, st1]
    c["setup"] = _defaults("setup")
    c["setup_act"] = {3: {**_defaults("setup_act"), "dof": 0, "base": [-1.2, 0.0], "attach": [0.0, 0.0]},
                      4: {**_defaults("setup_act"), "dof": 2, "base": [-1.2, 0.6], "attach": [0.0, 0.6]}}
    c["safe_ind"] = {**_defaults("safe_ind"), "e_min": 0.01, "c_exp": [0.0] * N_ACT}
    c["emu_coupled"] = {**_defaults("emu_coupled"), "k_link": 2e8, "m_x": 100.0, "m_y": 100.0,
                        "j_z": 10.0, "k_x": 1e6, "k_rz": 1e6}
    c["emu_coupled_act"] = {k: {"base": [-1.2, 0.6 * (k - 3)], "attach": [0.0, 0.6 * (k - 3)]}
                            for k in (3, 4)}
    # FE frame records (docs/fe.md): decoded beside the model here (the staging, not the
    # decoder, refuses a test with both)
    c["fe_model"] = {**_defaults("fe_model"), "n_nodes": 2, "alpha_m": 0.1, "beta_k_init": 0.001}
    c["fe_node"] = [{**_defaults("fe_node"), "x": 0.0, "y": 0.0, "fix": 7},
                    {**_defaults("fe_node"), "x": 0.0, "y": 3.0, "mx": 1e3, "my": 1e3, "mr": 1.0}]
    c["fe_mpc"] = [{**_defaults("fe_mpc"), "kind": 1, "retained": 0, "constrained": 1, "dofs": 1}]
    c["fe_material"] = [{**_defaults("fe_material"), "type": 3, "n": 3, "p": [345e6, 200e9, 0.02]}]
    c["fe_section"] = [{**_defaults("fe_section"), "first_part": 0, "n_parts": 1}]
    c["fe_part"] = [{**_defaults("fe_part"), "kind": 1, "material": 0, "n1": 4, "n2": 1,
                     "v": [-0.1, -0.1, 0.1, 0.1, 0.0, 0.0, 0.0, 0.0]}]
    c["fe_element"] = [{**_defaults("fe_element"), "type": 1, "node_i": 0, "node_j": 1,
                        "transf": 1, "dir": [0.0, 0.0, 0.0], "mat": [0.0, 0.0, 0.0],
                        "A": 0.01, "E": 200e9, "I": 1e-4, "orient": [0.0, 0.0, 0.0, 0.0]}]
    c["fe_series"] = [{**_defaults("fe_series"), "kind": 3, "dt": 0.01, "count": 3,
                       "values": [0.0, 1.0, 0.0]}]
    c["fe_excite"] = [{**_defaults("fe_excite"), "dir": 1, "series": 0}]
    c["fe_pattern"] = [{**_defaults("fe_pattern"), "series": 0, "n_loads": 1}]
    c["fe_load"] = [{**_defaults("fe_load"), "node": 1, "fx": 10.0}]
    c["fe_recorder"] = [{**_defaults("fe_recorder"), "kind": 1, "index": 1}]
    for k in range(N_ACT):
        c.setdefault("fe_act", {})[k] = {**_defaults("fe_act"), "n_terms": 1, "node": [1],
                                         "comp": [0], "w": [1.0]}
    S.validate(c)  # the base must be valid
    return c


# ---- bounds ---------------------------------------------------------------------------
class _NS(dict):
    __getattr__ = dict.__getitem__


def _bound(b, rec_vals: dict, cfg: dict):
    if b is None:
        return None
    if isinstance(b, (int, float)):
        return float(b)
    env = {k: v for k, v in rec_vals.items() if not isinstance(v, list)}
    env.update({k: float(v) for k, v in S.LIMITS.items()})
    env["run"] = _NS(cfg["run"])
    env["model"] = _NS(cfg.get("model") or {})
    return float(eval(b, {"__builtins__": {}, "floor": math.floor}, env))  # noqa: S307 (schema text)


def _values(f: dict, rec_vals: dict, cfg: dict):
    """(label, value) of the walk for one field."""
    out = [("NaN", float("nan")), ("+Inf", float("inf")), ("-Inf", float("-inf"))]
    t = f["type"]
    if t == "enum":
        codes = sorted(S.ENUMS[f["enum"]].values())
        out += [("code below", codes[0] - 1.0), ("code above", codes[-1] + 1.0), ("half code", codes[0] + 0.5)]
        return out
    if t == "bool":
        return out + [("2", 2.0), ("0.5", 0.5), ("-1", -1.0)]
    try:
        lo = _bound(f["min"], rec_vals, cfg)
        gt = _bound(f["gt"], rec_vals, cfg)
        hi = _bound(f["max"], rec_vals, cfg)
        lt = _bound(f["lt"], rec_vals, cfg)
    except (KeyError, TypeError):
        return out
    if lo is not None:
        out += [("min", lo), ("below min", math.nextafter(lo, -math.inf))]
        if t == "int":
            out += [("min - 1", lo - 1.0), ("min + 0.5", lo + 0.5)]
    if gt is not None:
        out += [("at exclusive min", gt), ("above exclusive min", math.nextafter(gt, math.inf))]
    if hi is not None:
        out += [("max", hi), ("above max", math.nextafter(hi, math.inf))]
        if t == "int":
            out += [("max + 1", hi + 1.0)]
    if lt is not None:
        out += [("at exclusive max", lt), ("below exclusive max", math.nextafter(lt, -math.inf))]
    return out


def _instances(cfg: dict):
    """(record, index, values dict) of every record instance in cfg."""
    for r in S.RECORDS:
        v = cfg.get(r["name"])
        if v is None:
            continue
        if r["count"] == "one":
            yield r, -1, v
        elif r["count"] == "actuator":
            for k in sorted(v):
                yield r, k, v[k]
        else:
            for i, x in enumerate(v):
                yield r, i, x


def _fields_of(r: dict, vals: dict):
    out = list(r["fields"])
    if r["variant_field"]:
        vf = next(f for f in r["fields"] if f["name"] == r["variant_field"])
        code = int(vals[r["variant_field"]])
        vn = next(k for k, c in S.ENUMS[vf["enum"]].items() if c == code)
        out += r["variants"][vn]
    return out


def _locate(cfg, rname, idx):
    v = cfg[rname]
    return v if S.BY_NAME[rname]["count"] == "one" else v[idx]


def verdict(cfg: dict):
    """None (accepted) or (code name, key, index) of the generated Python validator."""
    try:
        S.validate(cfg)
    except S.Err as e:
        return (e.code, e.key, e.index)
    return None


def cases(cfg: dict | None = None):
    """Yield (label, mutated cfg, verdict)."""
    base = cfg or base_config()
    for r, idx, vals in list(_instances(base)):
        for f in _fields_of(r, vals):
            for label, v in _values(f, vals, base):
                c = copy.deepcopy(base)
                rv = _locate(c, r["name"], idx)
                if f["arr"]:
                    if not rv[f["name"]]:
                        continue
                    rv[f["name"]][0] = v
                else:
                    rv[f["name"]] = v
                name = f"{r['name']}[{idx}].{f['name']} = {label} ({v!r})" if idx >= 0 else \
                    f"{r['name']}.{f['name']} = {label} ({v!r})"
                yield name, c, verdict(c)


# ---- encoding (no validation: the walk feeds bad values on purpose) -------------------
def encode(cfg: dict) -> bytes:
    body, n = b"", 0
    for r in S.RECORDS:
        v = cfg.get(r["name"])
        if v is None:
            continue
        items = ([(None, v)] if r["count"] == "one" else
                 sorted(v.items()) if r["count"] == "actuator" else [(None, x) for x in v])
        for act, vals in items:
            p = S.payload(r["name"], vals, act)
            pl = struct.pack("<%dd" % len(p), *p)
            body += struct.pack("<HHI", r["tag"], 0, len(pl)) + pl
            n += 1
    return b"RTHSCFG\0" + struct.pack("<IIII", S.SCHEMA_VERSION, 24 + len(body),
                                      zlib.crc32(body) & 0xFFFFFFFF, n) + body


def status_codes(header_text: str) -> dict:
    """name -> value from status.h (its X(NAME, value, "message") table)."""
    return {m.group(1): int(m.group(2)) for m in
            re.finditer(r"X\(\s*(RTHS_(?:OK|E_[A-Z0-9_]+))\s*,\s*(\d+)", header_text)}


def write_corpus(path, status_h: str) -> int:
    """The walk as a binary file for tests/firmware/test_schema_walk.c:
    u32 count, then per case: u32 blob length, blob, i32 code, i32 index, u16 key length,
    key, u16 name length, name."""
    codes = status_codes(status_h)
    out = bytearray()
    n = 0
    for name, c, v in cases():
        blob = encode(c)
        code, key, index = (0, "", -1) if v is None else (codes[v[0]], v[1], v[2])
        kb, nb = key.encode(), name.encode()
        out += struct.pack("<I", len(blob)) + blob + struct.pack("<iiH", code, index, len(kb)) + kb
        out += struct.pack("<H", len(nb)) + nb
        n += 1
    with open(path, "wb") as f:
        f.write(struct.pack("<I", n) + bytes(out))
    return n
