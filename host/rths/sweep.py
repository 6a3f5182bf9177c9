"""Parameter sweeps of SIL runs on Dask (`rths sweep SWEEP.toml`).

A sweep file names a base test description and axes whose values override keys of it;
every combination (grid) or every random draw (random) is one *case*, run as a lockstep
SIL test through the C API (rths.sil.run_blob) in Dask worker processes.  The key
figures of each case go into one Parquet table, written as cases finish.

Sweep file (TOML; paths relative to the sweep file; "gm:NAME" = the shared ground-motion
folder, rths.groundmotion.find_ground_motion_dir):

    [sweep]
    name = "delay-vs-period"          # default: file stem
    base = "sweep_base_sdof.toml"     # the test description every case starts from
    mode = "grid"                     # grid (cartesian product, first axis outermost) | random
    n = 100                           # random: number of cases
    seed = 1                          # random: generator seed
    out = "delay.results"             # default: <sweep stem>.results beside the sweep file

    [set]                             # constant overrides applied to every case
    "test.duration" = "3 s"

    [[axis]]                          # generic: any dotted key path(s) of the test TOML
    name = "rho"                      # column name (default: the kind, or the last key)
    key = "integrator.rho_inf"        # or keys = [...] (all set to the same value)
    values = [1.0, 0.9, 0.8]          # grid values (strings with units, numbers, tables)
    # random mode: values = [...] is a uniform choice; or one of
    # uniform = [lo, hi], loguniform = [lo, hi], normal = [mean, sd] (units allowed)
    # grid: linspace = [lo, hi, n] is a shorthand for n equally spaced values

    [[axis]]
    kind = "delay"                    # emulator.actuator[A-1].delay  (actuator = A, default 1)
    values = ["0 ms", "5 ms", "10 ms"]

Axis kinds (shorthands for key paths; actuator = 1-based, default 1):
    ground_motion   files = [...] or folder = "..." (+ pattern = "*.AT2"): ground_motion.file
    pga             ground_motion.pga (removes ground_motion.scale); "0.3 g" = gravity units
    scale           ground_motion.scale (removes ground_motion.pga)
    delay           emulator.actuator[A-1].delay (s)
    amplitude_error emulator.actuator[A-1].gain = 1 + e (e dimensionless, "5 %" allowed)
    est_m           factor on every structure.mass entry
    est_c           factor on structure.damping.zeta or .matrix, and every actuator c_est
    est_k           factor on every actuator k_est
    period          natural period T of an SDOF: k = 4 pi^2 m / T^2 into
                    emulator.actuator[A-1].specimen.k and actuator[A-1].k_est; with
                    zeta = Z also structure.damping.matrix = [[2 Z sqrt(k m)]]
    integrator      integrator.kind;  rho_inf: integrator.rho_inf
    compensator     actuator[A-1].compensator: a kind string or a whole table
                    ({kind = "ff", delay = "4 ms"})

The base's ground_motion.file may be "gm:NAME"; a relative one that does not exist is
looked up by name in the shared folder (so the examples run from any checkout).

Overrides are dotted key paths into the parsed TOML dict ("emulator.actuator[0].delay"),
applied before rths.testdesc.parse; a missing key is created, an index out of range or a
path through a non-table is an error naming the path.  Every case is validated (parsed and
compiled) before anything runs, so a bad value stops the sweep with the case and key named
(sweeps of more than VALIDATE_ALL cases: the first ones and one case per axis value).

Case id: the first 16 hex digits of the SHA-256 of the case's override list (canonical
JSON) - stable across runs, machines and axis order of the file's other cases.

Results folder (out):
    sweep.json          the sweep: base file + SHA-256, the cases (id, params, overrides)
    parts/*.parquet     one part file per batch of finished cases (atomic rename): the table
    results.parquet     the whole table, written (atomically) when the sweep completes
    rms_vs_delay.png    RMS error vs delay per natural period (when both vary)
    drift_cdf.png       CDF of peak inter-story drift per hazard level (pga or scale axis)

Columns: case_id, case_index, one per axis (numbers in SI: s, m/s^2, 1; strings as given),
then the key figures (FIGURES below).  Resume: rerunning the sweep skips every case id
found in parts/ (rows whose final_state is ERROR, a Python exception, are retried).
"""
from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
import re
import sys
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

RUNNING = 3  # rths_run_state RUNNING (telemetry 'state')
N_MON = 6  # monitored DOF channels mon0..mon5

AXIS_KINDS = {"generic", "ground_motion", "pga", "scale", "delay", "amplitude_error",
              "est_m", "est_c", "est_k", "period", "integrator", "rho_inf", "compensator"}
STRING_KINDS = {"ground_motion", "integrator", "compensator"}

