#!/usr/bin/env bash
# The one-step search's cost (not a test): the seconds of
#   - `gamatr-env rollout --policy greedy-search` (8 episodes of 8 envs) on
#     the three scenarios, and
#   - `gamatr-train --algo ga-matr --iterations 40` with each residual base
#     (`train.residual=greedy-search`, `greedy-search:own`) on paper-2x8 and
#     paper-4x16, its collection time (the summed collect_s of the CSV),
# medians of --reps runs, each pinned to one core (GAMATR_BENCH_CPU,
# default the last). With --baseline DIR (the bin directory of another
# build) every row alternates the two builds and adds their ratio; the
# rollouts' mean_episode_reward_hex lines are compared first, which says
# whether both searches choose the same flights.
#
#   bench/search.sh [--baseline DIR] [--reps 3]
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${GAMATR_BIN:-build/bin}
cpu=${GAMATR_BENCH_CPU:-$(( $(nproc) - 1 ))}
baseline="" reps=3
while (($#)); do
  case $1 in
    --baseline) baseline=$2; shift 2 ;;
    --reps) reps=$2; shift 2 ;;
    *) echo "search.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
for b in "$bin" ${baseline:+"$baseline"}; do
  for t in gamatr-env gamatr-train; do
    [[ -x $b/$t ]] || { echo "search.sh: $b/$t is not executable" >&2; exit 2; }
  done
done
source bench/lib.sh  # median
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
rollout_args() { echo "rollout --scenario $1 --policy greedy-search --episodes 8 --envs 8 --seed 3"; }
rollout_s() {  # rollout_s DIR SCENARIO -> wall seconds
  local t0 t1
  t0=$(date +%s.%N)
  # shellcheck disable=SC2046
  taskset -c "$cpu" "$1/gamatr-env" $(rollout_args "$2") > /dev/null
  t1=$(date +%s.%N)
  awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.3f", b - a }'
}
collect_s() {  # collect_s DIR SCENARIO BASE -> summed collect_s of 40 iterations
  local csv="$work/train.csv"
  taskset -c "$cpu" env -u OPENBLAS_CORETYPE "$1/gamatr-train" --scenario "$2" --algo ga-matr \
    --iterations 40 --set train.residual="$3" --set train.init_vel_std=0.1 --csv "$csv" > /dev/null 2>&1
  awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == "collect_s") c = i }
           NR > 1 { s += $c } END { printf "%.3f", s }' "$csv"
}
if [[ -n $baseline ]]; then
  for s in paper-2x8 paper-3x9 paper-4x16; do
    # shellcheck disable=SC2046
    a=$("$baseline/gamatr-env" $(rollout_args $s) | grep '^mean_episode_reward_hex')
    # shellcheck disable=SC2046
    b=$("$bin/gamatr-env" $(rollout_args $s) | grep '^mean_episode_reward_hex')
    echo "greedy-search rollout [$s]: $([[ $a == "$b" ]] && echo same || echo DIFFERENT) ($b)"
  done
  printf '| case | baseline s | this s | baseline / this |\n|---|---|---|---|\n'
else
  printf '| case | s |\n|---|---|\n'
fi
rows=("rollout paper-2x8|rollout_s|paper-2x8"
      "rollout paper-3x9|rollout_s|paper-3x9"
      "rollout paper-4x16|rollout_s|paper-4x16"
      "collect paper-2x8 residual=greedy-search|collect_s|paper-2x8 greedy-search"
      "collect paper-2x8 residual=greedy-search:own|collect_s|paper-2x8 greedy-search:own"
      "collect paper-4x16 residual=greedy-search|collect_s|paper-4x16 greedy-search"
      "collect paper-4x16 residual=greedy-search:own|collect_s|paper-4x16 greedy-search:own")
for row in "${rows[@]}"; do
  IFS='|' read -r name fn args <<< "$row"
  this=() base=()
  for _ in $(seq "$reps"); do
    # shellcheck disable=SC2086
    [[ -n $baseline ]] && base+=("$($fn "$baseline" $args)")
    # shellcheck disable=SC2086
    this+=("$($fn "$bin" $args)")
  done
  t=$(printf '%s\n' "${this[@]}" | median)
  if [[ -n $baseline ]]; then
    b=$(printf '%s\n' "${base[@]}" | median)
    printf '| %s | %.2f | %.2f | %.2f |\n' "$name" "$b" "$t" "$(awk -v t="$t" -v b="$b" 'BEGIN { print b / t }')"
  else
    printf '| %s | %.2f |\n' "$name" "$t"
  fi
done
