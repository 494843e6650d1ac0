#!/usr/bin/env bash
# Training across an impaired network (benchmark, not a test): the three
# hosts of tests/netns_lib.sh, host 2's link impaired in turn (see
# tests/netfault_test.sh), each run ITERATIONS iterations of 20-step
# windows. Per repetition every impairment runs once, with the unimpaired
# run first in odd repetitions and last in even ones; REPS (3)
# repetitions; medians of the lockstep step latency (collection time / 20
# steps) and of env-steps/s, and their ratio to the unimpaired run's.
# --cyclone-timing-defaults runs with deploy/cyclonedds-lan.xml less its
# HeartbeatInterval and NackDelay (Cyclone's defaults), for comparison.
# Needs root.
#   bench/netfault.sh [--reps 3] [--iterations 12] [--cyclone-timing-defaults]
set -u
cd "$(dirname "$0")/.."
here=$(pwd)
BIN=${GAMATR_BIN:-$here/build/bin}
reps=3 ITERATIONS=12 timing=repo
while (($#)); do
  case $1 in
    --reps) reps=$2; shift 2 ;;
    --iterations) ITERATIONS=$2; shift 2 ;;
    --cyclone-timing-defaults) timing=defaults; shift ;;
    *) echo "netfault.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
source bench/lib.sh  # median
work=$(mktemp -d /tmp/gamatr-netfault-bench-XXXX)
fail() { echo "netfault.sh: $*" >&2; exit 1; }
. tests/netns_lib.sh
trap 'netns_cleanup; rm -rf "$work"' EXIT
if [[ $timing == defaults ]]; then
  grep -v -e '<HeartbeatInterval' -e '<NackDelay>' deploy/cyclonedds-lan.xml > "$work/lan.xml"
  export NETNS_DDS_XML="$work/lan.xml"
fi
netns_setup "nb$$"
R=20
SETS=(--set T_max=100 --set "train.rollout_steps=$R" --set train.actor_hidden=32
      --set train.critic_hidden=32 --set train.embed=16)
specs=(none:0: loss1:1: loss5:5: rate20:0:20mbit loss5_rate20:5:20mbit)
declare -A ms sps
for ((r = 1; r <= reps; ++r)); do
  order=("${specs[@]}")
  if ((r % 2 == 0)); then order=("${specs[@]:1}" "${specs[0]}"); fi
  for spec in "${order[@]}"; do
    IFS=: read -r name loss rate <<< "$spec"
    netns_heal
    netns_impair "$loss" "$rate"
    netns_train "${name}_$r" "$ITERATIONS" 600 "${SETS[@]}"
    netns_heal
    ms[$name]+="$(netns_step_ms "${name}_$r" "$R") " sps[$name]+="$(netns_samples_per_s "${name}_$r") "
  done
done
med() { printf '%s\n' $1 | median; }
base_ms=$(med "${ms[none]}") base_sps=$(med "${sps[none]}")
echo "Cyclone timing: $timing; $reps repetitions of $ITERATIONS iterations, 2 workers x 2 sims x 2 envs, windows of $R steps"
echo "| host 2's link | step latency, ms (median) | / unimpaired | env-steps/s (median) | / unimpaired | env-steps/s of the repetitions |"
echo "|---|---|---|---|---|---|"
for spec in "${specs[@]}"; do
  IFS=: read -r name loss rate <<< "$spec"
  m=$(med "${ms[$name]}") s=$(med "${sps[$name]}")
  echo "| $name | $m | $(awk -v a="$m" -v b="$base_ms" 'BEGIN { printf "%.2f", a / b }') | $s | $(awk -v a="$s" -v b="$base_sps" 'BEGIN { printf "%.2f", a / b }') | ${sps[$name]}|"
done
