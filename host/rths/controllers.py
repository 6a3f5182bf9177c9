"""Per-actuator controller tables of a test description -> configuration records.

Every key, unit, bound and default is declared in firmware/schema/records.toml (records
comp, ats, iff, mr, act_io, safety) and listed in docs/test-description.md; this module
derives the fields the schema marks `derive` (ATS initial coefficients from the
expected delay, IFF frequencies from f_s, the symmetric stroke, "auto" values) and
checks what spans two tables.
"""
from __future__ import annotations

import math

import numpy as np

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
    a0i = s.q("a0_initial", "1", 1.0)
    schema.check_input(a0i, "actuator[].ats.a0_initial", s.key("a0_initial"))
    a2i = s.q("a2_initial", "s**2", d * d / 2.0, bare=True)
    schema.check_input(a2i, "actuator[].ats.a2_initial", s.key("a2_initial"))
    r["a_init"] = [a0i, d, a2i]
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


# ---- LTI controller cascade (compensator kind lti) ---------------------------------------

BUS_TARGET, BUS_MEASURED = 0, 1      # the cascade's external inputs (exec_tick.c command_path)


def _matrix(sec: Section, k: str, rows: int | None, cols: int | None, what: str) -> np.ndarray:
    """A matrix of bare numbers written as rows; absent = empty (0 rows).  rows/cols: the
    expected shape (None: taken from the value)."""
    v = sec.raw_value(k, None)
    if v is None or v == []:
        m = np.zeros((0, cols or 0))
    else:
        if not isinstance(v, list) or not all(isinstance(r, list) for r in v) or len({len(r) for r in v}) != 1:
            raise TestFileError(f"{sec.key(k)}: expected a matrix as a list of rows, e.g. [[1.0, 0.0], [0.0, 1.0]]")
        m = np.array([[schema.quantity(x, "1", f"{sec.key(k)}[{i}][{j}]", bare=True) for j, x in enumerate(r)]
                      for i, r in enumerate(v)], dtype=float).reshape(len(v), len(v[0]))
    if rows is not None and cols is not None and m.size == 0 and rows * cols == 0:
        return np.zeros((rows, cols))
    if (rows is not None and m.shape[0] != rows) or (cols is not None and m.shape[1] != cols):
        raise TestFileError(f"{sec.key(k)}: {m.shape[0]} x {m.shape[1] if m.ndim == 2 else 0}, expected "
                            f"{rows if rows is not None else 'n'} x {cols if cols is not None else 'n'} ({what})")
    return m


def _bus_index(sec: Section, v, offsets: list, nys: list) -> int:
    """An input name ("target", "measured", "stage0", "stage1[1]") or a bus index -> index."""
    if isinstance(v, bool):
        raise TestFileError(f"{sec.key('inputs')}: {v!r} is not an input")
    if isinstance(v, int):
        if not 0 <= v < 2 + sum(nys):
            raise TestFileError(f"{sec.key('inputs')}: bus index {v} is not the target (0), the measured "
                                f"displacement (1) or an output of an earlier stage")
        return v
    import re
    s = str(v).strip().lower()
    if s == "target":
        return BUS_TARGET
    if s == "measured":
        return BUS_MEASURED
    m = re.fullmatch(r"stage(\d+)(?:\[(\d+)\])?", s)
    if not m:
        raise TestFileError(f"{sec.key('inputs')}: {v!r}: expected \"target\", \"measured\", \"stage<j>\" or "
                            f"\"stage<j>[i]\"")
    j, i = int(m.group(1)), int(m.group(2) or 0)
    if j >= len(offsets):
        raise TestFileError(f"{sec.key('inputs')}: {v!r}: stage {j} is not an earlier stage")
    if i >= nys[j]:
        raise TestFileError(f"{sec.key('inputs')}: {v!r}: stage {j} has {nys[j]} output(s)")
    return offsets[j] + i


def _range_m(sec: Section, k: str):
    v = sec.raw_value(k)
    if not isinstance(v, list) or len(v) != 2:
        raise TestFileError(f"{sec.key(k)} = {v!r}: expected [lo, hi], e.g. [\"-3.8 m\", \"3.8 m\"]")
    lo = schema.quantity(v[0], "m", f"{sec.key(k)}[0]")
    hi = schema.quantity(v[1], "m", f"{sec.key(k)}[1]")
    return lo, hi


def _conv(st: Section, name: str, rec: dict) -> None:
    c = st.sub(name, None)
    rec[f"{name}_on"] = 0.0
    if c is None:
        return
    rec[f"{name}_on"] = 1.0
    rec[f"{name}_q"] = c.field("lti_stage", f"{name}_q")
    if c.has("range"):
        rec[f"{name}_lo"], rec[f"{name}_hi"] = _range_m(c, "range")
    c.finish()