# key figures per case: name -> (arrow type, description)
FIGURES = {
    "final_state": ("string", "DONE | HOLD | ABORTED (SIL end state) | REJECTED | ERROR"),
    "stable": ("bool", "final_state == DONE, no safety trip, finite response"),
    "fault": ("int64", "first safety trip reason (rths_safe_reason, 0 = none)"),
    "fault_t": ("float64", "time of the first trip, s (NaN: none)"),
    "max_drift": ("float64", "largest peak inter-story drift of the monitored DOFs, m"),
    **{f"peak_drift_{i + 1}": ("float64", f"peak |u_{i + 1} - u_{i}| of monitored DOF {i + 1}, m "
                                          "(u_0 = 0: monitored DOFs are floors from the ground up)")
       for i in range(N_MON)},
    **{f"peak_u_{i + 1}": ("float64", f"peak |u| of monitored DOF {i + 1}, m") for i in range(N_MON)},
    "npe": ("float64", "normalized peak error desired x_d vs act0.disp, % (seed 001 eq. 14)"),
    "rms": ("float64", "normalized RMS error desired x_d vs act0.disp, % (seed 001 eq. 15)"),
    "xd_source": ("string", "x_d of npe/rms/J: mon (integrator displacement, before compensation) "
                            "| target (act0.target)"),
    "J1": ("float64", "benchmark J1 tracking delay, ms (ALGORITHMS.md 9.1)"),
    "J2": ("float64", "benchmark J2 normalized RMS tracking error, %"),
    "J3": ("float64", "benchmark J3 normalized peak tracking error, %"),
    "n_running": ("int64", "ticks in RUNNING"),
    "sil_s": ("float64", "wall time of the SIL run, s"),
    "case_s": ("float64", "wall time of the whole case (parse, compile, run, figures), s"),
    "worker": ("string", "host:pid of the worker process"),
    "error": ("string", "error message (REJECTED / ERROR), else empty"),
}


class SweepError(ValueError):
    """An invalid sweep file or case: the message names the file, axis and key."""


# ---- dotted key paths -----------------------------------------------------------------
_TOKEN = re.compile(r"([A-Za-z_][A-Za-z0-9_\-]*)((?:\[\d+\])*)")


def parse_path(path: str):
    """"emulator.actuator[0].delay" -> ['emulator', 'actuator', 0, 'delay']."""
    if not isinstance(path, str) or not path:
        raise SweepError(f"key path {path!r}: expected a dotted path like 'integrator.rho_inf'")
    out = []
    for part in path.split("."):
        m = _TOKEN.fullmatch(part)
        if not m:
            raise SweepError(f"key path {path!r}: cannot read {part!r} (expected name or name[i])")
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
                raise SweepError(f"override {path}: {where} is not an array of tables")
            elif t >= len(cur):
                raise SweepError(f"override {path}: {where} has {len(cur)} entr"
                                 f"{'y' if len(cur) == 1 else 'ies'}, no index {t}")
            else:
                cur = cur[t]
        else:
            if not isinstance(cur, dict):
                raise SweepError(f"override {path}: {where} is not a table")
            if t not in cur:
                if not create or isinstance(nxt, int):
                    raise SweepError(f"override {path}: {_fmt(done + [t])} does not exist")
                cur[t] = {}
            cur = cur[t]
        done.append(t)
    last = toks[-1]
    if isinstance(last, int):
        if not isinstance(cur, list) or last >= len(cur):
            raise SweepError(f"override {path}: {_fmt(done) or '<top>'} has no index {last}")
    elif not isinstance(cur, dict):
        raise SweepError(f"override {path}: {_fmt(done) or '<top>'} is not a table")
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
            raise SweepError(f"key {path}: does not exist")
        return cur[last]
    except SweepError:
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
            except SweepError:
                continue
            if isinstance(cur, dict):
                cur.pop(last, None)
        elif kind == "scale":
            cur, last = _walk(d, path, create=False)
            if isinstance(last, str) and last not in cur:
                raise SweepError(f"override {path}: does not exist (nothing to scale)")
            f, unit = float(op[2]), op[3]

            def sc(v, where):
                if isinstance(v, list):
                    return [sc(x, f"{where}[{i}]") for i, x in enumerate(v)]
                try:
                    x = si(v, unit) * f
                    # schema 2: a quantity carries its unit (bare numbers only where dimensionless)
                    return x if unit in ("1", "") else f"{x!r} {unit}"
                except UnitError as e:
                    raise SweepError(f"override {where} = {v!r}: cannot scale ({e})") from None
            cur[last] = sc(cur[last], path)
        else:
            raise SweepError(f"override {op!r}: unknown operation {kind!r}")
    return d


def case_id(ops) -> str:
    """Stable id of a case: SHA-256 of the canonical JSON of its override list."""
    s = json.dumps(ops, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(s.encode()).hexdigest()[:16]


# ---- sweep file ------------------------------------------------------------------------
@dataclass
class Axis:
    name: str
    kind: str
    values: list                    # grid values or random choices (raw, as written)
    dist: tuple | None = None       # random: ("uniform"|"loguniform"|"normal", lo, hi) in SI
    spec: dict = field(default_factory=dict)


@dataclass
class Case:
    index: int
    id: str
    params: dict                    # column -> value (SI number, string)
    ops: list                       # override ops (constant [set] first)


@dataclass
class Sweep:
    path: Path | None
    name: str
    base_path: Path
    base_data: dict
    base_sha: str
    mode: str
    axes: list
    cases: list
    out: Path
    raw: dict = field(default_factory=dict)

    @property
    def param_names(self):
        return [a.name for a in self.axes]


def _gm_path(v, base: Path, where: str) -> str:
    from .groundmotion import find_ground_motion_dir
    if not isinstance(v, str):
        raise SweepError(f"{where} = {v!r}: expected a file name")
    if v.startswith("gm:"):
        d = find_ground_motion_dir()
        if d is None:
            raise SweepError(f"{where} = {v!r}: no shared ground-motion folder (set RTHS_GM_DIR)")
        p = d / v[3:]
    else:
        p = Path(v) if Path(v).is_absolute() else base / v
    p = p.resolve()
    if not p.exists():
        raise SweepError(f"{where} = {v!r}: file not found ({p})")
    return str(p)


def _si(v, kind: str):
    """Column value of an axis value: a number in SI where it is a quantity, else a string."""
    from .units import UnitError, si, _parse
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, (int, float)):
        return float(v)
    if isinstance(v, dict):
        return ",".join(f"{k}={v[k]}" for k in sorted(v))
    if isinstance(v, str) and kind not in STRING_KINDS and re.match(r"\s*[-+.0-9]", v):
        try:
            if kind == "pga":
                return si(v, "m/s^2", accel=True)
            q = _parse(v).to_base_units()
            return float(q.magnitude)
        except (UnitError, Exception):
            return v
    return str(v)


