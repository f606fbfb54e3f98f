#!/usr/bin/env bash
# The campaign command end to end on 1 and 2 threads and on mpirun -np 1 and 2:
# median and minimum wall time and the CPU time of REPS runs each, in turn (so a burst of
# load from other processes hits every configuration alike), and the speed-ups. Not a test.
#   bench/campaign_scaling.sh [FTSTUNE] [PROBLEM] [SAMPLES] [REPS]
# defaults: build/ftstune problems/paper-helix-campaign.toml 10000 5. Without the figures (gnuplot
# is kept off the command's PATH); fsync off.
set -euo pipefail
cd "$(dirname "$0")/.."
ft=$(realpath "${1:-build/ftstune}") problem=${2:-problems/paper-helix-campaign.toml} samples=${3:-10000} reps=${4:-5}
export OMPI_ALLOW_RUN_AS_ROOT=${OMPI_ALLOW_RUN_AS_ROOT:-1} OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=${OMPI_ALLOW_RUN_AS_ROOT_CONFIRM:-1}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
configs=("threads 1" "threads 2")
command -v mpirun > /dev/null 2>&1 && configs+=("mpirun 1" "mpirun 2")
run() {  # run KIND N -> "wall cpu" (s)
  local kind=$1 n=$2 out=$work/run
  rm -rf "$out"
  # gnuplot kept off PATH: the images (about 0.6 s, fixed) are not the campaign's scaling
  local cmd=(env PATH="$work/no-gnuplot" "$ft" campaign "$problem" --samples "$samples" --no-fsync --no-progress --out "$out")
  if [[ $kind == threads ]]; then cmd+=(--threads "$n"); else cmd=(mpirun --oversubscribe -np "$n" "${cmd[@]}"); fi
  /usr/bin/time -f "%e %U %S" -o "$work/time" "${cmd[@]}" > /dev/null 2> "$work/err" || { cat "$work/err" >&2; return 1; }
  awk '{print $1, $2 + $3}' "$work/time"
}
declare -A walls cpus
echo "campaign_scaling: $problem, $samples samples, $reps reps, $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
for ((r = 0; r < reps; ++r)); do
  for c in "${configs[@]}"; do
    read -r w u < <(run $c)
    walls[$c]+="$w " cpus[$c]+="$u "
  done
done
stat() { tr ' ' '\n' <<< "$1" | grep . | sort -g | awk '{a[NR]=$1} END {printf "%.3f %.3f\n", a[int((NR+1)/2)], a[1]}'; }
declare -A med
for c in "${configs[@]}"; do
  read -r m lo < <(stat "${walls[$c]}")
  read -r cm clo < <(stat "${cpus[$c]}")
  med[$c]=$m
  printf "  %-10s wall median %s s (min %s; all: %s) CPU median %s s, %.0f samples/s\n" "$c" "$m" "$lo" "${walls[$c]% }" "$cm" \
    "$(awk -v n="$samples" -v t="$m" 'BEGIN {print n / t}')"
done
ratio() { awk -v a="${med[$1]}" -v b="${med[$2]}" 'BEGIN {printf "%.2f", a / b}'; }
echo "  speed-up 2 threads vs 1: $(ratio "threads 1" "threads 2")x (medians)"
[[ -n ${med[mpirun 2]:-} ]] && echo "  speed-up mpirun -np 2 vs -np 1: $(ratio "mpirun 1" "mpirun 2")x; -np 1 vs 1 thread: $(ratio "threads 1" "mpirun 1")x"
echo "  load after: $(cut -d' ' -f1-3 /proc/loadavg)"
