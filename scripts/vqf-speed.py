# VQF 2.1's C++ batch update (the `vqf` package from PyPI: pip install vqf numpy) timed on the
# record of dlkf's `update` bench (crates/dlkf/benches/common/mod.rs, `tumble`: the same
# formula, turned into VQF's z-up FLU body axes as crates/dlkf-peers' to_flu does), for the
# README's speed table: best of 30 passes, 9D and 6D. It also prints the last quaternion of each,
# which crates/dlkf/tests/peers.rs holds the Rust port `vqf-rs` to. Run pinned to the bench's core:
#   taskset -c 1 python3 scripts/vqf-speed.py
import time
import numpy as np
from vqf import VQF

N, DT = 10_000, 0.01


def qmul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1*w2 - x1*x2 - y1*y2 - z1*z2, w1*x2 + x1*w2 + y1*z2 - z1*y2,
                     w1*y2 - x1*z2 + y1*w2 + z1*x2, w1*z2 + x1*y2 - y1*x2 + z1*w2])


def rotate(q, v):
    return qmul(qmul(q, np.array([0.0, *v])), q * np.array([1, -1, -1, -1]))[1:]


def flu(v):
    """FRD body axes to FLU."""
    return [v[0], -v[1], -v[2]]


def perturbed(v, offset):
    """The record's deterministic perturbation of a sample vector."""
    return [v[0] + offset, v[1] - offset, v[2]]


def record():
    q = np.array([1.0, 0.0, 0.0, 0.0])
    gyr, acc, mag = [], [], []
    for k in range(N):
        t = k * DT
        w = np.array([1.5 * np.sin(0.7 * t), np.cos(0.4 * t), 0.5 + 0.3 * np.sin(0.2 * t)])
        n = np.linalg.norm(w)
        half = n * DT / 2
        q = qmul(q, np.array([np.cos(half), *(w / n * np.sin(half))]))
        q /= np.linalg.norm(q)
        inverse = q * np.array([1, -1, -1, -1])
        g, m = rotate(inverse, [0, 0, 9.80665]), rotate(inverse, [30, 0, 40])
        wiggle = 0.01 * ((k * 7919) % 13)
        gyr.append(flu(perturbed(w, 0.001 * wiggle)))
        acc.append(flu(perturbed(-g, wiggle)))
        mag.append(flu(perturbed(m, 10 * wiggle)))
    return [np.ascontiguousarray(x) for x in (gyr, acc, mag)]


gyr, acc, mag = record()
for label, m in (("9D", mag), ("6D", None)):
    best = float("inf")
    for _ in range(30):
        t0 = time.perf_counter()
        out = VQF(DT).updateBatch(gyr, acc, m)
        best = min(best, (time.perf_counter() - t0) / N * 1e9)
    print(f"VQF {label} updateBatch (C++): {best:.0f} ns per sample, best of 30")
    print(f"  last quaternion: {out['quat' + label][-1].tolist()}")