def stage_record(act: int, j: int, A, B, C, D, src, aw: int = 0, L=None, sat=None,
                 adc=None, dac=None) -> dict:
    """An lti_stage record (wire values; matrices column-major) from numpy matrices."""
    A, B, C, D = (np.atleast_2d(np.asarray(x, float)) for x in (A, B, C, D))
    nx, nu, ny = A.shape[0] if A.size else 0, D.shape[1], D.shape[0]
    if nx == 0:
        A, B, C = np.zeros((0, 0)), np.zeros((0, nu)), np.zeros((ny, 0))
    L = np.zeros((0, 0)) if L is None else np.atleast_2d(np.asarray(L, float))
    r = {**schema.defaults("lti_stage"), "act": act, "stage": j, "nx": nx, "nu": nu, "ny": ny,
         "src": [int(x) for x in src] + [0] * (schema.LIMITS["RTHS_LTI_MAX_IO"] - len(src)),
         "aw": aw, "saturate": 0.0, "adc_on": 0.0, "dac_on": 0.0,
         "na": nx * nx, "nb": nx * nu, "nc": ny * nx, "nd": ny * nu, "nl": L.size,
         "A": A.ravel(order="F").tolist(), "B": B.ravel(order="F").tolist(),
         "C": C.ravel(order="F").tolist(), "D": D.ravel(order="F").tolist(),
         "L": L.ravel(order="F").tolist()}
    if sat is not None:
        r["saturate"], r["y_lo"], r["y_hi"] = 1.0, float(sat[0]), float(sat[1])
    for name, cv in (("adc", adc), ("dac", dac)):
        if cv is not None:
            r[f"{name}_on"], r[f"{name}_q"], r[f"{name}_lo"], r[f"{name}_hi"] = 1.0, float(cv[0]), float(cv[1]), float(cv[2])
    return r


def _stages_written(s: Section, act: int) -> list:
    out, offsets, nys = [], [], []
    for j, st in enumerate(s.subs("stage")):
        inputs = st.raw_value("inputs", required=True)
        if not isinstance(inputs, list) or not inputs:
            raise TestFileError(f"{st.key('inputs')} = {inputs!r}: expected a list such as [\"target\", \"measured\"]")
        src = [_bus_index(st, v, offsets, nys) for v in inputs]
        nu = len(src)
        D = _matrix(st, "D", None, nu, "ny x nu, nu = the number of inputs")
        ny = D.shape[0]
        if ny == 0:
            raise TestFileError(f"{st.key('D')}: missing (required: ny x nu)")
        A = _matrix(st, "A", None, None, "nx x nx")
        nx = A.shape[0]
        if A.size and A.shape[1] != nx:
            raise TestFileError(f"{st.key('A')}: {A.shape[0]} x {A.shape[1]}, expected a square matrix")
        B = _matrix(st, "B", nx, nu, "nx x nu")
        C = _matrix(st, "C", ny, nx, "ny x nx")
        aw = st.field("lti_stage", "aw")
        L = _matrix(st, "L", nx, ny, "nx x ny") if aw == schema.enum_code("lti_aw", "backcalc") else None
        if aw != schema.enum_code("lti_aw", "backcalc") and st.has("L"):
            raise TestFileError(f"{st.key('L')}: given, but anti_windup is not \"backcalc\"")
        rec = stage_record(act, j, A, B, C, D, src, aw, L)
        if st.has("saturation"):
            rec["saturate"] = 1.0
            rec["y_lo"], rec["y_hi"] = _range_m(st, "saturation")
        _conv(st, "adc", rec)
        _conv(st, "dac", rec)
        st.finish()
        out.append(rec)
        offsets.append(2 + sum(nys))
        nys.append(ny)
    if not out:
        raise TestFileError(f"{s.key('stage')}: missing: give [[{s.path}.stage]] tables, or design = \"lead-pi\"")
    return out


def tustin(num, den, dt: float):
    """(A, B, C, D) of a proper continuous transfer function by Tustin (bilinear) at dt."""
    from scipy.signal import cont2discrete, tf2ss
    A, B, C, D = tf2ss(num, den)
    Ad, Bd, Cd, Dd, _ = cont2discrete((A, B, C, D), dt, method="bilinear")
    return Ad, Bd, Cd, Dd


def _stages_lead_pi(s: Section, act: int, dt: float) -> list:
    """design = "lead-pi": the lead on the target, then the PI on (lead output - measured)."""
    ld = s.sub("lead")
    b1 = ld.q("b1", "1")
    b0 = ld.q("b0", "1/s")
    a0 = ld.q("a0", "1/s")
    schema.check_input(a0, "actuator[].lti.lead.a0", ld.key("a0"))
    ld.finish()
    pi = s.sub("pi")
    kp = pi.q("kp", "1")
    ki = pi.q("ki", "1/s")
    schema.check_input(ki, "actuator[].lti.pi.ki", pi.key("ki"))
    pi.finish()
    conv = None
    cv = s.sub("converters", None)
    if cv is not None:
        step = cv.q("step", "m", 0.0)
        schema.check_input(step, "actuator[].lti.converters.step", cv.key("step"))
        lo, hi = _range_m(cv, "range")
        conv = (step, lo, hi)
        cv.finish()
    aw = s.choice("anti_windup", ("none", "hanus"), "none")
    A0, B0, C0, D0 = tustin([b1, b0], [1.0, a0], dt)
    A1, B1, C1, D1 = tustin([kp, ki], [1.0, 0.0], dt)
    B1e, D1e = np.hstack([B1, -B1]), np.hstack([D1, -D1])
    L1, aw1 = None, 0
    if aw == "hanus":
        if conv is None:
            raise TestFileError(f"{s.key('anti_windup')} = \"hanus\": needs converters (their range is the saturation)")
        # the PI's Hanus gain on its error (B1 D1^-1), as back-calculation on [lead, measured]
        L1, aw1 = B1 / D1[0, 0], schema.enum_code("lti_aw", "backcalc")
    return [stage_record(act, 0, A0, B0, C0, D0, [BUS_TARGET], adc=conv, dac=conv),
            stage_record(act, 1, A1, B1e, C1, D1e, [2, BUS_MEASURED], aw1, L1, adc=conv, dac=conv)]