def _num(v, kind: str, where: str) -> float:
    x = _si(v, kind)
    if not isinstance(x, float) or not math.isfinite(x):
        raise SweepError(f"{where} = {v!r}: expected a number or quantity")
    return x


def _axis(spec, i: int, mode: str, sweep_dir: Path, base_data: dict) -> Axis:
    where = f"axis[{i}]"
    if not isinstance(spec, dict):
        raise SweepError(f"{where}: expected a table ([[axis]])")
    known = {"name", "kind", "key", "keys", "values", "linspace", "uniform", "loguniform",
             "normal", "actuator", "files", "folder", "pattern", "zeta"}
    unknown = sorted(set(spec) - known)
    if unknown:
        raise SweepError(f"{where}: unknown key(s) {', '.join(unknown)}")
    kind = spec.get("kind", "generic")
    if kind not in AXIS_KINDS:
        raise SweepError(f"{where}.kind = {kind!r}: expected one of {', '.join(sorted(AXIS_KINDS))}")
    if kind == "generic":
        keys = spec.get("keys", [spec["key"]] if "key" in spec else None)
        if not keys or not isinstance(keys, list):
            raise SweepError(f"{where}: give key = \"a.b[0].c\" (or keys = [...]) or a kind")
        for k in keys:
            parse_path(k)
        spec = dict(spec, keys=keys)
        default_name = parse_path(keys[0])[-1]
    else:
        if ("key" in spec or "keys" in spec) and kind != "period":
            raise SweepError(f"{where}: kind = {kind!r} sets its own keys; drop 'key'")
        if "key" in spec:                     # period: the stiffness keys to set
            spec = dict(spec, keys=[spec["key"]])
        default_name = kind
    name = spec.get("name", default_name)
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name) or name in FIGURES \
            or name in ("case_id", "case_index"):
        raise SweepError(f"{where}.name = {name!r}: expected an identifier that is not a result column")
    act = spec.get("actuator", 1)
    if isinstance(act, bool) or not isinstance(act, int) or act < 1:
        raise SweepError(f"{where}.actuator = {act!r}: expected a 1-based actuator number")
    values, dist = None, None
    if kind == "ground_motion":
        if "files" in spec:
            fs = spec["files"]
            if not isinstance(fs, list) or not fs:
                raise SweepError(f"{where}.files: expected a non-empty list of files")
            values = [_gm_path(f, sweep_dir, f"{where}.files[{j}]") for j, f in enumerate(fs)]
        elif "folder" in spec:
            folder = spec["folder"]
            if isinstance(folder, str) and (folder == "gm:" or folder.startswith("gm:")):
                from .groundmotion import find_ground_motion_dir
                d = find_ground_motion_dir()
                if d is None:
                    raise SweepError(f"{where}.folder = {folder!r}: no shared ground-motion folder (set RTHS_GM_DIR)")
                d = d / folder[3:]
            else:
                d = sweep_dir / str(folder)
            if not d.is_dir():
                raise SweepError(f"{where}.folder = {folder!r}: not a folder ({d})")
            values = sorted(str(p.resolve()) for p in d.glob(spec.get("pattern", "*.AT2")))
            if not values:
                raise SweepError(f"{where}.folder = {folder!r}: no file matches {spec.get('pattern', '*.AT2')!r}")
        else:
            raise SweepError(f"{where}: kind = 'ground_motion' needs files = [...] or folder = \"...\"")
    else:
        given = [k for k in ("values", "linspace", "uniform", "loguniform", "normal") if k in spec]
        if len(given) != 1:
            raise SweepError(f"{where} ({name}): give exactly one of values, linspace, uniform, "
                             f"loguniform, normal (got {', '.join(given) or 'none'})")
        g = given[0]
        v = spec[g]
        if g == "values":
            if not isinstance(v, list) or not v:
                raise SweepError(f"{where}.values: expected a non-empty list")
            values = list(v)
        elif g == "linspace":
            if mode != "grid":
                raise SweepError(f"{where}.linspace: only in grid mode (random: use uniform)")
            if not isinstance(v, list) or len(v) != 3 or isinstance(v[2], bool) or not isinstance(v[2], int) or v[2] < 1:
                raise SweepError(f"{where}.linspace = {v!r}: expected [lo, hi, n] with n >= 1")
            lo, hi = _num(v[0], kind, f"{where}.linspace[0]"), _num(v[1], kind, f"{where}.linspace[1]")
            values = [float(x) for x in np.linspace(lo, hi, v[2])]
        else:
            if mode != "random":
                raise SweepError(f"{where}.{g}: distributions need mode = \"random\" (grid: values or linspace)")
            if not isinstance(v, list) or len(v) != 2:
                raise SweepError(f"{where}.{g} = {v!r}: expected [{'mean, sd' if g == 'normal' else 'lo, hi'}]")
            a, b = _num(v[0], kind, f"{where}.{g}[0]"), _num(v[1], kind, f"{where}.{g}[1]")
            if g == "normal" and b < 0 or g != "normal" and not a < b or g == "loguniform" and a <= 0:
                raise SweepError(f"{where}.{g} = {v!r}: expected "
                                 f"{'sd >= 0' if g == 'normal' else ('0 < lo < hi' if g == 'loguniform' else 'lo < hi')}")
            dist = (g, a, b)
    if kind in ("est_m", "est_c", "est_k", "period", "amplitude_error", "rho_inf", "delay",
                "pga", "scale") and values is not None:
        for j, x in enumerate(values):
            _num(x, kind, f"{where}.values[{j}]")
    if kind == "period" and "zeta" in spec:
        _num(spec["zeta"], "generic", f"{where}.zeta")
    return Axis(name=name, kind=kind, values=values, dist=dist, spec=dict(spec, actuator=act))


