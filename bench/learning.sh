#!/usr/bin/env bash
# Learning benchmark (not a test): trains all six algorithms on one scenario
# with a fixed seed and sample budget, beside the random, nearest, greedy and
# greedy-search built-in policies, and writes a CSV and a Markdown table of
# the final mean episode reward per UAV (mean over the last 5 iterations),
# their sum, the GUs each UAV paired per step, and samples/s.
#
#   bench/learning.sh [--scenario paper-2x8] [--iterations 150] [--seed 1]
#                     [--envs 4] [--jobs 2] [--out bench/results]
#                     [--set KEY=VALUE ...] [--tag NAME] [--report-only]
#
# --set is passed to gamatr-env and gamatr-train alike (env keys, e.g.
# random_order=true); --tag names the output files (default SCENARIO-sSEED);
# --report-only rebuilds the table from the curves already in --out.
set -euo pipefail
cd "$(dirname "$0")/.."
scenario=paper-2x8 iterations=150 seed=1 envs=4 jobs=$(nproc) out=bench/results
tag="" sets=() report_only=0
while (($#)); do
  case $1 in
    --scenario) scenario=$2; shift 2 ;;
    --iterations) iterations=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --envs) envs=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    --tag) tag=$2; shift 2 ;;
    --report-only) report_only=1; shift ;;
    *) echo "learning.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
bin=${GAMATR_BIN:-build/bin}
mkdir -p "$out/curves"
algos=(ippo matr hatrpo graph-matr attention-matr ga-matr)
policies=(random nearest greedy greedy-search)
[[ -n $tag ]] || tag="$scenario-s$seed"

for policy in "${policies[@]}"; do
  ((report_only)) && break
  "$bin/gamatr-env" rollout --scenario "$scenario" --policy "$policy" --episodes 20 \
    --envs 4 --seed "$seed" "${sets[@]}" > "$out/curves/$policy-$tag.txt"
done

running=0
for algo in "${algos[@]}"; do
  ((report_only)) && break
  "$bin/gamatr-train" --scenario "$scenario" --algo "$algo" --iterations "$iterations" \
    --seed "$seed" --envs "$envs" --set train.rollout_steps=0 "${sets[@]}" --csv "$out/curves/$algo-$tag.csv" \
    > "$out/curves/$algo-$tag.log" 2>&1 &
  running=$((running + 1))
  if ((running >= jobs)); then wait -n; running=$((running - 1)); fi
done
wait

csv="$out/learning-$tag.csv"
md="$out/learning-$tag.md"
M=$(head -1 "$out/curves/ga-matr-$tag.csv" | tr ',' '\n' | grep -c '^reward_uav')
{
  printf 'method,samples,samples_per_s'
  for ((m = 1; m <= M; m++)); do printf ',reward_uav%d' "$m"; done
  printf ',reward_sum'
  for ((m = 1; m <= M; m++)); do printf ',gus_uav%d' "$m"; done
  printf '\n'
  for policy in "${policies[@]}"; do
    awk -v name="$policy" '
      /^uav [0-9]+:/ { n++; r[n] = $4; g[n] = $8 }
      END {
        printf "%s,,", name; s = 0
        for (m = 1; m <= n; m++) { printf ",%.1f", r[m]; s += r[m] }
        printf ",%.1f", s
        for (m = 1; m <= n; m++) printf ",%.2f", g[m]
        printf "\n"
      }' "$out/curves/$policy-$tag.txt"
  done
  for algo in "${algos[@]}"; do
    awk -F, -v algo="$algo" -v M="$M" '
      NR == 1 { for (i = 1; i <= NF; i++) { if ($i == "samples_per_s") sps = i; if ($i == "uav_steps") us = i; if ($i == "reward_uav1") r1 = i; if ($i == "gus_uav1") g1 = i }; next }
      { n++; row[n] = $0; s += $sps; samples = $us }
      END {
        k = n < 5 ? n : 5
        for (m = 0; m < M; m++) { acc[m] = 0; gus[m] = 0 }
        for (j = n - k + 1; j <= n; j++) {
          split(row[j], f, ",")
          for (m = 0; m < M; m++) { acc[m] += f[r1 + m]; if (g1) gus[m] += f[g1 + m] }
        }
        printf "%s,%d,%.0f", algo, samples, s / n
        tot = 0
        for (m = 0; m < M; m++) { printf ",%.1f", acc[m] / k; tot += acc[m] / k }
        printf ",%.1f", tot
        for (m = 0; m < M; m++) if (g1) printf ",%.2f", gus[m] / k; else printf ","
        printf "\n"
      }' "$out/curves/$algo-$tag.csv"
  done
} > "$csv"

{
  echo "Final mean episode reward per UAV ($scenario${sets[*]:+ ${sets[*]}}, seed $seed, $iterations iterations x $envs episodes;"
  echo "learners: mean over the last 5 iterations; built-in policies: 20 episodes). GUs: GUs paired per step."
  echo
  printf '| method | samples | samples/s |'
  for ((m = 1; m <= M; m++)); do printf ' UAV %d |' "$m"; done
  printf ' sum |'
  for ((m = 1; m <= M; m++)); do printf ' GUs %d |' "$m"; done
  printf '\n|---|---|---|---|'
  for ((m = 1; m <= M; m++)); do printf -- '---|---|'; done
  printf '\n'
  tail -n +2 "$csv" | awk -F, '{ printf "|"; for (i = 1; i <= NF; i++) printf " %s |", $i; printf "\n" }'
} > "$md"
cat "$md"
echo "csv: $csv"
