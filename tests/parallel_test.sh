#!/usr/bin/env bash
# falsify, tolerance and certify on the shared executor (exec/): stdout and the output file
# of a run on 1 thread, byte for byte against 2 threads and against mpirun --oversubscribe -np 2
# (certify: apart from its timing line and the JSON's top-level seconds, boxes_per_second and
# threads).
#   parallel_test.sh CASE FTSTUNE SOURCE_DIR WORK_DIR [MPIRUN]
# CASE: falsify_threads | falsify_mpi | tolerance_threads | tolerance_mpi | tolerance_lost (rank 1
# hangs after its first result: exit 3 within the rank timeout, naming rank 1, no file written) |
# certify_threads | certify_mpi.
# Exit 77 (ctest: skipped) for the MPI cases when mpirun is absent or ftstune has no MPI.
set -euo pipefail
case_name=$1 ft=$2 src=$3 work=$4 mpirun=${5:-mpirun}
P=$src/problems/paper-helix.toml
fail() { echo "FAIL: $*" >&2; exit 1; }
d=$work/$case_name
rm -rf "$d"
mkdir -p "$d"

cmd=${case_name%_*} how=${case_name#*_}
if [[ $how == lost ]]; then
  command -v "$mpirun" > /dev/null 2>&1 || { echo "SKIP: no mpirun" >&2; exit 77; }
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
  t0=$(date +%s)
  set +e
  FTSTUNE_TEST_RANK_FAULT=1:hang:1 timeout -k 5 60 "$mpirun" --oversubscribe -np 2 "$ft" tolerance "$P" \
    --set discrete.kl=0.5 --set 'scenario.study=[[0.05, 25.0]]' --dt 0.05 --tf 25 --s-max 0.1 --psi-max 0.5 \
    --random-runs 2 --initial-conditions 2 --rank-timeout 2 --json "$d/lost.json" > "$d/lost.out" 2> "$d/lost.err"
  rc=$?
  set -e
  t1=$(date +%s)
  if grep -q "built without MPI" "$d/lost.err"; then echo "SKIP: ftstune built without MPI" >&2; exit 77; fi
  cat "$d/lost.err" >&2
  [[ $rc == 3 ]] || fail "a lost rank must end tolerance with exit 3 (got $rc after $((t1 - t0)) s)"
  (( t1 - t0 <= 30 )) || fail "the lost rank took $((t1 - t0)) s to end the job"
  grep -q "error: rank 1 (pid" "$d/lost.err" || fail "stderr does not name rank 1"
  [[ ! -e $d/lost.json ]] || fail "tolerance wrote its JSON after losing a rank"
  echo "ok: $case_name (exit 3 after $((t1 - t0)) s)"
  exit 0
fi
case $cmd in
  falsify)
    # budget 60: the search (48 global + 12 polish) beside 15 baseline tasks
    args=(falsify "$P" --set discrete.kl=0.5 --tf 1 --objective final_error --budget 60 --seed 3)
    out_opt=--out ext=toml
    ;;
  tolerance)
    # one (dt, T), 26 + 2 + 12 bisections from 2 initial conditions
    args=(tolerance "$P" --set discrete.kl=0.5 --set 'scenario.study=[[0.05, 25.0]]' --dt 0.05 --tf 25 --s-max 0.1
      --psi-max 0.5 --random-runs 2 --initial-conditions 2)
    out_opt=--json ext=json
    ;;
  certify)
    # kl = 0.01: refuted boxes and counterexamples beside certified ones; 3000 boxes over ~12
    # rounds of the frontier, 2000 sample points
    args=(certify "$src/problems/hover-attitude-certify.toml" --set discrete.kl=0.01 --set certify.max_boxes=3000
      --set certify.samples=2000)
    out_opt=--json ext=json
    ;;
  *) fail "unknown case $case_name" ;;
esac

"$ft" "${args[@]}" --threads 1 "$out_opt" "$d/ref.$ext" > "$d/ref.out"
[[ -s $d/ref.$ext ]] || fail "the 1-thread run wrote no $ext"
if [[ $cmd == tolerance ]]; then
  grep -q "bound violated\|bound holds" "$d/ref.out" || fail "no bisection ran (the undisturbed loop must enter N)"
fi
if [[ $cmd == certify ]]; then
  grep -q '"verdict": "certified"' "$d/ref.json" || fail "no certified box"
  grep -q '"verdict": "refuted"' "$d/ref.json" || fail "no refuted box"
  grep -q '"dV_enclosure"' "$d/ref.json" || fail "no counterexample"
fi
case $how in
  threads)
    "$ft" "${args[@]}" --threads 2 "$out_opt" "$d/run.$ext" > "$d/run.out"
    ;;
  mpi)
    command -v "$mpirun" > /dev/null 2>&1 || { echo "SKIP: no mpirun" >&2; exit 77; }
    "$ft" "$cmd" --help | grep -q -- "--mpi" || fail "$cmd has no --mpi option"
    export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
    set +e
    timeout -s KILL 120 "$mpirun" --oversubscribe -np 2 "$ft" "${args[@]}" "$out_opt" "$d/run.$ext" \
      > "$d/run.out" 2> "$d/run.err"
    rc=$?
    set -e
    if grep -q "built without MPI" "$d/run.err"; then echo "SKIP: ftstune built without MPI" >&2; exit 77; fi
    [[ $rc == 0 ]] || { cat "$d/run.err" >&2; fail "mpirun -np 2 exited $rc"; }
    grep -q "mpi: 2 rank" "$d/run.err" || fail "not an MPI run of 2 ranks"
    ;;
  *) fail "unknown case $case_name" ;;
esac
# the output file's name is printed: make it the reference's before comparing
sed -i "s|$d/run.$ext|$d/ref.$ext|" "$d/run.out"
if [[ $cmd == certify ]]; then
  # timing: the line "N boxes in T s (R boxes/s, how), ..." and the JSON's seconds,
  # boxes_per_second and threads (top level, one per line in the 2-space indented JSON)
  for f in ref run; do
    grep -q " boxes in .* s (.* boxes/s, " "$d/$f.out" || fail "no timing line in $f.out"
    sed -i 's/ boxes in .* s (.* boxes\/s, .*), max depth / boxes in (timing), max depth /' "$d/$f.out"
    grep -Ev '^  "(seconds|boxes_per_second|threads)": ' "$d/$f.json" > "$d/$f.json.tmp"
    [[ $(($(wc -l < "$d/$f.json") - $(wc -l < "$d/$f.json.tmp"))) == 3 ]] || fail "$f.json: not 3 timing keys"
    mv "$d/$f.json.tmp" "$d/$f.json"
  done
fi
cmp "$d/ref.out" "$d/run.out" || { diff "$d/ref.out" "$d/run.out" >&2; fail "stdout differs ($how)"; }
cmp "$d/ref.$ext" "$d/run.$ext" || fail "$d/run.$ext differs from the 1-thread run ($how)"
[[ $(grep -c "^ftstune" "$d/run.out") == 1 ]] || fail "the header was printed more than once (a rank other than 0 wrote)"
echo "ok: $case_name ($(wc -c < "$d/ref.$ext") bytes of $ext and $(wc -l < "$d/ref.out") lines of stdout identical)"