def _axis_ops(ax: Axis, v, base: dict):
    """Override ops of one axis value."""
    a = ax.spec["actuator"] - 1
    k = ax.kind
    if k == "generic":
        return [["set", key, v] for key in ax.spec["keys"]]
    if k == "ground_motion":
        return [["set", "ground_motion.file", v]]
    if k == "pga":
        return [["del", "ground_motion.scale"], ["set", "ground_motion.pga", v]]
    if k == "scale":
        return [["del", "ground_motion.pga"], ["set", "ground_motion.scale", v]]
    if k == "delay":
        return [["set", f"emulator.actuator[{a}].delay", v]]
    if k == "amplitude_error":
        return [["set", f"emulator.actuator[{a}].gain", 1.0 + _num(v, k, ax.name)]]
    if k == "integrator":
        return [["set", "integrator.kind", v]]
    if k == "rho_inf":
        return [["set", "integrator.rho_inf", v]]
    if k == "compensator":
        return [["set", f"actuator[{a}].compensator", v if isinstance(v, dict) else {"kind": v}]]
    f = _num(v, k, ax.name)
    if k == "est_m":
        return [["scale", "structure.mass", f, "kg"]]
    if k == "est_k":
        acts = base.get("actuator", [])
        acts = [acts] if isinstance(acts, dict) else acts
        return [["scale", f"actuator[{i}].k_est", f, "N/m"] for i, t in enumerate(acts) if "k_est" in t]
    if k == "est_c":
        ops = []
        damp = get_path(base, "structure.damping", {})
        if "zeta" in damp:
            ops.append(["scale", "structure.damping.zeta", f, "1"])
        if "matrix" in damp:
            n = len(damp["matrix"])
            ops += [["scale", f"structure.damping.matrix[{r}]", f, "N*s/m"] for r in range(n)]
        acts = base.get("actuator", [])
        acts = [acts] if isinstance(acts, dict) else acts
        ops += [["scale", f"actuator[{i}].c_est", f, "N*s/m"] for i, t in enumerate(acts) if "c_est" in t]
        return ops
    if k == "period":
        from .units import si
        masses = get_path(base, "structure.mass", None)
        if not isinstance(masses, list):
            raise SweepError(f"axis {ax.name}: kind = 'period' needs structure.mass = [...] in the base test")
        m = sum(si(x, "kg") for x in masses)
        kk = 4.0 * math.pi ** 2 * m / f ** 2
        keys = ax.spec.get("keys", [f"emulator.actuator[{a}].specimen.k", f"actuator[{a}].k_est"])
        ops = [["set", key, f"{kk!r} N/m"] for key in keys]
        if "zeta" in ax.spec:
            z = _num(ax.spec["zeta"], "generic", f"{ax.name}.zeta")
            ops.append(["set", "structure.damping", {"kind": "matrix",
                                                     "matrix": [[2.0 * z * math.sqrt(kk * m)]]}])
        return ops
    raise SweepError(f"axis {ax.name}: kind {k!r} not handled")  # pragma: no cover


def _set_ops(tbl, sweep_dir: Path):
    ops = []
    if not isinstance(tbl, dict):
        raise SweepError("[set]: expected a table of \"dotted.key\" = value")
    for k, v in tbl.items():
        parse_path(k)
        if k == "ground_motion.file":
            v = _gm_path(v, sweep_dir, f"set.{k}")
        ops.append(["set", k, v])
    return ops


def load_sweep(path, out=None, validate: bool = True) -> Sweep:
    """Read and validate a sweep file; every case is parsed and compiled (validate=True)."""
    p = Path(path)
    if not p.exists():
        raise SweepError(f"{p}: file not found")
    try:
        raw = tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as e:
        raise SweepError(f"{p}: not valid TOML ({e})") from None
    return sweep_from_dict(raw, p.resolve(), out=out, validate=validate)


