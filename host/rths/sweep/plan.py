"""Case plans: compile the base once, patch only the overridden values.

A sweep's cases differ from the base test (with the constant [set] overrides) only in
the keys their axes set.  The plan compiles the base once (parse + records, like
`rths compile`) and, once per distinct value of each axis, the base with only that
axis value applied; the difference of the configuration records (wire values, the
generated schema's dicts) is that value's *patch*.  A case is then the base records
with the patches of its axis values, checked by the generated validator
(rths.schema.validate, the firmware decoder's checks) and encoded with the records the
patches did not touch taken as bytes from the base blob.

It is exact when the axes touch disjoint record fields (a field two axes change, e.g. a
ground-motion file axis and a pga axis that both set ground.scale, makes the plan fall
back to a whole compile per case) and when no host-side value depends on two axes at
once.  `build` proves the second on real cases: the plan's blob of every case the sweep
validated by a whole compile (rths.sweep.spec._validation_set: all of a sweep of up to
VALIDATE_ALL cases) must equal that compile's blob byte for byte, else the plan falls
back (Plan.full, Plan.reason says why).  An axis with more distinct values than
MAX_VALUES (random draws) is compiled per case too.

The plan is shipped to the Dask workers as pickled bytes with a token; a worker keeps
the last plans it unpickled (`cached`), so a batch of cases costs one unpickle per
process, not one per case.
"""
from __future__ import annotations

import math
import pickle
import struct
import zlib
from dataclasses import dataclass, field
from types import SimpleNamespace

from .. import schema
from ..blob import BLOB_MAX, HEADER, MAGIC, VERSION, BlobError

MAX_VALUES = 64     # an axis with more distinct values than this is compiled per case
ONE, LIST = None, "list"


@dataclass
class Plan:
    full: bool                      # True: every case is compiled whole (no patching)
    reason: str = ""
    base_cfg: dict = field(default_factory=dict)
    base_frames: dict = field(default_factory=dict)   # (record, index) -> framed bytes
    patches: list = field(default_factory=list)       # per axis: value key -> patch
    per_case_axes: list = field(default_factory=list)  # axes compiled per case
    proven: int = 0                 # cases whose plan blob equalled their whole compile
    # (record, index, (axis, value key) of the axes patching it) -> framed bytes: a record's
    # bytes depend only on the patches of the axes that touch it (filled as cases are
    # encoded, in each process; not shipped: pack() sends it empty)
    frame_cache: dict = field(default_factory=dict)


# ---- records as units ------------------------------------------------------------------
def _units(cfg: dict) -> dict:
    """(record, index) -> values: index None (one), the actuator (actuator), 'list'."""
    out = {}
    for name, v in cfg.items():
        if v is None:
            continue
        cnt = schema.RECORDS[name]["count"]
        if cnt == "one":
            out[(name, ONE)] = v
        elif cnt == "actuator":
            for k, x in v.items():
                out[(name, int(k))] = x
        else:
            out[(name, LIST)] = v
    return out


def _eq(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_eq(x, y) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_eq(a[k], b[k]) for k in a)
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return float(a) == float(b)
    return a == b


def diff(base: dict, cfg: dict) -> dict:
    """Patch taking base to cfg: (record, index) -> ('drop',) | ('put', values) |
    ('set', {field: value})."""
    a, b = _units(base), _units(cfg)
    out = {}
    for k in a.keys() | b.keys():
        if k not in b:
            out[k] = ("drop",)
        elif k not in a or k[1] == LIST or a[k].keys() != b[k].keys():
            if k not in a or not _eq(a[k], b[k]):
                out[k] = ("put", b[k])
        else:
            ch = {f: v for f, v in b[k].items() if not _eq(a[k][f], v)}
            if ch:
                out[k] = ("set", ch)
    return out


def _touched(p: dict) -> set:
    t = set()
    for k, op in p.items():
        if op[0] == "set":
            t |= {(k, f) for f in op[1]}
        else:
            t.add((k, "*"))
    return t


def _conflict(t1: set, t2: set) -> bool:
    if t1 & t2:
        return True
    w1 = {k for k, f in t1 if f == "*"}
    w2 = {k for k, f in t2 if f == "*"}
    return any(k in w2 for k, _ in t1) or any(k in w1 for k, _ in t2)


