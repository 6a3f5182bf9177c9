#!/usr/bin/env python3
"""Writes the seeds of tests/fuzz/fuzz_fe_model.c (tests/fuzz/corpus/fe_model/).

Deterministic; run from the repository root:
    python3 tests/fuzz/corpus/make_seeds_fe_model.py
Layout (see the target's header): stories, bays, hinge floors, mutation count, mutations
(op byte + operands), integrator kind byte, rate byte, rho (2 bytes), option byte
(weighting + 3 commit + 9 solver + 36 start), step count and forces.  Seeds: the base
frames with each integrator and option set (valid, so the fuzzer starts behind the
preparation), and one mutation of every op on the base frame.
"""
import os
import random

ROOT = os.path.dirname(os.path.abspath(__file__))
rng = random.Random(20261217)


def write(name, data):
    d = os.path.join(ROOT, "fe_model")
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


def tail(kind, opts, steps=24):
    # kind: 0 CR, 1 KR, 2 MKR, 3 explicit Newmark; rate byte 3 -> 1024 Hz; rho 0.8
    rho = int(0.8 * 65535).to_bytes(2, "little")
    forces = bytes(rng.randrange(256) for _ in range(2 * 2 * (steps + 1)))
    return bytes([kind, 3]) + rho + bytes([opts, steps]) + forces


# valid frames, every integrator; options: weighting 0/1, commit 0/1, solver auto/dense/sparse
for st, bays, hf in ((1, 1, 0), (2, 1, 1), (3, 2, 2)):
    for kind in range(4):
        for opts in (0, 1, 1 + 3, 2 * 9, 1 * 9 + 1):
            write(f"frame{st}{bays}{hf}_k{kind}_o{opts:02d}", bytes([st - 1, bays - 1, hf, 0]) + tail(kind, opts))
# one mutation of every op (operands random), KR-alpha, displacement weighting
for op in range(21):
    for v in range(2):
        operands = bytes(rng.randrange(256) for _ in range(40))
        write(f"mut{op:02d}_{v}", bytes([1, 1, 1, 1, op]) + operands + tail(1, 1, 8))
# an actuator (op 12: 2 terms on free nodes, sane weights and estimates), then steps
act = bytes([12, 2, 5, 0, 0, 10, 0, 0x80, 6, 0, 1, 10, 0, 0x80, 10, 0, 0x40, 10, 0, 0x10, 1])
write("actuator_kr", bytes([1, 1, 1, 1]) + act + tail(1, 1))
write("actuator_cr", bytes([1, 1, 1, 1]) + act + tail(0, 0))