def sweep_from_dict(raw: dict, path: Path, out=None, validate: bool = True) -> Sweep:
    d = path.parent
    unknown = sorted(set(raw) - {"sweep", "set", "axis"})
    if unknown:
        raise SweepError(f"{path.name}: unknown table(s) {', '.join(unknown)} (expected [sweep], [set], [[axis]])")
    s = raw.get("sweep")
    if not isinstance(s, dict):
        raise SweepError(f"{path.name}: missing [sweep] table (with base = \"test.toml\")")
    unknown = sorted(set(s) - {"name", "base", "mode", "n", "seed", "out"})
    if unknown:
        raise SweepError(f"sweep: unknown key(s) {', '.join(unknown)}")
    if "base" not in s:
        raise SweepError("sweep.base: missing (the base test description, relative to the sweep file)")
    base_path = (d / str(s["base"])).resolve()
    if not base_path.exists():
        raise SweepError(f"sweep.base = {s['base']!r}: file not found ({base_path})")
    try:
        base_text = base_path.read_bytes()
        base_data = tomllib.loads(base_text.decode())
    except tomllib.TOMLDecodeError as e:
        raise SweepError(f"sweep.base = {s['base']!r}: not valid TOML ({e})") from None
    _fix_base_gm(base_data, base_path)
    mode = s.get("mode", "grid")
    if mode not in ("grid", "random"):
        raise SweepError(f"sweep.mode = {mode!r}: expected grid or random")
    n = s.get("n")
    if mode == "random" and (isinstance(n, bool) or not isinstance(n, int) or n < 1):
        raise SweepError(f"sweep.n = {n!r}: random mode needs the number of cases n >= 1")
    seed = s.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SweepError(f"sweep.seed = {seed!r}: expected an integer >= 0")
    axes_raw = raw.get("axis", [])
    if isinstance(axes_raw, dict):
        axes_raw = [axes_raw]
    if not isinstance(axes_raw, list) or not axes_raw:
        raise SweepError(f"{path.name}: no [[axis]] given")
    axes = [_axis(a, i, mode, d, base_data) for i, a in enumerate(axes_raw)]
    names = [a.name for a in axes]
    dup = sorted({x for x in names if names.count(x) > 1})
    if dup:
        raise SweepError(f"axis names repeat: {', '.join(dup)} (give each axis a distinct name)")
    const = _set_ops(raw.get("set", {}), d)

    if mode == "grid":
        combos = list(itertools.product(*[a.values for a in axes]))
    else:
        rng = np.random.default_rng(seed)
        cols = []
        for a in axes:
            if a.dist is None:
                idx = rng.integers(0, len(a.values), n)
                cols.append([a.values[j] for j in idx])
            else:
                g, lo, hi = a.dist
                x = (rng.uniform(lo, hi, n) if g == "uniform" else
                     np.exp(rng.uniform(math.log(lo), math.log(hi), n)) if g == "loguniform" else
                     rng.normal(lo, hi, n))
                cols.append([float(v) for v in x])
        combos = list(zip(*cols))
    cases, seen = [], {}
    for i, combo in enumerate(combos):
        ops = list(const)
        params = {}
        for a, v in zip(axes, combo):
            ops += _axis_ops(a, v, base_data)
            params[a.name] = Path(v).name if a.kind == "ground_motion" else _si(v, a.kind)
        cid = case_id(ops)
        if cid in seen:
            continue                          # the same overrides twice (e.g. a repeated value)
        seen[cid] = i
        cases.append(Case(index=len(cases), id=cid, params=params, ops=ops))
    outp = Path(out) if out is not None else (d / s["out"] if "out" in s else d / f"{path.stem}.results")
    sw = Sweep(path=path, name=s.get("name", path.stem), base_path=base_path, base_data=base_data,
               base_sha=hashlib.sha256(base_text).hexdigest(), mode=mode, axes=axes, cases=cases,
               out=outp.resolve(), raw=raw)
    _check_param_types(sw)
    if validate:
        for c in _validation_set(sw):
            case_blob(sw.base_data, sw.base_path, c.ops, where=f"case {c.index} ({_params_str(c.params)})")
    return sw


VALIDATE_ALL = 200  # sweeps up to this many cases are validated case by case


def _validation_set(sw: Sweep):
    """Every case of a small sweep; of a large one the first VALIDATE_ALL cases plus one case
    per value of every axis (a value that breaks only in some combination then shows up as
    an ERROR row of that case)."""
    if len(sw.cases) <= VALIDATE_ALL:
        return sw.cases
    pick = {c.index: c for c in sw.cases[:VALIDATE_ALL]}
    for a in sw.axes:
        seen = set()
        for c in sw.cases:
            v = repr(c.params[a.name])
            if v not in seen:
                seen.add(v)
                pick.setdefault(c.index, c)
    return [pick[i] for i in sorted(pick)]


def _fix_base_gm(base_data: dict, base_path: Path):
    """A base ground_motion.file that is "gm:NAME", or relative and missing (a worktree or
    an installed copy of the examples), is taken from the shared ground-motion folder."""
    from .groundmotion import find_ground_motion_dir
    gm = base_data.get("ground_motion")
    f = gm.get("file") if isinstance(gm, dict) else None
    if not isinstance(f, str):
        return
    if f.startswith("gm:"):
        gm["file"] = _gm_path(f, base_path.parent, "base ground_motion.file")
    elif not Path(f).is_absolute() and not (base_path.parent / f).exists():
        d = find_ground_motion_dir()
        if d is not None and (d / Path(f).name).exists():
            gm["file"] = str((d / Path(f).name).resolve())


def _params_str(params):
    return ", ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}" for k, v in params.items())


def _check_param_types(sw: Sweep):
    for a in sw.axes:
        kinds = {type(c.params[a.name]) for c in sw.cases}
        if len(kinds) > 1:
            bad = [c.params[a.name] for c in sw.cases if isinstance(c.params[a.name], str)][:3]
            raise SweepError(f"axis {a.name}: mixes numbers and strings ({bad!r}): give every value with a unit "
                             "the axis can read, or only strings")


def case_blob(base_data: dict, base_path: Path, ops, where: str = "case"):
    """(TestDesc, blob) of one case; errors name the case and the key."""
    from .testdesc import TestFileError, compile_blob, parse
    try:
        data = apply_overrides(base_data, ops)
        desc = parse(data, base_path)
        return desc, compile_blob(desc)
    except (SweepError, TestFileError) as e:
        raise SweepError(f"{where}: {e}") from None


