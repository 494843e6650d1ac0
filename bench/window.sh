#!/usr/bin/env bash
# The rollout window over DDS: the process set of deploy/gamatr-launch
# (paper-2x8, 2 workers x 2 sims, learning on) at each window, the same
# env steps for each, beside the in-process trainer at the same window.
# A window is "K x R": K envs per sim, R steps per iteration
# (train.rollout_steps); an iteration of W workers holds W x K x R samples
# per agent and one update. Windows and the in-process run alternate,
# REPS repetitions (default 3); medians of the wall time of the iterations
# (the learner's seconds column: collection and update) and of
# env-steps/s.
#   bench/window.sh [--algo ga-matr] [--steps 48000] [--reps 3] [--windows "4x100 20x10 4x10"]
set -uo pipefail
cd "$(dirname "$0")/.."
bin=${GAMATR_BIN:-build/bin}
algo=ga-matr steps=48000 reps=3 windows="4x100 20x10 4x10" W=2
while (($#)); do
  case $1 in
    --algo) algo=$2; shift 2 ;;
    --steps) steps=$2; shift 2 ;;
    --reps) reps=$2; shift 2 ;;
    --windows) windows=$2; shift 2 ;;
    *) echo "window.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
source bench/lib.sh  # median
tmp=$(mktemp -d)
trap 'pkill -P $$ 2>/dev/null; rm -rf "$tmp"' EXIT
declare -A secs rate
sum_seconds() {  # sum_seconds CSV COLUMN_NAME -> the column's sum
  awk -F, -v c="$2" 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == c) k = i; next } { s += $k } END { printf "%.2f", s }' "$1"
}
for ((r = 1; r <= reps; ++r)); do
  for win in $windows; do
    K=${win%x*} R=${win#*x}
    iters=$((steps / (W * K * R)))
    d="$tmp/dds-$win-$r"
    GAMATR_BIN=$bin deploy/gamatr-launch --algo "$algo" --workers $W --envs "$K" \
      --iterations "$iters" --http-port 0 --domain $((160 + r)) --run-dir "$d" \
      --set train.rollout_steps="$R" > "$tmp/launch-$win-$r.out" 2>&1 ||
      { echo "window.sh: the launcher run $win failed: $(tail -n 1 "$tmp/launch-$win-$r.out")" >&2; exit 1; }
    s=$(sum_seconds "$d/learner.csv" seconds)
    secs["dds $win"]+="$s " rate["dds $win"]+="$(awk -v n="$steps" -v s="$s" 'BEGIN { printf "%.0f", n / s }') "
    # The in-process trainer: the same samples per iteration (W x K envs).
    "$bin/gamatr-train" --algo "$algo" --envs $((W * K)) --iterations "$iters" \
      --set train.rollout_steps="$R" --csv "$tmp/train-$win-$r.csv" > "$tmp/train-$win-$r.log" 2>&1 ||
      { echo "window.sh: gamatr-train $win failed" >&2; exit 1; }
    s=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) { if ($i == "collect_s") c = i; if ($i == "update_s") u = i } next }
                 { s += $c + $u } END { printf "%.2f", s }' "$tmp/train-$win-$r.csv")
    secs["in-process $win"]+="$s " rate["in-process $win"]+="$(awk -v n="$steps" -v s="$s" 'BEGIN { printf "%.0f", n / s }') "
  done
done
echo "| path | window (K per sim x R steps) | iterations | s for $steps env steps (median) | env-steps/s (median) | s of the repetitions |"
echo "|---|---|---|---|---|---|"
for win in $windows; do
  K=${win%x*} R=${win#*x}
  for path in dds in-process; do
    k="$path $win"
    echo "| $path | $win | $((steps / (W * K * R))) | $(printf "%s\n" ${secs[$k]} | median) | $(printf "%s\n" ${rate[$k]} | median) | ${secs[$k]}|"
  done
done
