#!/usr/bin/env python3
"""Load the paper problem, tune its discrete gains, and plot the tracking errors before and
after tuning to a PNG (matplotlib, Agg backend: no display needed).

    PYTHONPATH=build/python /usr/bin/python3 examples/tune_and_plot.py --out errors.png
"""
import argparse
import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import ftstune  # noqa: E402

SOURCE = Path(__file__).resolve().parents[1]


def errors(tr):
    """|b - b_d| (m) and the attitude error angle of eq (96) (rad) at every step."""
    return np.linalg.norm(tr.b - tr.b_d, axis=1), tr.att_err


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default=str(SOURCE / "problems" / "paper-helix-tune.toml"),
                    help="a problem with a [tune] section (default: the paper problem's)")
    ap.add_argument("--out", default="errors.png", help="PNG to write")
    ap.add_argument("--max-evals", type=int, default=200, help="tuning budget")
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()

    problem = ftstune.load(a.problem)
    before = ftstune.simulate(problem)
    result = ftstune.tune(problem, max_evals=a.max_evals, seed=a.seed)
    after = ftstune.simulate(result["tuned"])
    print(f"tuned {problem.source}: {result['evaluations']} evaluations, cost "
          f"{result['initial_cost']:.4g} -> {result['final_cost']:.4g} ({result['status']})")

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for tr, label in ((before, "paper's gains"), (after, "tuned")):
        pos, att = errors(tr)
        ax1.semilogy(tr.t, np.maximum(pos, 1e-16), label=label)
        ax2.semilogy(tr.t, np.maximum(att, 1e-16), label=label)
        print(f"{label}: final position error {pos[-1]:.3e} m, attitude error {att[-1]:.3e} rad")
    ax1.set_ylabel("|b - b_d| (m)")
    ax2.set_ylabel("attitude error (rad)")
    ax2.set_xlabel("t (s)")
    ax1.legend()
    ax1.set_title(f"{os.path.basename(problem.source)}, dt = {problem.get('scenario.dt')} s")
    fig.tight_layout()
    fig.savefig(a.out, dpi=100)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