def _blank_figures() -> dict:
    return {k: (float("nan") if t == "float64" else 0 if t == "int64" else "" if t == "string" else False)
            for k, (t, _) in FIGURES.items()}


# ---- one case --------------------------------------------------------------------------
def key_figures(out: dict, desc) -> dict:
    """Key figures (FIGURES) of one SIL run."""
    from . import indices
    fig = _blank_figures()
    fig["final_state"] = out["final_state"]
    run = out["state"] == RUNNING
    fig["n_running"] = int(run.sum())
    fault = out["fault"]
    nz = np.flatnonzero(fault != 0)
    if nz.size:
        fig["fault"] = int(fault[nz[0]])
        fig["fault_t"] = float(out["t"][nz[0]])
    nmon = len(desc.monitor)
    if run.sum() >= 2:
        u = np.stack([out[f"mon{i}"][run] for i in range(nmon)], 1)
        finite = bool(np.all(np.isfinite(u)))
        below = np.zeros(u.shape[0])
        for i in range(nmon):
            fig[f"peak_u_{i + 1}"] = float(np.max(np.abs(u[:, i])))
            fig[f"peak_drift_{i + 1}"] = float(np.max(np.abs(u[:, i] - below)))
            below = u[:, i]
        fig["max_drift"] = max(fig[f"peak_drift_{i + 1}"] for i in range(nmon)) if nmon else float("nan")
        xd, xm, fig["xd_source"] = _desired(out, desc, run)
        if np.all(np.isfinite(xd)) and np.all(np.isfinite(xm)) and np.max(np.abs(xd)) > 0:
            fig["npe"] = indices.npe(xd, xm)
            fig["rms"] = indices.rms(xd, xm)
            j = indices.benchmark_indices(xm, xd, 1.0 / out["rate_hz"])
            fig["J1"], fig["J2"], fig["J3"] = j["J1"], j["J2"], j["J3"]
    else:
        finite = False
    fig["stable"] = bool(out["final_state"] == "DONE" and fig["fault"] == 0 and finite)
    return fig


def _desired(out: dict, desc, run):
    """(x_d, x_m, source) of actuator 0 over RUNNING.  x_d is the integrator's actuator
    displacement before compensation: u_j - u_i of the actuator's DOFs from the monitored
    channels (mon[k+1] is the displacement the integrator committed for tick k: equal to
    act0.target[k] without compensation), when both DOFs are monitored and the integrator
    runs every tick; else act0.target (with step-rate compensation that is the compensated
    target, so the errors then measure the command tracking)."""
    a = desc.actuators[0]
    i, j = a["dof_i"], a["dof_j"]
    idx = np.flatnonzero(run)
    contiguous = idx.size >= 2 and idx[-1] - idx[0] == idx.size - 1 and idx[-1] + 1 < out["t"].size
    if desc.n_sub == 1 and j in desc.monitor and (i < 0 or i in desc.monitor) and contiguous:
        u = out[f"mon{desc.monitor.index(j)}"]
        if i >= 0:
            u = u - out[f"mon{desc.monitor.index(i)}"]
        return a["disp_scale"] * u[idx + 1], out["act0.disp"][idx], "mon"
    return out["act0.target"][run], out["act0.disp"][run], "target"


def run_case(base_data: dict, base_path: str, ops, case: str = "", trace_dir: str | None = None) -> dict:
    """Run one case (in a worker process): overrides -> parse -> blob -> SIL -> key figures.

    A configuration the SIL runner rejects gives final_state REJECTED, any other Python
    exception ERROR (with the message in 'error'); a dying process is Dask's to retry."""
    import socket
    from . import sil
    _tune_malloc()
    t0 = time.perf_counter()
    _trace(trace_dir, "start", case)
    fig = _blank_figures()
    try:
        desc, blob = case_blob(base_data, Path(base_path), ops)
        t1 = time.perf_counter()
        try:
            out = sil.run_blob(blob, duration_hint=desc.duration + 60.0)
        except sil.SilError as e:
            fig.update(final_state="REJECTED", error=str(e))
        else:
            t2 = time.perf_counter()
            fig.update(key_figures(out, desc))
            fig["sil_s"] = t2 - t1
    except Exception as e:  # a bug or bad input of this case: recorded, the sweep goes on
        fig.update(final_state="ERROR", error=f"{type(e).__name__}: {e}")
    fig["case_s"] = time.perf_counter() - t0
    fig["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    _trace(trace_dir, "end", case)
    return fig


_MALLOC_TUNED = False


def _tune_malloc():
    """Dask nannies start workers with MALLOC_TRIM_THRESHOLD_=65536, which fixes glibc's
    thresholds: every SIL run then maps, faults in and unmaps its ~40 MB of channel buffers
    (measured: the run ~1.4-1.8x slower than in a plain process).  Raise the trim and mmap
    thresholds once per such process so the buffers are reused (glibc only; no-op elsewhere)."""
    global _MALLOC_TUNED
    if _MALLOC_TUNED or "MALLOC_TRIM_THRESHOLD_" not in os.environ:
        return
    _MALLOC_TUNED = True
    try:
        import ctypes
        libc = ctypes.CDLL("libc.so.6")
        libc.mallopt(-1, 256 << 20)   # M_TRIM_THRESHOLD: keep up to 256 MiB of freed heap
        libc.mallopt(-3, 64 << 20)    # M_MMAP_THRESHOLD: buffers below 64 MiB from the heap
    except (OSError, AttributeError):
        pass


def _trace(trace_dir, what, case):
    """Append 'what case pid' to trace_dir/trace.log (tests count executions with it)."""
    if trace_dir:
        fd = os.open(os.path.join(trace_dir, "trace.log"), os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, f"{what} {case} {os.getpid()}\n".encode())
        finally:
            os.close(fd)


# ---- results table ---------------------------------------------------------------------
def schema(sw: Sweep):
    import pyarrow as pa
    cols = [("case_id", pa.string()), ("case_index", pa.int64())]
    for a in sw.axes:
        v = sw.cases[0].params[a.name] if sw.cases else 0.0
        cols.append((a.name, pa.float64() if isinstance(v, float) else pa.string()))
    types = {"string": pa.string(), "bool": pa.bool_(), "int64": pa.int64(), "float64": pa.float64()}
    cols += [(k, types[t]) for k, (t, _) in FIGURES.items()]
    return pa.schema(cols, metadata={b"rths.sweep": json.dumps({"name": sw.name, "base_sha": sw.base_sha}).encode()})


def _write_part(sw: Sweep, rows):
    import pyarrow as pa
    import pyarrow.parquet as pq
    parts = sw.out / "parts"
    parts.mkdir(parents=True, exist_ok=True)
    sch = schema(sw)
    tbl = pa.Table.from_pylist(rows, schema=sch)
    name = f"part-{time.time_ns():020d}-{os.getpid()}-{rows[0]['case_id']}.parquet"
    tmp = parts / f".{name}.tmp"
    pq.write_table(tbl, tmp)
    with open(tmp, "rb") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, parts / name)          # a part file is either whole or absent


