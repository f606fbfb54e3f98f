#!/usr/bin/env bash
# ftstune campaign end to end: one reference run (1 thread), and each case compares
# the whole directory byte for byte with it (diff -r): 2 threads, the scalar rollout instead of
# the SIMD lanes (--no-simd), 2 shards merged, a run killed
# (SIGKILL) or interrupted (SIGINT) part-way and resumed, mpirun -np 2 and -np 3. Also: the
# worst samples replay with simulate, summary.json agrees with samples.csv and an independent
# Clopper–Pearson bisection, bad input is exit 2 with one line.
#   campaign_test.sh CASE FTSTUNE SOURCE_DIR WORK_DIR [MPIRUN]
# Exit 77 (ctest: skipped) for the MPI cases when mpirun is absent.
set -euo pipefail
case_name=$1 ft=$2 src=$3 work=$4 mpirun=${5:-mpirun}
problem=$src/problems/paper-helix-campaign.toml
ref=$work/ref
# FTSTUNE_CAMPAIGN_TEST_SAMPLES: fewer samples for a slow build only (CI's sanitizer stage, where
# 1000 samples are 5 blocks of ~5 s and an interruption lands part-way; an optimised build flies
# 1000 before the resume cases can interrupt them, and those cases then fail)
n_samples=${FTSTUNE_CAMPAIGN_TEST_SAMPLES:-3000}
if ! [[ $n_samples =~ ^[0-9]+$ && $n_samples -ge 1000 ]]; then
  echo "FAIL: FTSTUNE_CAMPAIGN_TEST_SAMPLES must be an integer >= 1000 (got '$n_samples')" >&2
  exit 1
fi
common=(--samples "$n_samples" --seed 11 --set campaign.block_size=200 --no-progress)
fail() { echo "FAIL: $*" >&2; exit 1; }
same() { diff -r "$ref" "$1" > "$work/$case_name.diff" || fail "$1 differs from the reference (see $work/$case_name.diff)"; }
mkdir -p "$work"
if [[ $case_name != ref && ! -f $ref/summary.json ]]; then fail "no reference run in $ref"; fi
d=$work/$case_name
rm -rf "$d" "$d".*