def lti_records(a: dict, path: str, act: int, dt_tick: float) -> tuple[dict, list]:
    s = Section(dict(a.get("lti") or {}), f"{path}.lti", a["_raw"])
    design = s.choice("design", ("stages", "lead-pi"), "stages")
    rec = {"rho_max": s.field("lti", "rho_max")}
    stages = _stages_lead_pi(s, act, dt_tick) if design == "lead-pi" else _stages_written(s, act)
    s.finish()
    cap = schema.LIMITS["RTHS_LTI_MAX_STAGES"]
    if len(stages) > cap:
        raise TestFileError(f"{s.key('stage')}: {len(stages)} stages, the firmware holds at most {cap} "
                            "(RTHS_LTI_MAX_STAGES)")
    rec["n_stages"] = len(stages)
    return rec, stages


def lti_stage_matrices(stages: list) -> tuple:
    """((A, B, C, D, src), ...) of lti_stage records (rths.stability_mdof's LTI compensator)."""
    out = []
    for r in stages:
        nx, nu, ny = int(r["nx"]), int(r["nu"]), int(r["ny"])
        f = lambda v, m, n: np.asarray(v, float).reshape((m, n), order="F")  # noqa: E731
        out.append((f(r["A"], nx, nx), f(r["B"], nx, nu), f(r["C"], ny, nx), f(r["D"], ny, nu),
                    tuple(int(x) for x in r["src"][:nu])))
    return tuple(out)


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


CAL_CHANNELS = ("disp", "force", "current", "cmd", "i_cmd")


def calibration_record(a: dict, path: str) -> dict:
    """The ACT_CAL record of [actuator.calibration]: per channel {gain, offset, unit}, the
    force zeroing step (zero_force, zero_ticks).  The units name the lab side (logged
    with the test file); gains are SI per lab unit (readings) or lab units per SI unit
    (commands)."""
    cal = Section(dict(a["calibration"]), f"{path}.calibration", a["_raw"])
    r = {}
    for ch in CAL_CHANNELS:
        s = cal.sub(ch, {})
        r[f"{ch}_gain"] = s.field("act_cal", f"{ch}_gain")
        r[f"{ch}_offset"] = s.field("act_cal", f"{ch}_offset")
        s.string("unit", "-")
        s.finish()
    r["zero_force"] = cal.field("act_cal", "zero_force")
    r["zero_ticks"] = cal.field("act_cal", "zero_ticks")
    cal.finish()
    return r


def actuator_records(desc, k: int, a: dict, cfg: dict) -> None:
    """Fill cfg's per-actuator records for actuator k (wire values)."""
    path = f"actuator[{k}]"
    dt_tick = 1.0 / desc.rate_hz
    comp = comp_record(a, path, dt_tick)
    cfg.setdefault("comp", {})[k] = comp
    if comp["kind"] == schema.enum_code("compensator", "ats") or a.get("ats") is not None:
        cfg.setdefault("ats", {})[k] = ats_record(a, path)
    if comp["kind"] == schema.enum_code("compensator", "lti") or a.get("lti") is not None:
        if comp["kind"] != schema.enum_code("compensator", "lti"):
            raise TestFileError(f"{path}.lti: given, but {path}.compensator.kind is not \"lti\"")
        rec, stages = lti_records(a, path, k, dt_tick)
        cfg.setdefault("lti", {})[k] = rec
        cfg.setdefault("lti_stage", []).extend(stages)
        a["lti_stages"] = lti_stage_matrices(stages)
    if a.get("setup") is not None:
        s = Section(dict(a["setup"]), f"{path}.setup", a["_raw"])
        cfg.setdefault("setup_act", {})[k] = s.fields("setup_act")
        s.finish()
    if a.get("iff") is not None:
        r, warn = iff_record(a, path)
        cfg.setdefault("iff", {})[k] = r
        desc.warnings += warn
    if a.get("mr") is not None:
        cfg.setdefault("mr", {})[k] = mr_record(a, path)
    cfg.setdefault("act_io", {})[k] = {"disp_scale": a["disp_scale"], "use_force": 1.0 if a["use_force"] else 0.0}
    if a.get("calibration") is not None:
        cfg.setdefault("act_cal", {})[k] = calibration_record(a, path)
    r, defaulted = safety_record(a, path)
    cfg.setdefault("safety", {})[k] = r
    desc.defaulted_limits += defaulted
