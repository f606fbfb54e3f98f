#!/usr/bin/env bash
# The controller as a library (issue 26): stepping it along trajectories `ftstune simulate` wrote
# reproduces their f and tau columns bit for bit, through the C ABI (replay_c) and the C++ API
# (replay_cpp): the paper problem (discrete, predictive desired attitude), the lagged desired
# attitude, the continuous scheme (both desired-rate modes), a vehicle with actuator limits and a
# heading (quad-1kg-lemniscate) and a minimum-snap mission (waypoints-survey).
#   embed_replay_test.sh FTSTUNE REPLAY_C REPLAY_CPP SOURCE_DIR
set -euo pipefail
FT=$1 RC=$2 RCPP=$3 SRC=$4
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

# a copy of a problem with one more [options] key (the C ABI opens a file, no overrides)
with_option() {  # SRC_FILE KEY VALUE OUT
  if grep -q "^$2 *=" "$1"; then
    sed "s|^$2 *=.*|$2 = $3|" "$1" >"$4"
  elif grep -q '^\[options\]' "$1"; then
    sed "s|^\[options\]|[options]\n$2 = $3|" "$1" >"$4"
  else
    { cat "$1"; printf '\n[options]\n%s = %s\n' "$2" "$3"; } >"$4"
  fi
}

replay() {  # NAME PROBLEM SIMULATE_ARGS...  (the C ABI and the C++ API, discrete scheme)
  local name=$1 problem=$2; shift 2
  "$FT" simulate "$problem" --out "$T/$name" "$@" >/dev/null 2>&1 || fail "$name: simulate failed"
  grep -q '"status": "ok"' "$T/$name/summary.json" || fail "$name: the simulation did not complete"
  "$RC" "$problem" "$T/$name/trajectory.csv" || fail "$name: the C ABI"
  "$RCPP" "$problem" "$T/$name/trajectory.csv" || fail "$name: the C++ API"
}

replay paper "$SRC/problems/paper-helix.toml"
with_option "$SRC/problems/paper-helix.toml" desired_attitude '"lagged"' "$T/lagged.toml"
replay lagged "$T/lagged.toml"
replay tuned "$SRC/problems/paper-helix-tuned.toml" --tf 3
cp "$SRC/problems/quad-1kg-lemniscate.toml" "$T/"
replay lemniscate "$T/quad-1kg-lemniscate.toml"
replay survey "$SRC/problems/waypoints-survey.toml" --tf 6
# the continuous scheme: predictive and backward-difference desired rates (C++: the scheme is
# an argument of its constructor)
"$FT" simulate "$SRC/problems/paper-helix.toml" --scheme continuous --out "$T/ct" >/dev/null 2>&1 || fail "ct: simulate"
"$RCPP" "$SRC/problems/paper-helix.toml" "$T/ct/trajectory.csv" continuous || fail "ct: the C++ API"
"$FT" simulate "$SRC/problems/paper-helix.toml" --scheme continuous --set options.desired_rates=backward \
  --out "$T/ctb" >/dev/null 2>&1 || fail "ctb: simulate"
"$RCPP" "$SRC/problems/paper-helix.toml" "$T/ctb/trajectory.csv" continuous options.desired_rates=backward ||
  fail "ctb: the C++ API"
# the replay can fail: a trajectory of other gains differs (the test is not vacuous)
if "$RCPP" "$SRC/problems/paper-helix.toml" "$T/paper/trajectory.csv" discrete discrete.kl=0.02 2>/dev/null; then
  fail "a trajectory of kl = 0.01 replayed with kl = 0.02 matched"
fi
echo "embed replay: all bit for bit"