case $case_name in
  ref)
    rm -rf "$ref"
    "$ft" campaign "$problem" "${common[@]}" --threads 1 --out "$ref" > "$work/ref.out"
    grep -q "$n_samples samples, [0-9]* failed; failure probability" "$work/ref.out" || fail "no summary line"
    [[ $(wc -l < "$ref/samples.csv") == $((n_samples + 1)) ]] || fail "samples.csv must have $((n_samples + 1)) lines"
    ;;
  threads2)
    "$ft" campaign "$problem" "${common[@]}" --threads 2 --out "$d" > /dev/null
    same "$d"
    ;;
  no_simd)  # the reference flew its samples in SIMD lanes; the scalar rollout writes the same bytes
    grep -q "SIMD lanes: [0-9]" "$work/ref.out" || fail "the reference run did not fly in SIMD lanes"
    "$ft" campaign "$problem" "${common[@]}" --threads 2 --no-simd --out "$d" > "$work/no_simd.out"
    grep -q "scalar rollouts" "$work/no_simd.out" || fail "--no-simd did not fly scalar rollouts"
    same "$d"
    ;;
  shards)
    "$ft" campaign "$problem" "${common[@]}" --threads 2 --shard 1/2 --out "$d.1" > /dev/null
    "$ft" campaign "$problem" "${common[@]}" --threads 1 --shard 0/2 --out "$d.0" > "$work/shard0.out"
    grep -q "shard 0/2 complete" "$work/shard0.out" || fail "shard 0/2 did not say it is complete"
    [[ ! -e $d.0/samples.csv ]] || fail "a shard must not write samples.csv"
    set +e
    "$ft" merge "$d.1" --out "$d.bad" > /dev/null 2> "$work/merge-bad.err"
    rc=$?
    set -e
    [[ $rc == 2 ]] || fail "merging one shard of two must exit 2 (got $rc)"
    [[ ! -e $d.bad/samples.csv ]] || fail "a refused merge wrote samples.csv"
    "$ft" merge "$d.1" "$d.0" --out "$d" > /dev/null
    same "$d"
    ;;
  resume_kill | resume_sigint)
    sig=KILL
    [[ $case_name == resume_sigint ]] && sig=INT
    # two interruptions at fixed-seed random times, then a resume on another thread count
    RANDOM=13
    for attempt in 1 2; do
      "$ft" campaign "$problem" "${common[@]}" --threads 1 --resume --manifest-interval 0 --out "$d" > /dev/null \
        2> "$work/$case_name.err" &
      pid=$!
      # wait until the manifest lists a block more than before, then a random 0-0.3 s more; when
      # every block is already done the run is drawing its figures (before the manifest may say
      # complete), and the interrupt lands there
      before=$(grep -c "^block " "$d/manifest.txt" 2> /dev/null || true)
      total=$(grep -c "^block " "$ref/manifest.txt")
      for _ in $(seq 400); do
        now=$(grep -c "^block " "$d/manifest.txt" 2> /dev/null || true)
        (( ${now:-0} > ${before:-0} || ${before:-0} >= total )) && break
        sleep 0.05
      done
      sleep "0.$((RANDOM % 4))"
      kill -s "$sig" "$pid" 2> /dev/null || true
      set +e
      wait "$pid"
      rc=$?
      set -e
      echo "attempt $attempt: exit $rc" >&2
      if [[ $rc == 0 ]]; then fail "the run finished before it was interrupted (make it longer)"; fi
      if [[ $sig == INT ]]; then
        [[ $rc == 130 ]] || fail "SIGINT must exit 130 (got $rc)"
        grep -q "continue with --resume" "$work/$case_name.err" || fail "no resume hint after SIGINT"
      fi
      grep -q "state partial" "$d/manifest.txt" 2> /dev/null || [[ ! -e $d/manifest.txt ]] || fail "manifest not partial"
    done
    [[ ! -e $d/samples.csv ]] || fail "an interrupted run wrote samples.csv"
    ls "$d/blocks/"*.bin > /dev/null 2>&1 || fail "the interrupted runs left no blocks (nothing to resume)"
    # what a SIGKILL during a block's write leaves: the resume removes it (same "$d" below compares)
    echo partial > "$d/blocks/block-00000000.bin.tmp-424242"
    "$ft" campaign "$problem" "${common[@]}" --threads 2 --resume --out "$d" > "$work/$case_name.out"
    kept=$(sed -n 's/.*computed now, \([0-9]*\) kept from before/\1/p' "$work/$case_name.out")
    [[ -n $kept && $kept -gt 0 ]] || fail "the resume kept no samples from the interrupted runs"
    echo "resume kept $kept samples" >&2
    same "$d"
    ;;
  mpi_np2 | mpi_np3)
    command -v "$mpirun" > /dev/null 2>&1 || { echo "SKIP: no mpirun" >&2; exit 77; }
    "$ft" campaign --help | grep -q -- "--mpi" || fail "no --mpi option"
    np=${case_name#mpi_np}
    export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
    set +e
    timeout -s KILL 120 "$mpirun" --oversubscribe -np "$np" "$ft" campaign "$problem" "${common[@]}" --out "$d" \
      > "$work/$case_name.out" 2> "$work/$case_name.err"
    rc=$?
    set -e
    if grep -q "built without MPI" "$work/$case_name.err"; then echo "SKIP: ftstune built without MPI" >&2; exit 77; fi
    [[ $rc == 0 ]] || { cat "$work/$case_name.err" >&2; fail "mpirun -np $np exited $rc"; }
    grep -q "mpi: $np rank" "$work/$case_name.out" || fail "not an MPI run of $np ranks"
    same "$d"
    ;;
  figures)
    # the images of the reference run (gnuplot on PATH): a PNG (and an SVG) beside each script,
    # one per failure axis and the two CDFs; without gnuplot: a note on stderr, the data and scripts
    if command -v gnuplot > /dev/null 2>&1; then
      names=(cdf_final_position_error cdf_settling_time)
      for f in "$ref"/figures/data/failures_*.csv; do names+=("$(basename "${f%.csv}")"); done
      (( ${#names[@]} >= 4 )) || fail "expected failure data over several axes (got ${#names[@]} figures)"
      printf '%s\n' "${names[@]}" | grep -qx failures_attitude_angle || fail "no failures over the attitude angle"
      for n in "${names[@]}"; do
        png=$ref/figures/$n.png
        [[ -s $png ]] || fail "$png is missing or empty"
        [[ $(head -c 8 "$png" | od -An -tx1 | tr -d ' \n') == 89504e470d0a1a0a ]] || fail "$png is not a PNG file"
        (( $(stat -c %s "$png") > 5000 )) || fail "$png is suspiciously small (nothing drawn?)"
        [[ -s $ref/figures/$n.svg ]] || fail "$ref/figures/$n.svg is missing or empty"
        [[ ! -e $ref/figures/$n.log ]] || fail "gnuplot failed on $n: $(cat "$ref/figures/$n.log")"
      done
      echo "figures: ${#names[@]} PNG files" >&2
    fi
    mkdir -p "$d.nopath"
    PATH=$d.nopath "$ft" campaign "$problem" --samples 200 --seed 11 --no-progress --threads 1 --out "$d" \
      > /dev/null 2> "$work/figures-nognuplot.err"
    grep -q "gnuplot not found" "$work/figures-nognuplot.err" || fail "without gnuplot the campaign must say so on stderr"
    [[ -s $d/figures/data/cdf.csv && -s $d/figures/cdf_settling_time.gp ]] || fail "without gnuplot: no data or scripts"
    ! ls "$d"/figures/*.png > /dev/null 2>&1 || fail "without gnuplot there must be no PNG"
    ;;
  mpi_rank_exit | mpi_rank_kill | mpi_rank_hang)
    # a rank that ends (std::_Exit(1) after its 20th result), crashes (SIGKILL there) or hangs
    # (silent after it) mid-run: a non-zero exit within a bounded time naming rank 1 — Open MPI's
    # runtime ends the job itself when a rank exits ("process rank 1 ... exited on signal 9", or
    # "Process name: [[job,1],1]" for an exit code: vpid 1 is rank 1); a hang is our rank timeout
    # ("rank 1 (pid P on H) has sent nothing for 3.0 s"). Then --resume equals the reference.
    command -v "$mpirun" > /dev/null 2>&1 || { echo "SKIP: no mpirun" >&2; exit 77; }
    fault=${case_name#mpi_rank_}
    export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
    t0=$(date +%s)
    set +e
    FTSTUNE_TEST_RANK_FAULT=1:$fault:20 timeout -k 5 90 "$mpirun" --oversubscribe -np 2 "$ft" campaign "$problem" \
      "${common[@]}" --rank-timeout 3 --manifest-interval 0 --out "$d" > "$work/$case_name.out" 2> "$work/$case_name.err"
    rc=$?
    set -e
    t1=$(date +%s)
    if grep -q "built without MPI" "$work/$case_name.err"; then echo "SKIP: ftstune built without MPI" >&2; exit 77; fi
    echo "exit $rc after $((t1 - t0)) s; stderr:" >&2
    cat "$work/$case_name.err" >&2
    [[ $rc != 0 ]] || fail "a run that lost rank 1 exited 0"
    [[ $rc != 124 && $rc != 137 || $fault == kill ]] || fail "the run hung until the test's timeout ended it"
    (( t1 - t0 <= 60 )) || fail "a lost rank took $((t1 - t0)) s to end the job"
    grep -q "rank 1 \|Process name: \[\[[0-9]*,[0-9]*\],1\]" "$work/$case_name.err" || fail "stderr does not name rank 1"
    [[ ! -e $d/samples.csv ]] || fail "a run that lost a rank wrote samples.csv"
    "$ft" campaign "$problem" "${common[@]}" --threads 2 --resume --out "$d" > "$work/$case_name.resume.out"
    kept=$(sed -n 's/.*computed now, \([0-9]*\) kept from before/\1/p' "$work/$case_name.resume.out")
    [[ -n $kept && $kept -gt 0 ]] || fail "the resume kept no samples from the run that lost a rank"
    echo "resume kept $kept samples" >&2
    same "$d"
    ;;
  checks)
    # summary.json against samples.csv, and the Clopper–Pearson bounds by bisection on the binomial tails
    python3 - "$ref" "$n_samples" << 'EOF'
import csv, json, math, sys
d, n_samples = sys.argv[1], int(sys.argv[2])
rows = list(csv.DictReader(open(d + "/samples.csv")))
s = json.load(open(d + "/summary.json"))
n, k = len(rows), sum(r["pass"] == "0" for r in rows)
assert s["samples"] == n == n_samples, (s["samples"], n, n_samples)
assert s["failures"]["overall"] == k, (s["failures"]["overall"], k)
assert 0 < k < n, "the reference campaign should have some failures and some passes"
for c in ["completed", "tracked", "attitude_to_identity"]:
    assert s["failures"][c] == sum(r[c] == "0" for r in rows), c
assert [int(r["index"]) for r in rows] == list(range(n))
def tail(lo_hi, p):
    lc = lambda j: math.lgamma(n + 1) - math.lgamma(j + 1) - math.lgamma(n - j + 1)
    return sum(math.exp(lc(j) + j * math.log(p) + (n - j) * math.log1p(-p))
               for j in (range(k, n + 1) if lo_hi else range(0, k + 1)))
def bis(f):
    lo, hi = 0.0, 1.0
    for _ in range(100):
        m = (lo + hi) / 2
        lo, hi = (lo, m) if f(m) else (m, hi)
    return (lo + hi) / 2
lower = bis(lambda p: tail(True, p) >= 0.025)
upper = bis(lambda p: tail(False, p) <= 0.025)
fp = s["failure_probability"]
assert fp["confidence"] == 0.95 and fp["estimate"] == k / n
assert abs(fp["lower"] - lower) < 1e-9 * lower, (fp["lower"], lower)
assert abs(fp["upper"] - upper) < 1e-9 * upper, (fp["upper"], upper)
print("summary ok:", k, "of", n, "failed, CP", lower, upper)
EOF
    # the worst sample replays with simulate to the numbers of its row
    worst=$(ls "$ref"/worst/rank-01-sample-*.toml)
    index=${worst##*-sample-}
    index=${index%.toml}
    "$ft" simulate "$worst" --out "$d.sim" > /dev/null || true
    python3 - "$ref/samples.csv" "$index" "$d.sim/summary.json" << 'EOF'
import csv, json, sys
row = list(csv.DictReader(open(sys.argv[1])))[int(sys.argv[2])]
sim = json.load(open(sys.argv[3]))
for k in ["final_position_error", "final_attitude_error", "dV_max"]:
    assert float(row[k]) == float(sim[k]), (k, row[k], sim[k])
assert row["status"] == sim["status"], (row["status"], sim["status"])
print("replay ok: sample", sys.argv[2], row["final_position_error"])
EOF
    # bad input: exit 2, one line naming the problem
    set +e
    "$ft" campaign "$src/problems/paper-helix.toml" --out "$d.none" 2> "$work/nocampaign.err"
    rc=$?
    "$ft" campaign "$problem" --shard 2/2 --out "$d.shard" 2> "$work/badshard.err"
    rc2=$?
    "$ft" campaign "$problem" --set campaign.confidence=1.5 --out "$d.conf" 2> "$work/badconf.err"
    rc3=$?
    set -e
    [[ $rc == 2 && $(wc -l < "$work/nocampaign.err") == 1 ]] && grep -q "no \[campaign\] section" "$work/nocampaign.err" ||
      fail "a problem without [campaign] must be exit 2 with one line"
    [[ $rc2 == 2 ]] && grep -q -- "--shard" "$work/badshard.err" || fail "--shard 2/2 must be exit 2 naming --shard"
    [[ $rc3 == 2 ]] && grep -q "confidence" "$work/badconf.err" || fail "confidence 1.5 must be exit 2 naming it"
    [[ ! -e $d.none && ! -e $d.shard && ! -e $d.conf ]] || fail "bad input created an output directory"
    # a finished campaign resumed computes nothing and keeps the bytes; a fresh run into it is refused
    cp -r "$ref" "$d.again"
    "$ft" campaign "$problem" "${common[@]}" --resume --out "$d.again" > /dev/null
    diff -r "$ref" "$d.again" > /dev/null || fail "resuming a complete campaign changed it"
    set +e
    "$ft" campaign "$problem" "${common[@]}" --out "$d.again" > /dev/null 2>&1
    rc=$?
    "$ft" campaign "$problem" "${common[@]}" --seed 12 --resume --out "$d.again" > /dev/null 2> "$work/otherseed.err"
    rc2=$?
    set -e
    [[ $rc == 2 ]] || fail "a fresh run into an existing campaign must be refused with 2 (got $rc)"
    [[ $rc2 == 2 ]] && grep -q seed "$work/otherseed.err" || fail "resuming with another seed must be refused naming seed"
    ;;
  *) fail "unknown case $case_name" ;;
esac
echo "ok: $case_name"
