#!/usr/bin/env python3
"""Writes the checked-in seed inputs of the fuzz targets (tests/fuzz/corpus/<target>/).

Deterministic (fixed random seed); run from the repository root:
    python3 tests/fuzz/corpus/make_seeds.py
Seeds are small and chosen to reach the main paths quickly: valid blobs (so the
fuzzer starts behind the CRC), builder inputs of every flag combination, one element of
each type, each controller in both value modes.  Byte layouts: see the comment at the top
of each tests/fuzz/fuzz_<target>.c and tests/fuzz/fuzz_blobgen.h.
"""
import os
import random
import struct
import sys
import zlib

ROOT = os.path.dirname(os.path.abspath(__file__))
# the record layouts come from the configuration schema (generated tables, stdlib only)
sys.path.insert(0, os.path.join(ROOT, "..", "..", "..", "host", "rths"))
import _schema as S  # noqa: E402
import schema_walk as W  # noqa: E402

rng = random.Random(20261213)


def blob(records):
    body = b""
    for tag, vals in records:
        pl = struct.pack("<%dd" % len(vals), *vals)
        body += struct.pack("<HHI", tag, 0, len(pl)) + pl
    return b"RTHSCFG\0" + struct.pack("<IIII", S.SCHEMA_VERSION, 24 + len(body),
                                      zlib.crc32(body) & 0xFFFFFFFF, len(records)) + body


def rec(name, values, act=None):
    """(tag, payload) of a record given by field name (the schema's layout)."""
    return S.BY_NAME[name]["tag"], S.payload(name, values, act)


RUN = rec("run", {"rate_hz": 1024, "n_sub": 1, "duration_s": 0.5, "arm_velocity": 0.01,
                  "n_act": 1, "init_cmd": [0.001]})
SAFE = rec("safety", {"x_min": -0.2, "x_max": 0.2, "v_max": 2.0, "v_max_meas": 0, "a_max": 0,
                      "f_max": 0, "rate_max": 0, "jump_max": 0, "stuck_ticks": 0,
                      "stuck_eps": 0, "stuck_move": 0, "i_max": 2.0, "i_safe": 0}, 0)
MODEL2 = [rec("model", {"n": 2, "damping": 1, "zeta": 0.05, "mode_a": 1, "mode_b": 2}),
          rec("mass", {"values": [1000, 0, 0, 1000]}),
          rec("k_lin", {"values": [2e6, -1e6, -1e6, 1e6]}), rec("iota", {"values": [1, 1]}),
          rec("ground", {"dt": 0.01, "scale": 1.0, "count": 4, "accel": [0.0, 1.0, -1.0, 0.0]}),
          rec("element", {"type": 1, "dof_i": -1, "dof_j": 0, "k": 1e5, "c": 10}),
          rec("exp_act", {"dof_i": 0, "dof_j": 1, "k_est": 1e5, "c_est": 0, "force_scale": 1}, 0),
          rec("integrator", {"kind": 2, "rho_inf": 1.0, "gamma": 0.5, "beta": 0.25}), SAFE]


