"""Sweep files: read and validate [sweep], [set] and [[axis]], expand the cases
(grid or random) and their override lists (format: rths.sweep's docstring)."""
from __future__ import annotations

import hashlib
import itertools
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..overrides import OverrideError, apply_overrides, case_id, get_path, parse_path
from .figures import FIGURES

AXIS_KINDS = {"generic", "ground_motion", "pga", "scale", "delay", "amplitude_error",
              "est_m", "est_c", "est_k", "period", "integrator", "rho_inf", "compensator"}
STRING_KINDS = {"ground_motion", "integrator", "compensator"}


class SweepError(OverrideError):
    """An invalid sweep file or case: the message names the file, axis and key."""


@dataclass
class Axis:
    name: str
    kind: str
    values: list                    # grid values or random choices (raw, as written)
    dist: tuple | None = None       # random: ("uniform"|"loguniform"|"normal", lo, hi, SI unit | None)
    spec: dict = field(default_factory=dict)


@dataclass
class Case:
    index: int
    id: str
    params: dict                    # column -> value (SI number, string)
    ops: list                       # override ops (constant [set] first)
    axis_ops: list = field(default_factory=list)  # the ops of each axis value (rths.sweep.plan)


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
    const_ops: list = field(default_factory=list)   # the [set] overrides (every case)
    validated: dict = field(default_factory=dict)   # case id -> blob of a whole compile
    plan: object = None                             # rths.sweep.plan.Plan (load_sweep validate=True)

    @property
    def param_names(self):
        return [a.name for a in self.axes]


def _gm_path(v, base: Path, where: str) -> str:
    from ..groundmotion import find_ground_motion_dir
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
    from ..units import UnitError, si, _parse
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


def _si_unit(v, kind: str) -> str | None:
    """The SI unit (as a unit expression) of a quantity string, None for numbers and
    dimensionless values: values computed from the endpoints (linspace, random draws)
    are written back as quantities, since schema 2 refuses bare numbers for them."""
    from ..units import UnitError, parse
    if not isinstance(v, str):
        return None
    try:
        dims = parse(v, accel=(kind == "pga")).dims
    except (UnitError, ValueError):
        return None
    parts = [sym if e == 1 else f"{sym}**{e:g}" for sym, e in zip(("m", "kg", "s", "A"), dims) if e]
    return "*".join(parts) or None


def _as_quantities(xs, unit):
    return [float(x) for x in xs] if unit is None else [f"{float(x)!r} {unit}" for x in xs]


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
                from ..groundmotion import find_ground_motion_dir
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
            values = _as_quantities(np.linspace(lo, hi, v[2]), _si_unit(v[0], kind) or _si_unit(v[1], kind))
        else:
            if mode != "random":
                raise SweepError(f"{where}.{g}: distributions need mode = \"random\" (grid: values or linspace)")
            if not isinstance(v, list) or len(v) != 2:
                raise SweepError(f"{where}.{g} = {v!r}: expected [{'mean, sd' if g == 'normal' else 'lo, hi'}]")
            a, b = _num(v[0], kind, f"{where}.{g}[0]"), _num(v[1], kind, f"{where}.{g}[1]")
            if g == "normal" and b < 0 or g != "normal" and not a < b or g == "loguniform" and a <= 0:
                raise SweepError(f"{where}.{g} = {v!r}: expected "
                                 f"{'sd >= 0' if g == 'normal' else ('0 < lo < hi' if g == 'loguniform' else 'lo < hi')}")
            dist = (g, a, b, _si_unit(v[0], kind) or _si_unit(v[1], kind))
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
        from ..units import si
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
    try:
        return _sweep_from_dict(raw, path, out, validate)
    except SweepError:
        raise
    except OverrideError as e:          # a key path of the file: the same message, as SweepError
        raise SweepError(str(e)) from None


def _sweep_from_dict(raw: dict, path: Path, out, validate: bool) -> Sweep:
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
                g, lo, hi, unit = a.dist
                x = (rng.uniform(lo, hi, n) if g == "uniform" else
                     np.exp(rng.uniform(math.log(lo), math.log(hi), n)) if g == "loguniform" else
                     rng.normal(lo, hi, n))
                cols.append(_as_quantities(x, unit))
        combos = list(zip(*cols))
    cases, seen = [], {}
    for i, combo in enumerate(combos):
        ops = list(const)
        params = {}
        parts = []
        for a, v in zip(axes, combo):
            parts.append(_axis_ops(a, v, base_data))
            ops += parts[-1]
            params[a.name] = Path(v).name if a.kind == "ground_motion" else _si(v, a.kind)
        cid = case_id(ops)
        if cid in seen:
            continue                          # the same overrides twice (e.g. a repeated value)
        seen[cid] = i
        cases.append(Case(index=len(cases), id=cid, params=params, ops=ops, axis_ops=parts))
    outp = Path(out) if out is not None else (d / s["out"] if "out" in s else d / f"{path.stem}.results")
    sw = Sweep(path=path, name=s.get("name", path.stem), base_path=base_path, base_data=base_data,
               base_sha=hashlib.sha256(base_text).hexdigest(), mode=mode, axes=axes, cases=cases,
               out=outp.resolve(), raw=raw, const_ops=const)
    _check_param_types(sw)
    if validate:
        for c in _validation_set(sw):
            _, blob = case_blob(sw.base_data, sw.base_path, c.ops,
                                where=f"case {c.index} ({_params_str(c.params)})")
            sw.validated[c.id] = blob
        from .plan import build
        sw.plan = build(sw, proof=sw.validated)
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
    from ..groundmotion import find_ground_motion_dir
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
    from ..testdesc import TestFileError, compile_blob, parse
    try:
        data = apply_overrides(base_data, ops)
        desc = parse(data, base_path)
        return desc, compile_blob(desc)
    except (OverrideError, TestFileError) as e:
        raise SweepError(f"{where}: {e}") from None
