#!/usr/bin/env bash
# Hyper-parameter sweep (not a test): every trust-region algorithm at
# train.rollout_steps x train.kl_threshold, the same budget and seeds for
# each, one gamatr-experiment grid per point, then one table of the final
# mean episode reward (UAV 1 and the sum over UAVs, mean over the seeds).
#
#   bench/sweep.sh [--scenario paper-2x8] [--episodes 100] [--seeds 1-2]
#                  [--rollout "100 200 1000"] [--kl "0.005 0.01 0.02"]
#                  [--jobs 2] [--out bench/results/sweep] [--report-only]
#
# A rerun resumes: finished points and runs are skipped (gamatr-experiment).
set -euo pipefail
cd "$(dirname "$0")/.."
scenario=paper-2x8 episodes=100 seeds=1-2 jobs=$(nproc) out=bench/results/sweep
rollouts="100 200 1000" kls="0.005 0.01 0.02" report_only=0
algos=matr,hatrpo,graph-matr,attention-matr,ga-matr
while (($#)); do
  case $1 in
    --scenario) scenario=$2; shift 2 ;;
    --episodes) episodes=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --rollout) rollouts=$2; shift 2 ;;
    --kl) kls=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --report-only) report_only=1; shift ;;
    *) echo "sweep.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
bin=${GAMATR_BIN:-build/bin}
points=()
for r in $rollouts; do
  for k in $kls; do points+=("$r:$k"); done
done
for p in "${points[@]}"; do
  r=${p%%:*} k=${p##*:} dir="$out/r$r-kl$k"
  if ((!report_only)); then
    "$bin/gamatr-experiment" run --scenarios "$scenario" --algos "$algos" \
      --seeds "$seeds" --episodes "$episodes" --jobs "$jobs" \
      --set "train.rollout_steps=$r" --set "train.kl_threshold=$k" --out "$dir" |
      grep -v '^grid:' || true
  fi
  "$bin/gamatr-experiment" report "$dir" > "$dir/report.log"
done

# One row per algorithm, one column pair per point: UAV 1 and the sum.
md="$out/sweep-$scenario.md"
{
  printf '| algo |'
  for p in "${points[@]}"; do printf ' R %s KL %s: UAV 1 | sum |' "${p%%:*}" "${p##*:}"; done
  printf '\n|---|'
  for p in "${points[@]}"; do printf -- '---|---|'; done
  printf '\n'
  for a in ${algos//,/ }; do
    printf '| %s |' "$a"
    for p in "${points[@]}"; do
      csv="$out/r${p%%:*}-kl${p##*:}/report/table-$scenario.csv"
      awk -F, -v a="$a" 'NR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i }
        $1 == a { printf " %.0f | %.0f |", $c["reward_uav1"], $c["reward_sum"] }' "$csv"
    done
    printf '\n'
  done
} > "$md"
cat "$md"