def write(target, name, data):
    d = os.path.join(ROOT, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


def rnd(n):
    return bytes(rng.randrange(256) for _ in range(n))


# 1. blob: byte 0 = mode (even verbatim, odd fix-up)
write("blob", "run_only", b"\0" + blob([RUN, SAFE]))
write("blob", "model", b"\0" + blob([RUN] + MODEL2))
write("blob", "fixup", b"\1" + blob([RUN, (0x8001, [1, 2, 3])]))
write("blob", "empty", b"\0" + blob([]))
write("blob", "bad_crc", b"\0" + blob([RUN])[:16] + b"\0\0\0\0" + blob([RUN])[20:])

# 2. exec: byte 0 = mode (0 verbatim, 1 fix-up, 2/3 builder)
write("exec", "run_only", b"\0" + blob([RUN, SAFE]))
write("exec", "model", b"\0" + blob([RUN] + MODEL2))
write("exec", "fixup", b"\1" + blob([RUN])[:-8])
for flags in (0, 4, 8, 16, 32, 64, 128):
    write("exec", "gen_%03d" % flags, bytes([2, flags]) + rnd(120))

# 3. model: byte 0 even = builder, odd = raw records (tag selector, u16 length, payload)
for flags in (0, 4, 8, 16, 24, 64, 128):
    write("model", "gen_%03d" % flags, bytes([0, flags, 1, 0, 1]) + bytes(40) + rnd(80))
write("model", "gen_n6_rayleigh", bytes([0, 0, 5, 0, 1]) + bytes(200))
write("model", "gen_given", bytes([0, 4, 3, 1, 2]) + bytes(120))


def raw_rec(sel, vals):
    pl = struct.pack("<%dd" % len(vals), *vals)
    return bytes([sel]) + struct.pack("<H", len(pl)) + pl


# raw mode selectors: 0 RUN, 1 MODEL, 2 MASS, 3 K_LIN, 4 C_GIVEN, 5 IOTA, 6 GROUND, 7 LOAD,
# 8 ELEMENT, 9 EXP_ACT (tests/fuzz/fuzz_model.c)
write("model", "raw_2dof", b"\1" + raw_rec(0, RUN[1]) +
      raw_rec(1, rec("model", {"n": 2, "damping": 0, "zeta": 0, "mode_a": 1, "mode_b": 2})[1]) +
      raw_rec(2, [1, 0, 0, 1]) + raw_rec(3, [2, -1, -1, 1]) + raw_rec(5, [1, 1]) +
      raw_rec(8, rec("element", {"type": 4, "dof_i": -1, "dof_j": 0, "f0": 22241.1, "fi": 2579.97,
                                 "du": 0.096774, "k0": 1544600.0, "r1": 0.067, "r2": -0.132,
                                 "r3": 1.164, "r4": 0.012, "alpha": 0.75, "beta": 1.10})[1]))

# 6. the schema walk (host/rths/schema_walk.py): per record, one accepted and one
# rejected case, as exec seeds (mode 0: the blob verbatim)
seen = set()
for name, cfg, verdict in W.cases():
    rec_name = name.split(".")[0].split("[")[0]
    key = (rec_name, verdict is None)
    if key in seen or S.BY_NAME[rec_name]["scope"] != "firmware":
        continue
    seen.add(key)
    write("exec", f"walk_{rec_name}_{'ok' if verdict is None else 'bad'}", b"\0" + W.encode(cfg))

# 4. element: type, n_dof, dof_i sel (1 -> -1), dof_j sel (2 -> 0), param mode, params, path
for t in range(1, 7):
    for mode in (0, 2):
        write("element", "type%d_mode%d" % (t, mode), bytes([t, 0, 1, 2, mode]) + rnd(200))
write("element", "unknown_type", bytes([7, 0, 1, 2, 3]) + rnd(64))

# 5. ctl: module (0 comp .. 6 safety), value mode (even sane, odd any), then fields + inputs
for mod in range(7):
    for mode in (0, 1):
        write("ctl", "mod%d_mode%d" % (mod, mode), bytes([mod, mode]) + rnd(240))

# 6. fe: byte 0 even = material (type, param mode, params, path), odd = element (type,
#    transf, integ, n_ip, n_dir, 3 x (dir, mat), flags, max_iter, sec, 2 materials, ...)
for t in range(1, 12):
    for mode in (0, 2):
        write("fe", "mat%02d_mode%d" % (t, mode), bytes([0, t, mode]) + rnd(240))
for et, tr, integ, nip, ndir in ((1, 1, 0, 0, 0), (1, 3, 0, 0, 0), (2, 0, 0, 0, 3),
                                 (3, 2, 2, 5, 0), (4, 1, 1, 4, 0), (5, 0, 0, 0, 0),
                                 (6, 0, 0, 0, 2)):
    write("fe", "elem%d_transf%d" % (et, tr),
          bytes([1, et, tr, integ, nip, ndir, 1, 0, 2, 1, 3, 0, 0, 5, 0]) +
          bytes([3, 0]) + rnd(60) + bytes([1, 0]) + rnd(60) + bytes([1]) + rnd(200))