def compose(base: dict, patches) -> dict:
    """base records with the patches applied (base is not modified)."""
    cfg = dict(base)
    copied = set()
    for p in patches:
        for (name, idx), op in p.items():
            cnt = schema.RECORDS[name]["count"]
            if cnt == "actuator" and name not in copied:
                cfg[name] = dict(cfg.get(name) or {})
                copied.add(name)
            if op[0] == "drop":
                if cnt == "actuator":
                    cfg[name].pop(idx, None)
                    if not cfg[name]:
                        cfg.pop(name)
                else:
                    cfg.pop(name, None)
                continue
            if op[0] == "put":
                new = op[1]
            else:
                old = cfg[name][idx] if cnt == "actuator" else cfg[name]
                new = {**old, **op[1]}
            if cnt == "actuator":
                cfg[name][idx] = new
            else:
                cfg[name] = new
    return cfg


# ---- encoding with the base's record bytes ----------------------------------------------
def _frame(name: str, act, values) -> bytes:
    import numpy as np
    payload = np.asarray(schema.S.payload(name, values, act), dtype="<f8").tobytes()
    return (struct.pack("<HHI", schema.RECORDS[name]["tag"], 0, len(payload)) + payload
            + b"\0" * ((-len(payload)) % 8))


def frames(cfg: dict) -> dict:
    """(record, index) -> framed bytes (header, payload, padding) of every record unit."""
    out = {}
    for (name, idx), v in _units(cfg).items():
        if idx == LIST:
            out[(name, LIST)] = b"".join(_frame(name, None, x) for x in v)
        else:
            out[(name, idx)] = _frame(name, None if idx is ONE else idx, v)
    return out


FRAME_CACHE_MAX = 4096   # record frames kept per plan and process


def encode(cfg: dict, base_frames: dict, changed, cache: dict | None = None) -> bytes:
    """The blob of cfg, byte for byte rths.schema.encode(cfg): the records in `changed`
    are encoded anew (or taken from `cache`), every other one is the base's bytes.
    changed: a set of (record, index), or a dict (record, index) -> a tag naming the
    values of that record (case_config: the axis values patching it) under which its
    frame is cached."""
    body = []
    nrec = 0
    for r in schema.S.RECORDS:
        name = r["name"]
        v = cfg.get(name)
        if v is None:
            continue
        if r["count"] == "one":
            keys = [(ONE, v)]
        elif r["count"] == "actuator":
            keys = [(k, v[k]) for k in sorted(v)]
        else:
            keys = [(LIST, v)]
        for idx, x in keys:
            k = (name, idx)
            if k not in changed:
                b = base_frames.get(k)
                ck = None
            else:
                ck = (k, changed[k]) if cache is not None and isinstance(changed, dict) else None
                b = cache.get(ck) if ck is not None else None
            if b is None:
                b = (b"".join(_frame(name, None, y) for y in x) if idx == LIST
                     else _frame(name, None if idx is ONE else idx, x))
                if ck is not None and len(cache) < FRAME_CACHE_MAX:
                    cache[ck] = b
            body.append(b)
            nrec += len(x) if idx == LIST else 1
    body = b"".join(body)
    total = HEADER + len(body)
    if total > BLOB_MAX:
        raise BlobError(f"configuration is {total} bytes, the target accepts at most {BLOB_MAX}")
    crc = zlib.crc32(body) & 0xFFFFFFFF
    return MAGIC + struct.pack("<IIII", VERSION, total, crc, nrec) + body


# ---- the plan -----------------------------------------------------------------------------
def value_key(ops) -> str:
    from ..overrides import case_id
    return case_id(ops)


