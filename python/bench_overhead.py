#!/usr/bin/env python3
"""The Python overhead of ftstune.simulate on a problem (default: the paper problem): the
median wall time of simulate() against the median of the bare C++ rollout it runs
(ftstune._bench_rollout: the same rollout on a prepared workspace, nothing else).

    PYTHONPATH=build/python /usr/bin/python3 python/bench_overhead.py [--problem P] [--repeats N]

The overhead includes everything simulate does beyond the rollout: preparing the
workspace, the run summary and summary.json's content as a dict (as `ftstune simulate`),
and copying every column into numpy arrays.
"""
import argparse
import statistics
import time

import ftstune


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--problem", default=None)
    ap.add_argument("--scheme", default="discrete")
    ap.add_argument("--repeats", type=int, default=100)
    a = ap.parse_args()
    p = ftstune.load(a.problem)
    ftstune.simulate(p, scheme=a.scheme)  # warm up
    bare, summ, full = [], [], []
    for _ in range(a.repeats):  # interleaved, so machine load affects all alike
        (r, rs), = ftstune._bench_rollout(p, scheme=a.scheme, repeats=1)
        bare.append(r)
        summ.append(rs)
        t0 = time.perf_counter()
        ftstune.simulate(p, scheme=a.scheme)
        full.append(time.perf_counter() - t0)
    mb, ms, mf = statistics.median(bare), statistics.median(summ), statistics.median(full)
    print(f"{p.source}, {a.scheme} scheme, {p.steps} steps, {a.repeats} repeats (medians):")
    print(f"  C++ rollout                     {mb * 1e3:8.3f} ms")
    print(f"  C++ rollout + run summary       {ms * 1e3:8.3f} ms   (what simulate computes besides arrays)")
    print(f"  ftstune.simulate                {mf * 1e3:8.3f} ms")
    print(f"  overhead over the rollout       {(mf - mb) * 1e3:8.3f} ms = {100 * (mf - mb) / mb:.1f} % (target <= 10 %)")
    print(f"  Python binding overhead         {(mf - ms) * 1e3:8.3f} ms = {100 * (mf - ms) / mb:.1f} % of the rollout"
          " (arrays, argument parsing, GIL)")


if __name__ == "__main__":
    main()
