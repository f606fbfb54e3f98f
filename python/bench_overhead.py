#!/usr/bin/env python3
"""The Python overhead of ftstune.simulate on a problem (default: the paper problem): the
median wall time of simulate() against the median of the bare C++ rollout it runs
(ftstune._bench_rollout: the same rollout on a prepared workspace, nothing else).

    PYTHONPATH=build/python /usr/bin/python3 python/bench_overhead.py [--problem P] [--repeats N]

simulate() returns every array (read-only views into the run's rows) and a trajectory whose summary
(the run summary: noise floors, increments, settling; summary.json's content as a dict) is
made when first read: the overhead of simulate() is everything beyond the rollout until the
arrays are there; the second figure adds reading tr.summary against the C++ rollout + run
summary, the binding's overhead when everything is used.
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
    bare, summ, full, with_summary = [], [], [], []
    for _ in range(a.repeats):  # interleaved, so machine load affects all alike
        (r, rs), = ftstune._bench_rollout(p, scheme=a.scheme, repeats=1)
        bare.append(r)
        summ.append(rs)
        t0 = time.perf_counter()
        ftstune.simulate(p, scheme=a.scheme)
        full.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        ftstune.simulate(p, scheme=a.scheme).summary
        with_summary.append(time.perf_counter() - t0)
    mb, ms = statistics.median(bare), statistics.median(summ)
    mf, mw = statistics.median(full), statistics.median(with_summary)
    print(f"{p.source}, {a.scheme} scheme, {p.steps} steps, {a.repeats} repeats (medians):")
    print(f"  C++ rollout                     {mb * 1e3:8.3f} ms")
    print(f"  C++ rollout + run summary       {ms * 1e3:8.3f} ms   (summary.json's content, as `ftstune simulate`)")
    print(f"  ftstune.simulate                {mf * 1e3:8.3f} ms   (every array; the summary made when read)")
    print(f"  ftstune.simulate + .summary     {mw * 1e3:8.3f} ms")
    print(f"  overhead of simulate            {(mf - mb) * 1e3:8.3f} ms = {100 * (mf - mb) / mb:.1f} % of the rollout"
          " (target <= 10 %)")
    print(f"  overhead of simulate + summary  {(mw - ms) * 1e3:8.3f} ms = {100 * (mw - ms) / mb:.1f} % of the rollout"
          " (over the C++ rollout + run summary)")

if __name__ == "__main__":
    main()
