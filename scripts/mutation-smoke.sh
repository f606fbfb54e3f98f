#!/usr/bin/env bash
# Mutation smoke run of the Catch2 suite: applies each mutant of scripts/mutants.txt, one at a
# time, to a scratch copy of the tracked tree, rebuilds ftstune_tests (ccache, -O1), runs it and
# prints `killed K of N` with the survivors named. Not in CI (it takes many minutes); run it
# before you stop on a change to src/, verify/ or campaign/ and record the result in
# docs/testing.md. Usage:
#   scripts/mutation-smoke.sh [--scratch DIR] [--only NAME[,NAME...]] [--list] [--timeout S]
#                             [--mutants FILE] [--jobs N]
# (--scratch defaults to $FTSTUNE_MUTATION_DIR, else /tmp/ftstune-mutation)
# Exit status: 0 when every mutant is killed, 1 when one survives or does not compile, 2 on
# a usage or setup error (the unmutated suite must pass first).
set -euo pipefail

py=/usr/bin/python3
[ -x "$py" ] || py=python3
exec "$py" "$(dirname "$0")/mutation_smoke.py" "$@"
