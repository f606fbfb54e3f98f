#!/usr/bin/env python3
"""simulate_batch on M initial attitudes of the paper problem: the median wall time of
several calls, through the batched SIMD rollout and (where the module has the option) the
scalar rollout on the same thread pool (simd=False).

    PYTHONPATH=build/python /usr/bin/python3 python/bench_batch.py [--M 256] [--repeats 5] [--threads 0]
"""
import argparse
import statistics
import time

import numpy as np

import ftstune


def rotations(M, seed):
    """M rotations about random axes by angles up to 2 rad (Rodrigues)."""
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=(M, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    ang = rng.uniform(0, 2.0, size=M)
    K = np.zeros((M, 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -axis[:, 2], axis[:, 1], -axis[:, 0]
    K -= K.transpose(0, 2, 1)
    s, c = np.sin(ang)[:, None, None], np.cos(ang)[:, None, None]
    return np.eye(3) + s * K + (1 - c) * K @ K


def med(f, n):
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--M", type=int, default=256)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--threads", type=int, default=0)
    a = ap.parse_args()
    p = ftstune.load()
    R0 = rotations(a.M, 1)
    b = ftstune.simulate_batch(p, R0=R0, threads=a.threads)
    engine = getattr(b, "engine", "thread pool (scalar rollout)")
    t = med(lambda: ftstune.simulate_batch(p, R0=R0, threads=a.threads), a.repeats)
    print(f"{p.source}, M = {a.M}, {p.steps} steps, threads {a.threads or 'all'}, medians of {a.repeats}:")
    print(f"  simulate_batch                  {t * 1e3:9.2f} ms  ({engine})")
    try:
        ts = med(lambda: ftstune.simulate_batch(p, R0=R0, threads=a.threads, simd=False), a.repeats)
        print(f"  simulate_batch(simd=False)      {ts * 1e3:9.2f} ms  (thread pool, scalar rollout)")
    except TypeError:
        pass

if __name__ == "__main__":
    main()