def build(sw, proof: dict | None = None, max_values: int = MAX_VALUES) -> Plan:
    """The plan of sweep `sw` (rths.sweep.spec.Sweep).  proof: case id -> blob of cases
    compiled whole (load_sweep's validation); without it a few cases are compiled here."""
    from .spec import SweepError, case_blob
    const = sw.const_ops
    try:
        bdesc, bblob = case_blob(sw.base_data, sw.base_path, const, where="base (with [set])")
    except SweepError as e:
        return Plan(full=True, reason=str(e))
    base = bdesc.cfg
    plan = Plan(full=False, base_cfg=base, base_frames=frames(base))
    if encode(base, plan.base_frames, set()) != bblob:     # the byte-for-byte premise
        return Plan(full=True, reason="the plan's encoder differs from rths.schema.encode")
    touched = []
    for ai, ax in enumerate(sw.axes):
        keys = {}
        for c in sw.cases:
            keys.setdefault(value_key(c.axis_ops[ai]), c.axis_ops[ai])
        if len(keys) > max_values:
            plan.per_case_axes.append(ax.name)
            plan.patches.append(None)
            touched.append(None)
            continue
        pv, tt = {}, set()
        for vk, ops in keys.items():
            try:
                d, _ = case_blob(sw.base_data, sw.base_path, const + ops, where=f"axis {ax.name}")
            except SweepError as e:
                return Plan(full=True, reason=f"axis {ax.name}: a value alone does not compile ({e})")
            pv[vk] = diff(base, d.cfg)
            tt |= _touched(pv[vk])
        plan.patches.append(pv)
        touched.append(tt)
    if plan.per_case_axes:
        return Plan(full=True, reason=f"axes with more than {max_values} values: "
                                      f"{', '.join(plan.per_case_axes)} (compiled per case)",
                    per_case_axes=plan.per_case_axes)
    for i in range(len(touched)):
        for j in range(i):
            if _conflict(touched[i], touched[j]):
                return Plan(full=True, reason=f"axes {sw.axes[j].name} and {sw.axes[i].name} "
                                              "change the same configuration field")
    if not proof:
        proof = {}
        for c in sw.cases[:4] + sw.cases[-1:]:
            try:
                proof[c.id] = case_blob(sw.base_data, sw.base_path, c.ops)[1]
            except SweepError:
                pass
    for c in sw.cases:
        if c.id in proof:
            try:
                blob, _ = case_config(plan, c.axis_ops)
            except schema.ConfigError as e:
                return Plan(full=True, reason=f"case {c.index}: the patched records are refused ({e}) "
                                              "but the whole compile was not")
            if blob != proof[c.id]:
                return Plan(full=True, reason=f"case {c.index}: the patched blob differs from the "
                                              "whole compile (values that depend on two axes)")
            plan.proven += 1
    return plan


def case_config(plan: Plan, axis_ops):
    """(blob, info) of a case from the plan: patches composed, validated (the generated
    validator; ConfigError names the TOML key), encoded.  info: what the key figures need
    (duration, n_sub, monitor, actuators[0] DOFs and scale), from the records."""
    vks = [value_key(ops) for ops in axis_ops]
    ps = [plan.patches[ai][vk] for ai, vk in enumerate(vks)]
    cfg = compose(plan.base_cfg, ps)
    schema.validate(cfg)
    changed = {}
    for ai, p in enumerate(ps):
        for k in p:
            changed[k] = changed.get(k, ()) + ((ai, vks[ai]),)
    blob = encode(cfg, plan.base_frames, changed, plan.frame_cache)
    return blob, info_of(cfg)


def info_of(cfg: dict):
    """The parts of a TestDesc that rths.sweep.figures.key_figures reads, from records."""
    run = cfg["run"]
    ea = cfg["exp_act"][0]
    io = (cfg.get("act_io") or {}).get(0) or {}
    return SimpleNamespace(duration=float(run["duration_s"]), rate_hz=float(run["rate_hz"]),
                           n_sub=int(run["n_sub"]),
                           monitor=[int(x) for x in (cfg.get("monitor") or {}).get("dof", [])],
                           actuators=[{"dof_i": int(ea["dof_i"]), "dof_j": int(ea["dof_j"]),
                                       "disp_scale": float(io.get("disp_scale", 1.0))}])


# ---- shipping to workers --------------------------------------------------------------------
_CACHE: dict = {}


def pack(plan: Plan) -> bytes:
    from dataclasses import replace
    return pickle.dumps(replace(plan, frame_cache={}), protocol=pickle.HIGHEST_PROTOCOL)


def cached(token: str, packed: bytes) -> Plan:
    """The plan of `token` in this process (unpickled once; the last 4 kept).  Keyed by
    the token and a checksum of the bytes too: a token reused for another plan (a caller's
    fixed token, two sweeps on the same long-lived workers) never gets the stale one."""
    key = (token, len(packed), zlib.adler32(packed))
    p = _CACHE.get(key)
    if p is None:
        p = pickle.loads(packed)
        if len(_CACHE) >= 4:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = p
    return p
