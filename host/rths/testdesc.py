"""Test descriptions: TOML with physical units -> validated configuration records -> blob.

A test is described once, in a TOML file (docs/test-description.md lists every key, as
the configuration schema firmware/schema/records.toml declares it).  This module reads
it, converts every quantity to SI, builds the configuration records and validates them
with the schema's generated validator, which refuses exactly what the firmware's
generated decoder refuses and names the TOML key, e.g.
    actuator[0].ats.window = '2 s': must be in (0, 10] s ... window longer than
    RTHS_MAX_ATS_WINDOW ticks
and nothing is written until the whole file is valid.  `compile_blob` encodes the
records; when the SIL library is built, the blob is also staged through the firmware's
own configuration code (rths_sil_check) so module-level checks agree too.

DOF numbering in the file is 1-based (floor 1 = DOF 1); 0 or "ground" is the ground.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import schema
from .schema import ConfigError
from .tomlread import Section, TestFileError  # noqa: F401  (TestFileError is public here)
from .units import UnitError, si  # noqa: F401  (re-exported for callers of schema 1)

INTEGRATORS = schema.S.ENUMS["integrator"]
COMPENSATORS = schema.S.ENUMS["compensator"]
ELEMENT_TYPES = schema.S.ENUMS["element_type"]


@dataclass
class TestDesc:
    """A validated test description, all SI.  Matrices are column-major n x n arrays.
    `cfg` holds the configuration records (wire values) that compile_blob encodes."""
    name: str
    source: Path | None
    duration: float
    rate_hz: float
    n_sub: int
    n: int
    M: np.ndarray
    K: np.ndarray
    damping: dict
    iota: np.ndarray
    elements: list = field(default_factory=list)
    actuators: list = field(default_factory=list)
    ground: dict | None = None
    loads: list = field(default_factory=list)
    integrator: dict = field(default_factory=dict)
    monitor: list = field(default_factory=list)
    arm_velocity: float = 0.01
    shaping_order: int = 1
    shaping_mode: int = 0
    hold_velocity: float = 0.0
    overrun_budget: int = 0
    sensor_timeout_ticks: int = 64
    emulator: dict | None = None
    raw: dict = field(default_factory=dict)
    cfg: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)       # said by the CLI, never silent
    defaulted_limits: list = field(default_factory=list)  # safety limits left at defaults
    raw_keys: dict = field(default_factory=dict)       # TOML key -> value as written
    fe_channels: list = field(default_factory=list)    # [fe] recorder names (mon0.. channels)

    @property
    def dt(self) -> float:
        return self.n_sub / self.rate_hz


def _dof(sec: Section, k: str, n: int, v) -> int:
    """1-based DOF in the file -> 0-based index, ground -> -1."""
    if isinstance(v, str) and v.lower() == "ground":
        return -1
    if isinstance(v, bool) or not isinstance(v, int) or v < 0 or v > n:
        raise TestFileError(f"{sec.key(k)} = {v!r}: expected 'ground', 0 or a DOF number in 1..{n}")
    return v - 1


def _between(sec: Section, n: int):
    v = sec.raw_value("between", required=True)
    if not isinstance(v, list) or len(v) != 2:
        raise TestFileError(f"{sec.key('between')} = {v!r}: expected [lower, upper], e.g. [\"ground\", 1]")
    i, j = _dof(sec, "between", n, v[0]), _dof(sec, "between", n, v[1])
    if j < 0 or i == j:
        raise TestFileError(f"{sec.key('between')} = {v!r}: the upper DOF must be a DOF different from the lower")
    return i, j


def _unit_of(sec: Section, k: str, unit: str) -> float:
    """Factor of the unit key beside a matrix (e.g. structure.stiffness_unit = "kN/m")."""
    u = sec.raw_value(k, unit)
    if not isinstance(u, str):
        raise TestFileError(f"{sec.key(k)} = {u!r}: expected a unit such as {unit!r}")
    try:
        return si(f"1 {u}", unit)
    except UnitError as e:
        raise TestFileError(f"{sec.key(k)} = {u!r}: {e}") from None


def _matrix(sec: Section, k: str, n: int, unit: str, unit_key: str) -> np.ndarray:
    """Bare numbers in the unit declared beside the matrix (a quantity string per entry
    is accepted too)."""
    v = sec.raw_value(k)
    if not isinstance(v, list) or len(v) != n or any(not isinstance(r, list) or len(r) != n for r in v):
        raise TestFileError(f"{sec.key(k)}: expected a {n} x {n} array of arrays")
    f = _unit_of(sec, unit_key, unit)
    out = np.empty((n, n))
    for a, row in enumerate(v):
        for b, x in enumerate(row):
            where = f"{sec.key(k)}[{a}][{b}]"
            if isinstance(x, bool):
                raise TestFileError(f"{where} = {x!r}: expected a number")
            if isinstance(x, (int, float)):
                out[a, b] = float(x) * f
            else:
                out[a, b] = schema.quantity(x, unit, where)
    if not np.all(np.isfinite(out)):
        raise TestFileError(f"{sec.key(k)}: contains NaN or Inf")
    return out


def _find_data(f: str, base: Path | None, sec: Section, k: str, where: str) -> Path:
    """A data file relative to the test file, else in the shared folder `where`
    ("ground-motions" or "rths-benchmark")."""
    p = Path(f)
    if not p.is_absolute() and base is not None:
        p = (base / p).resolve()
    if not p.exists() and not Path(f).is_absolute():
        d = None
        if where == "rths-benchmark":
            from .benchmark import BenchmarkDataError, data_dir
            try:
                d = data_dir(base)
            except BenchmarkDataError:
                d = None
        else:
            from .groundmotion import find_ground_motion_dir
            d = find_ground_motion_dir()
        if d is not None and (Path(d) / Path(f).name).exists():
            p = Path(d) / Path(f).name
    if not p.exists():
        raise TestFileError(f"{sec.key(k)} = {f!r}: file not found ({p})")
    return p


def _mat_structure(sec: Section, base: Path | None):
    """structure.mat: M, K, C of a reference structure (scipy.io.loadmat), optionally
    partitioned (structure.partition: the specimen's m_e, k_e, c_e subtracted at a DOF)."""
    f = sec.raw_value("mat")
    if not isinstance(f, str):
        raise TestFileError(f"{sec.key('mat')} = {f!r}: expected a file name")
    for k in ("mass", "mass_matrix", "stiffness_matrix", "damping"):
        if sec.has(k):
            raise TestFileError(f"{sec.key(k)}: give either structure.mat or the matrices, not both")
    p = _find_data(f, base, sec, "mat", "rths-benchmark")
    from .benchmark import load_structure
    try:
        M, K, C = load_structure(p)
    except ValueError as e:
        raise TestFileError(f"{sec.key('mat')} = {f!r}: {e}") from None
    n = M.shape[0]
    Mref = M.copy()
    part = sec.sub("partition", None)
    partitioned = part is not None
    if part is not None:
        dof = part.integer("dof")
        if not 1 <= dof <= n:
            raise TestFileError(f"{part.key('dof')} = {dof}: expected a DOF in 1..{n}")
        me = part.q("mass", "kg", 0.0)
        ke = part.q("stiffness", "N/m", 0.0)
        if part.has("damping") and part.has("damping_ratio"):
            raise TestFileError(f"{part.path}: give damping or damping_ratio, not both")
        if part.has("damping_ratio"):
            z = part.q("damping_ratio", "1")
            schema.check_input(z, "structure.partition.damping_ratio", part.key("damping_ratio"))
            ce = 2.0 * z * math.sqrt(ke * me)
        else:
            ce = part.q("damping", "N*s/m", 0.0)
        for name, x in (("mass", me), ("stiffness", ke), ("damping", ce)):
            if x < 0:
                raise TestFileError(f"{part.key(name)}: must be >= 0")
        part.finish()
        d = dof - 1
        M[d, d] -= me
        K[d, d] -= ke
        C[d, d] -= ce
        if M[d, d] <= 0:
            raise TestFileError(f"{part.key('mass')}: the numerical mass at DOF {dof} would be <= 0")
    return n, M, K, C, Mref, partitioned


def _structure(sec: Section, base: Path | None = None):
    mass = sec.raw_value("mass", None)
    mat = None
    if sec.has("mat"):
        n, M, K, Cm, Mref, partitioned = _mat_structure(sec, base)
        mat = (Cm, Mref, partitioned)
    if mat is not None:
        pass
    elif mass is not None:
        if not isinstance(mass, list) or not mass:
            raise TestFileError(f"{sec.key('mass')} = {mass!r}: expected a list of floor masses")
        m = []
        for i, x in enumerate(mass):
            mi = schema.quantity(x, "kg", f"{sec.key('mass')}[{i}]")
            schema.check_input(mi, "structure.mass", f"{sec.key('mass')}[{i}]")
            m.append(mi)
        n = len(m)
        M = np.diag(m)
    elif sec.has("mass_matrix"):
        v = sec.raw_value("mass_matrix")
        n = len(v) if isinstance(v, list) else 0
        M = _matrix(sec, "mass_matrix", n, "kg", "mass_unit")
        if not np.allclose(M, M.T, rtol=1e-12, atol=0) or np.any(np.linalg.eigvalsh((M + M.T) / 2) <= 0):
            raise TestFileError(f"{sec.key('mass_matrix')}: must be symmetric positive definite")
    else:
        raise TestFileError(f"{sec.key('mass')}: missing (give 'mass' = [..] or 'mass_matrix')")
    cap = schema.LIMITS["RTHS_MAX_DOF"]
    if n > cap:
        raise TestFileError(f"{sec.key('mass')}: {n} DOFs, the firmware holds at most {cap} (RTHS_MAX_DOF)")
    if mat is not None:
        pass
    elif sec.has("stiffness_matrix"):
        K = _matrix(sec, "stiffness_matrix", n, "N/m", "stiffness_unit")
        if not np.allclose(K, K.T, rtol=1e-12, atol=0) or np.any(np.diag(K) < 0):
            raise TestFileError(f"{sec.key('stiffness_matrix')}: must be symmetric with diagonal entries >= 0")
    else:
        K = np.zeros((n, n))
    sec.raw_value("mass_unit", None)
    sec.raw_value("stiffness_unit", None)
    iota = np.ones(n)
    if mat is not None and mat[2]:   # partitioned: the whole structure's inertia load -M 1 ag
        iota = np.linalg.solve(M, mat[1] @ np.ones(n))
    if sec.has("influence"):
        v = sec.raw_value("influence")
        if not isinstance(v, list) or len(v) != n:
            raise TestFileError(f"{sec.key('influence')} = {v!r}: expected {n} numbers")
        iota = np.asarray([schema.quantity(x, "1", f"{sec.key('influence')}[{i}]", bare=True)
                           for i, x in enumerate(v)])
    if mat is not None:
        sec.finish()
        return n, M, K, {"kind": "matrix", "C": mat[0]}, iota
    d = sec.sub("damping", {"kind": "none"})
    kind_code = d.field("model", "damping")
    kind = schema.enum_name("damping", kind_code)
    damping = {"kind": kind}
    if kind == "rayleigh":
        damping["zeta"] = d.field("model", "zeta")
        modes = d.raw_value("modes", [1, 2])
        if (not isinstance(modes, list) or len(modes) != 2 or
                any(isinstance(x, bool) or not isinstance(x, int) or not 1 <= x <= n for x in modes)
                or modes[0] == modes[1]):
            raise TestFileError(f"{d.key('modes')} = {modes!r}: expected two different mode numbers in 1..{n}")
        damping["modes"] = [modes[0], modes[1]]  # 1-based, as the firmware expects
    elif kind == "matrix":
        damping["C"] = _matrix(d, "matrix", n, "N*s/m", "unit")
        d.raw_value("unit", None)
    d.finish()
    sec.finish()
    return n, M, K, damping, iota


def _element(sec: Section, n: int):
    code = sec.field("element", "type")
    name = schema.enum_name("element_type", code)
    i, j = _between(sec, n)
    if name == "maxwell":
        alpha = sec.field("element", "alpha", name)
        p = {"k_d": sec.field("element", "k_d", name),
             "c_d": sec.field("element", "c_d", name, unit=f"N*(s/m)**{alpha!r}"),
             "alpha": alpha, "substeps": sec.field("element", "substeps", name)}
    else:
        p = sec.fields("element", name, skip=("type",))
    sec.finish()
    params = [float(p[f["name"]]) for f in schema.RECORDS["element"]["variants"][name]]
    rec = {"type": code, "dof_i": i, "dof_j": j, **p}
    return {"type": name, "code": code, "dof_i": i, "dof_j": j, "params": params}, rec


def _plant(sec: Section):
    """[actuator.plant]: a characterized model x/x_c = num(s)/den(s), SI (rths check)."""
    p = sec.sub("plant", None)
    if p is None:
        return None
    out = {}
    for k in ("num", "den"):
        v = p.raw_value(k, required=True)
        if not isinstance(v, list) or not v:
            raise TestFileError(f"{p.key(k)} = {v!r}: expected a list of coefficients (descending powers of s)")
        out[k] = [schema.quantity(x, "1", f"{p.key(k)}[{i}]", bare=True) for i, x in enumerate(v)]
    if len(out["num"]) > len(out["den"]) or out["den"][0] == 0:
        raise TestFileError(f"{p.path}: num/den must be a proper transfer function (den[0] != 0)")
    p.finish()
    return out


def _actuator(sec: Section, n: int):
    # an FE test (n = 0) places its actuators with [[fe.actuators]] dofs instead
    i, j = _between(sec, n) if n > 0 else (-1, 0)
    # an actuator of the setup driving a rotation: its estimates are per radian
    su = sec.d.get("setup") if isinstance(sec.d.get("setup"), dict) else {}
    rot = False
    if "dof" in su:    # read first: it decides the units of k_est / c_est
        try:
            dof = schema.read_value(su["dof"], schema.field("setup_act", "dof"), f"{sec.key('setup')}.dof")
        except ConfigError as e:
            raise TestFileError(str(e)) from None
        rot = dof == schema.enum_code("setup_dof", "rz")
    a = {"dof_i": i, "dof_j": j,
         "k_est": sec.field("exp_act", "k_est", unit="N*m" if rot else None),
         "c_est": sec.field("exp_act", "c_est", unit="N*m*s" if rot else None),
         "force_scale": sec.field("exp_act", "force_scale"),
         "init_cmd": sec.q("initial_command", "m", "0 m"),
         "disp_scale": sec.field("act_io", "disp_scale"),
         "use_force": sec.boolean("use_force", True),
         "_raw": sec.raw}
    c = sec.sub("compensator", {"kind": "none"})
    a["compensator"] = dict(c.d)
    for part in ("ats", "mr", "iff", "limits", "lti", "setup", "calibration"):
        s = sec.sub(part, None)
        a[part] = s.d if s is not None else None
    a["plant"] = _plant(sec)
    sec.finish()
    return a


def _ground(sec: Section, base: Path | None):
    from .groundmotion import read_at2  # host analysis module

    f = sec.raw_value("file", required=True)
    if not isinstance(f, str):
        raise TestFileError(f"{sec.key('file')} = {f!r}: expected a file name")
    if f.lower().endswith(".mat"):
        # a MATLAB record (e.g. the RTHS benchmark's ElCentroAccelNoScaling.mat)
        p = _find_data(f, base, sec, "file", "rths-benchmark")
        dt, acc = _mat_record(sec, p, f)
    else:
        p = _find_data(f, base, sec, "file", "ground-motions")
        try:
            rec = read_at2(p)
        except Exception as e:
            raise TestFileError(f"{sec.key('file')} = {f!r}: unreadable AT2 record ({e})") from None
        acc = np.asarray(rec.acc, dtype=float)  # m/s^2 (GroundMotion.acc)
        dt = float(rec.dt)
    pga0 = float(np.max(np.abs(acc)))
    if sec.has("pga") and sec.has("scale"):
        raise TestFileError(f"{sec.path}: give either pga or scale, not both")
    if sec.has("pga"):
        target = sec.q("pga", "m/s**2")
        schema.check_input(target, "ground_motion.pga", sec.key("pga"))
        scale = target / pga0
    else:
        scale = sec.q("scale", "1", 1.0)
    direction = sec.q("direction", "1", 1.0)
    schema.check_input(direction, "ground_motion.direction", sec.key("direction"))
    sec.finish()
    return {"file": str(p), "dt": dt, "accel": acc, "scale": scale * direction,
            "pga_record": pga0, "t_peak": float(np.argmax(np.abs(acc))) * dt}


def _mat_record(sec: Section, p: Path, f: str):
    """(dt, acc m/s^2) of a .mat ground motion: ground_motion.variable (default the only
    array), a [time; acceleration] array or a vector with ground_motion.dt, values in
    ground_motion.unit (required)."""
    from scipy.io import loadmat
    try:
        d = loadmat(str(p))
    except Exception as e:  # noqa: BLE001 -- any reader failure is a bad file
        raise TestFileError(f"{sec.key('file')} = {f!r}: not a readable MATLAB file ({e})") from None
    names = [k for k, v in d.items() if not k.startswith("__") and isinstance(v, np.ndarray)]
    var = sec.raw_value("variable", None)
    if var is None:
        if len(names) != 1:
            raise TestFileError(f"{sec.key('variable')}: missing: {p.name} holds {', '.join(names) or 'no array'}")
        var = names[0]
    if var not in names:
        raise TestFileError(f"{sec.key('variable')} = {var!r}: not in {p.name} ({', '.join(names)})")
    u = sec.raw_value("unit", None)
    if not isinstance(u, str):
        raise TestFileError(f"{sec.key('unit')}: missing (required for a .mat record: the unit of its "
                            f"acceleration values, e.g. \"m/s**2\" or \"g0\")")
    try:
        fac = si(f"1 {u}", "m/s**2")
    except UnitError as e:
        raise TestFileError(f"{sec.key('unit')} = {u!r}: {e}") from None
    a = np.asarray(d[var], dtype=float)
    if a.ndim == 2 and 2 in a.shape and min(a.shape) == 2:
        a = a if a.shape[0] == 2 else a.T
        tt, acc = a[0], a[1]
        dts = np.diff(tt)
        dt = float(np.mean(dts))
        if dt <= 0 or np.max(np.abs(dts - dt)) > 1e-9 * max(1.0, dt) + 1e-12:
            raise TestFileError(f"{sec.key('file')} = {f!r}: {var} has a non-uniform time axis")
        if sec.has("dt"):
            raise TestFileError(f"{sec.key('dt')}: {var} carries its own time axis")
    elif a.ndim <= 2 and min(a.shape or (1,)) == 1:
        acc = a.ravel()
        dt = sec.q("dt", "s")
        schema.check_input(dt, "ground_motion.dt", sec.key("dt"))
    else:
        raise TestFileError(f"{sec.key('variable')} = {var!r}: a {a.shape} array, expected [time; acceleration] "
                            "or a vector")
    acc = acc * fac
    if not np.all(np.isfinite(acc)):
        raise TestFileError(f"{sec.key('file')} = {f!r}: NaN or Inf in {var}")
    return dt, acc


def _load(sec: Section, n: int):
    code = sec.field("load", "kind")
    kind = schema.enum_name("load_kind", code)
    dof = _dof(sec, "dof", n, sec.raw_value("dof", n))
    if dof < 0:
        raise TestFileError(f"{sec.key('dof')}: a load acts on a DOF, not the ground")
    L = {"type": kind, "dof": dof, "amplitude": sec.field("load", "amplitude"),
         "t0": sec.field("load", "t0")}
    rec = {"kind": code, "dof": dof, "amplitude": L["amplitude"], "t0": L["t0"]}
    if kind == "ramp":  # seed 003 eq. 26: p0 t / t_ramp for t <= t_ramp, then 0
        L["t_ramp"] = rec["t_ramp"] = sec.field("load", "t_ramp", kind)
    elif kind == "sine_train":  # seed 003: n_waves regular sine waves of period T, then 0
        L["period"] = rec["period"] = sec.field("load", "period", kind)
        L["cycles"] = rec["cycles"] = sec.field("load", "cycles", kind)
    else:
        L["dt"] = rec["dt"] = sec.field("load", "dt", kind)
        vals = sec.field("load", "values", kind)
        L["values"] = np.asarray(vals)
        rec["count"], rec["values"] = len(vals), list(vals)
    sec.finish()
    return L, rec


def _integrator(sec: Section):
    r = sec.fields("integrator")
    sec.finish()
    kind = schema.enum_name("integrator", r["kind"])
    return {"kind": kind, "code": r["kind"], "rho_inf": r["rho_inf"], "gamma": r["gamma"],
            "beta": r["beta"]}, r


def _check_version(t: Section) -> None:
    v = t.raw_value("schema", schema.SCHEMA_VERSION)
    if isinstance(v, bool) or not isinstance(v, int):
        raise TestFileError(f"test.schema = {v!r}: expected an integer (the schema version)")
    if v < schema.SCHEMA_VERSION:
        raise TestFileError(f"test.schema = {v}: this file is written for schema {v}; this rths "
                            f"reads schema {schema.SCHEMA_VERSION}. Convert it with `rths migrate FILE`")
    if v > schema.SCHEMA_VERSION:
        raise TestFileError(f"test.schema = {v}: newer than this rths (schema {schema.SCHEMA_VERSION}); "
                            "update rths")


def parse(data: dict, source: Path | None = None) -> TestDesc:
    raw_keys: dict = {}
    top = Section(data, "", raw_keys)
    base = source.parent if source else None
    t = top.sub("test", {})
    _check_version(t)
    name = t.string("name", source.stem if source else "test")
    duration = t.q("duration", "s")
    t.finish()
    r = top.sub("rates", {})
    rate = r.field("run", "rate_hz")
    n_sub = r.field("run", "n_sub")
    r.finish()
    fe = top.has("fe")  # an FE frame instead of [structure] (host/rths/fe_desc.py, docs/fe.md)
    if fe:
        for k in ("structure", "element", "load", "ground_motion", "monitor"):
            if top.has(k):
                raise TestFileError(f"{k}: not with [fe] (the FE model has its own elements, "
                                    "excitation, patterns and recorders)")
        n, M, K, damping, iota = 0, np.zeros((0, 0)), np.zeros((0, 0)), {"kind": "none"}, np.zeros(0)
    else:
        n, M, K, damping, iota = _structure(top.sub("structure"), base)
    cfg: dict = {}
    elements = []
    for s in top.subs("element"):
        e, rec = _element(s, n)
        elements.append(e)
        cfg.setdefault("element", []).append(rec)
    actuators = [_actuator(s, n) for s in top.subs("actuator")]
    if not actuators:
        raise TestFileError("actuator: at least one [[actuator]] is required")
    ground = _ground(top.sub("ground_motion"), base) if top.has("ground_motion") else None
    loads = []
    for s in top.subs("load"):
        L, rec = _load(s, n)
        loads.append(L)
        cfg.setdefault("load", []).append(rec)
    integ, integ_rec = _integrator(top.sub("integrator", {}))
    fe_names = []
    if fe:
        from .fe_desc import fe_records
        fe_cfg, fe_names = fe_records(top.sub("fe"), actuators, base)
        cfg.update(fe_cfg)
    mon = top.sub("monitor", {})
    dofs = mon.raw_value("dofs", list(range(1, min(n, schema.LIMITS["RTHS_MAX_MONITOR"]) + 1)))
    if not isinstance(dofs, list) or len(dofs) > schema.LIMITS["RTHS_MAX_MONITOR"]:
        raise TestFileError(f"monitor.dofs = {dofs!r}: expected up to "
                            f"{schema.LIMITS['RTHS_MAX_MONITOR']} DOF numbers")
    monitor = []
    for x in dofs:
        d = _dof(mon, "dofs", n, x)
        if d < 0:
            raise TestFileError(f"monitor.dofs = {dofs!r}: DOF numbers start at 1 (0 is the ground)")
        monitor.append(d)
    mon.finish()
    arm = top.sub("arm", {})
    arm_v = arm.field("run", "arm_velocity")
    arm.finish()
    sh = top.sub("shaping", {})
    shaping = sh.fields("shaping")
    sh.finish()
    sf = top.sub("safety", {})
    sg = sf.fields("safety_global", skip=("v_hold",))
    hold_v = sf.q("hold_velocity", "m/s", None)
    ind = sf.sub("indicator", None)
    ind_rec = None
    if ind is not None:
        ind_rec = ind.fields("safe_ind", skip=("e_min",))
        em = ind.raw_value("energy_min", "auto")
        ind_rec["e_min"] = None if em == "auto" else ind.field("safe_ind", "e_min")
        cexp = ind.raw_value("specimen_damping", [])
        if not isinstance(cexp, list) or len(cexp) > len(actuators):
            raise TestFileError(f"{ind.key('specimen_damping')} = {cexp!r}: expected up to one damping per actuator")
        ind_rec["c_exp"] = [schema.quantity(x, "N*s/m", f"{ind.key('specimen_damping')}[{i}]")
                            for i, x in enumerate(cexp)] + [0.0] * (len(actuators) - len(cexp))
        ind.finish()
    sf.finish()
    su = top.sub("setup", None)
    setup_rec = None
    if su is not None or any(a.get("setup") is not None for a in actuators):
        su = su or Section({}, "setup", raw_keys)
        setup_rec = su.fields("setup")
        su.finish()
    emu = top.raw_value("emulator", None)
    top.finish()
    desc = TestDesc(name=name, source=source, duration=duration, rate_hz=rate, n_sub=n_sub,
                    n=n, M=M, K=K, damping=damping, iota=iota, elements=elements,
                    actuators=actuators, ground=ground, loads=loads, integrator=integ,
                    monitor=monitor, arm_velocity=arm_v, shaping_order=int(shaping["order"]),
                    shaping_mode=int(shaping["mode"]), hold_velocity=hold_v or 0.0,
                    overrun_budget=int(sg["overrun_budget"]),
                    sensor_timeout_ticks=int(sg["stale_ticks"]), emulator=emu, raw=data,
                    raw_keys=raw_keys)

    # ---- the configuration records ----
    cfg["run"] = {"rate_hz": rate, "n_sub": n_sub, "duration_s": duration, "arm_velocity": arm_v,
                  "n_act": len(actuators), "init_cmd": [a["init_cmd"] for a in actuators]}
    if not fe:
        cfg["monitor"] = {"count": len(monitor), "dof": monitor}
        modes = damping.get("modes", [1, 2])
        cfg["model"] = {"n": n, "damping": schema.enum_code("damping", damping["kind"]),
                        "zeta": damping.get("zeta", 0.0), "mode_a": modes[0], "mode_b": modes[1]}
        cfg["mass"] = {"values": M.ravel(order="F").tolist()}
        if np.any(K != 0):
            cfg["k_lin"] = {"values": K.ravel(order="F").tolist()}
        if damping["kind"] == "matrix":
            cfg["c_given"] = {"values": damping["C"].ravel(order="F").tolist()}
        cfg["iota"] = {"values": iota.tolist()}
    if ground is not None:
        cfg["ground"] = {"dt": ground["dt"], "scale": ground["scale"], "count": len(ground["accel"]),
                         "accel": ground["accel"].tolist()}
    for k, a in enumerate(actuators):
        if fe:
            break  # fe_act (fe_desc.py)
        cfg.setdefault("exp_act", {})[k] = {"dof_i": a["dof_i"], "dof_j": a["dof_j"],
                                            "k_est": a["k_est"], "c_est": a["c_est"],
                                            "force_scale": a["force_scale"]}
    cfg["integrator"] = integ_rec
    cfg["shaping"] = shaping
    cfg["safety_global"] = {"v_hold": hold_v or arm_v, **sg}
    if setup_rec is not None:
        cfg["setup"] = setup_rec
    from .controllers import actuator_records
    for k, a in enumerate(actuators):
        actuator_records(desc, k, a, cfg)
    from .emulator_desc import emulator_records
    emulator_records(desc, cfg)
    if ind_rec is not None:
        if ind_rec["e_min"] is None:
            ind_rec["e_min"] = _indicator_noise_floor(ind_rec, rate, cfg)
        cfg["safe_ind"] = ind_rec
    desc.cfg = cfg
    desc.fe_channels = fe_names  # FE recorders: mon0.. (first RTHS_MAX_MONITOR)
    _check(desc)
    return desc


def _indicator_noise_floor(ind: dict, rate: float, cfg: dict) -> float:
    """safety.indicator.energy_min = "auto": ten standard deviations of the injected energy
    that white sensor noise alone produces over the window, sqrt(W) sigma_x sigma_f per
    actuator (force noise x displacement-noise increments, the trapezoid of
    rths_safe_ind_update), from the emulated sensors; at least 0.01 J."""
    w = math.floor(ind["window"] * rate + 0.5)
    s = 0.0
    for k, sens in (cfg.get("emu_sensor") or {}).items():
        use = (cfg.get("act_io") or {}).get(k, {}).get("use_force", 1.0)
        if use:
            s += float(sens["disp_noise"]) * float(sens["force_noise"])
    return max(0.01, 10.0 * math.sqrt(w) * s)


def _check(desc: TestDesc) -> None:
    """Everything the firmware would refuse, before anything is written."""
    try:
        schema.validate(desc.cfg, raw=desc.raw_keys)
    except ConfigError as e:
        raise TestFileError(str(e)) from None
    pool = (len(desc.ground["accel"]) if desc.ground else 0) + sum(
        len(L.get("values", ())) for L in desc.loads)
    cap = schema.LIMITS["RTHS_MAX_LOAD_SAMPLES"]
    if pool > cap:
        raise TestFileError(f"ground_motion.file + load[].values: {pool} samples, the firmware "
                            f"holds at most {cap} (RTHS_MAX_LOAD_SAMPLES)")
    if desc.ground is not None and desc.ground["t_peak"] > desc.duration:
        desc.warnings.append(f"test.duration = {desc.duration:g} s ends before the record's peak "
                             f"at {desc.ground['t_peak']:g} s ({Path(desc.ground['file']).name})")


def load(path) -> TestDesc:
    p = Path(path)
    if not p.exists():
        raise TestFileError(f"{p}: file not found")
    try:
        data = tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as e:
        raise TestFileError(f"{p}: not valid TOML ({e})") from None
    except (OSError, UnicodeDecodeError) as e:
        raise TestFileError(f"{p}: cannot read ({e})") from None
    return parse(data, p.resolve())


def compile_blob(desc: TestDesc, check_firmware: bool = True) -> bytes:
    """Encode the validated records; with the SIL library built, also stage the blob
    through the firmware's configuration code, so nothing the firmware refuses gets out."""
    blob = schema.encode(desc.cfg)
    if check_firmware:
        from .sil import firmware_check
        why = firmware_check(blob)
        if why:
            raise TestFileError(why)
    return blob