def read_results(out) -> "pyarrow.Table":
    """The results table of a sweep folder (parts/, last row per case id, sorted by case)."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    parts = sorted(Path(out, "parts").glob("part-*.parquet"))
    if not parts:
        return None
    tbl = pa.concat_tables([pq.read_table(p) for p in parts], promote_options="default")
    ids = tbl.column("case_id").to_pylist()
    last = {cid: i for i, cid in enumerate(ids)}
    keep = sorted(last.values(), key=lambda i: tbl.column("case_index")[i].as_py())
    return tbl.take(pa.array(keep, type=pa.int64()))


def _manifest(sw: Sweep):
    sw.out.mkdir(parents=True, exist_ok=True)
    m = sw.out / "sweep.json"
    if m.exists():
        old = json.loads(m.read_text())
        if old.get("base_sha") != sw.base_sha and any(sw.out.glob("parts/part-*.parquet")):
            raise SweepError(f"{sw.out}: results of a different base test ({old.get('base')}, sha "
                             f"{old.get('base_sha', '?')[:12]}): the base file changed since; use another "
                             "--out or --restart")
    doc = {"name": sw.name, "sweep": str(sw.path), "base": str(sw.base_path), "base_sha": sw.base_sha,
           "mode": sw.mode, "axes": [{"name": a.name, "kind": a.kind} for a in sw.axes],
           "cases": [{"id": c.id, "index": c.index, "params": c.params, "ops": c.ops} for c in sw.cases]}
    tmp = m.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(doc, indent=1, default=str))
    os.replace(tmp, m)


class Progress:
    """A one-line text progress bar on stderr."""

    def __init__(self, total, done=0, enabled=True, stream=None):
        self.total, self.done, self.t0, self.enabled = total, done, time.perf_counter(), enabled
        self.start_done = done
        self.stream = stream or sys.stderr
        self.draw()

    def draw(self, end=False):
        if not self.enabled:
            return
        w = 30
        frac = self.done / self.total if self.total else 1.0
        el = time.perf_counter() - self.t0
        rate = (self.done - self.start_done) / el if el > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else float("nan")
        bar = "#" * int(w * frac) + "." * (w - int(w * frac))
        self.stream.write(f"\r[{bar}] {self.done}/{self.total} cases  {rate:.2f} case/s  "
                          f"ETA {eta:.0f} s " + ("\n" if end else ""))
        self.stream.flush()

    def step(self, k=1):
        self.done += k
        self.draw()


@dataclass
class SweepResult:
    out: Path
    table: object            # pyarrow.Table (all finished cases)
    n_cases: int
    n_run: int               # cases computed by this call
    n_skipped: int           # cases found finished (resume)
    wall_s: float
    plots: list


def run_sweep(sw: Sweep, scheduler: str | None = None, n_workers: int | None = None,
              progress: bool = True, restart: bool = False, plots: bool = True,
              trace_dir: str | None = None, client=None) -> SweepResult:
    """Run every unfinished case of `sw` on Dask and write the table.

    scheduler: address of a running Dask scheduler ("tcp://host:8786"); default: a
    LocalCluster of n_workers (default: this machine's cores) processes, 1 thread each.
    client: an existing distributed.Client (overrides scheduler)."""
    import shutil
    t0 = time.perf_counter()
    if restart and sw.out.exists():
        shutil.rmtree(sw.out / "parts", ignore_errors=True)
        for f in ("results.parquet", "sweep.json"):
            (sw.out / f).unlink(missing_ok=True)
    _manifest(sw)
    prev = read_results(sw.out)
    done = set()
    if prev is not None:
        for cid, st in zip(prev.column("case_id").to_pylist(), prev.column("final_state").to_pylist()):
            if st != "ERROR":
                done.add(cid)
    todo = [c for c in sw.cases if c.id not in done]
    n_run = 0
    if todo:
        from distributed import Client, LocalCluster, as_completed
        cluster = own = None
        if client is None:
            if scheduler:
                client = own = Client(scheduler, timeout="20s")
            else:
                n = n_workers or os.cpu_count() or 1
                cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                       dashboard_address=":0", silence_logs=40)
                client = own = Client(cluster)
        try:
            bar = Progress(len(sw.cases), len(sw.cases) - len(todo), enabled=progress)
            # the base dict goes inline with every task (a few kB): scattered data would die
            # with the worker holding it, an inline argument is resent with the retried task
            futs = {}
            token = os.urandom(4).hex()  # fresh keys: never attach to a dead driver's tasks
            for c in todo:
                f = client.submit(run_case, sw.base_data, str(sw.base_path), c.ops, c.id, trace_dir,
                                  key=f"rths-case-{c.id}-{token}", pure=False)
                futs[f.key] = (c, f)
            for batch in as_completed([f for _, f in futs.values()]).batches():
                rows = []
                for fut in batch:
                    c = futs[fut.key][0]
                    try:
                        fig = fut.result()
                    except Exception as e:   # e.g. KilledWorker: the case crashed its workers
                        fig = _blank_figures()
                        fig.update(final_state="ERROR", error=f"{type(e).__name__}: {e}")
                    rows.append({"case_id": c.id, "case_index": c.index, **c.params, **fig})
                _write_part(sw, rows)
                n_run += len(rows)
                bar.step(len(rows))
            bar.draw(end=True)
        finally:
            if own is not None:
                own.close()
            if cluster is not None:
                cluster.close()
    table = read_results(sw.out)
    if table is not None:
        import pyarrow.parquet as pq
        tmp = sw.out / ".results.parquet.tmp"
        pq.write_table(table, tmp)
        os.replace(tmp, sw.out / "results.parquet")
    pl = summary_plots(sw, table) if plots and table is not None else []
    return SweepResult(out=sw.out, table=table, n_cases=len(sw.cases), n_run=n_run,
                       n_skipped=len(sw.cases) - len(todo), wall_s=time.perf_counter() - t0, plots=pl)


def run_serial(sw: Sweep, trace_dir=None):
    """Every case one by one in this process (reference for the Dask path): list of rows."""
    return [{"case_id": c.id, "case_index": c.index, **c.params,
             **run_case(sw.base_data, str(sw.base_path), c.ops, c.id, trace_dir)} for c in sw.cases]


# ---- summary plots ---------------------------------------------------------------------
def _axis_of(sw: Sweep, kinds):
    for a in sw.axes:
        if a.kind in kinds:
            return a
    return None


def summary_plots(sw: Sweep, table) -> list:
    """The summary PNGs that the sweep's axes allow: rms_vs_delay.png (needs a delay axis),
    drift_cdf.png (needs a pga or scale axis)."""
    from . import plots as P
    out = []
    cols = table.to_pydict()
    stable = np.asarray(cols["stable"], dtype=bool)
    d_ax = _axis_of(sw, {"delay"})
    if d_ax is not None:
        p_ax = _axis_of(sw, {"period"})
        delay = np.asarray(cols[d_ax.name], dtype=float)
        rms = np.asarray(cols["rms"], dtype=float)
        groups = sorted(set(cols[p_ax.name])) if p_ax else [None]
        xs = sorted(set(delay))
        key = delay
        if len(xs) > 12:                      # sampled delays: 10 bins, plotted at their centres
            edges = np.linspace(min(xs), max(xs), 11)
            key = np.clip(np.digitize(delay, edges[1:-1]), 0, 9)
            xs = list(range(10))
            centres = 0.5 * (edges[1:] + edges[:-1])
        ys, labels = [], []
        for g in groups:
            sel = np.ones(len(delay), bool) if g is None else np.asarray([v == g for v in cols[p_ax.name]])
            y = []
            for x in xs:
                m = sel & (key == x) & stable & np.isfinite(rms)
                y.append(float(np.mean(rms[m])) if m.any() else float("nan"))
            ys.append(y)
            labels.append("all cases" if g is None else f"T = {g:g} s")
        others = [a.name for a in sw.axes if a is not d_ax and a is not p_ax]
        title = "RMS error vs actuator delay" + (f" (mean over {', '.join(others)})" if others else "")
        if key is not delay:
            xs = centres
        out.append(P.curves(1000 * np.asarray(xs), ys, sw.out / "rms_vs_delay.png", labels=labels,
                            xlabel="delay (ms)", ylabel="RMS error x_d vs act0.disp (%)",
                            title=title, logy=True))
    h_ax = _axis_of(sw, {"pga", "scale"})
    if h_ax is not None:
        fig, ax = P._figure(size=(7, 4.2))
        drift = np.asarray(cols["max_drift"], dtype=float)
        hz = cols[h_ax.name]
        for g in sorted(set(hz)):
            m = np.asarray([v == g for v in hz]) & np.isfinite(drift) & stable  # unstable: no drift
            x = np.sort(drift[m])
            if not x.size:
                continue
            lab = f"PGA {g / 9.80665:.3g} g" if h_ax.kind == "pga" else f"scale {g:g}"
            ax[0, 0].step(1000 * x, np.arange(1, x.size + 1) / x.size, where="post",
                          label=f"{lab} (n={x.size})")
        ax[0, 0].set_xlabel("peak inter-story drift (mm)")
        ax[0, 0].set_ylabel("cumulative probability")
        ax[0, 0].set_title("CDF of peak inter-story drift per hazard level (stable cases)", fontsize=10)
        ax[0, 0].grid(alpha=0.3)
        ax[0, 0].legend(fontsize=8)
        out.append(P._save(fig, sw.out / "drift_cdf.png"))
    return out
