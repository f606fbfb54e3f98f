#!/usr/bin/env bash
# The main job: install what is missing, build, and reproduce the paper's study on the
# built-in default problem (problems/paper-helix.toml). Results go to results/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
mkdir -p results
build/ftstune reproduce problems/paper-helix.toml --out results/reproduce --json results/reproduce.json "$@"
