#!/usr/bin/env bash
# The main job: install what is missing, build, and reproduce the paper's study on the
# built-in default problem (problems/paper-helix.toml). Results go to results/: report.md,
# figures/ (PNG, SVG and the gnuplot scripts), data/ (the CSV behind every figure),
# runs/ (every run's trajectory.csv and summary.json) and reproduce.json.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
mkdir -p results
build/ftstune reproduce problems/paper-helix.toml --out results --json results/reproduce.json "$@"
