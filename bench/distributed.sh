#!/usr/bin/env bash
# Rollout throughput of the distributed sims (fixed policy, no learning:
# gamatr-learner --no-update) for K in {1, 16, 64} envs per sim and W in
# {1, 2} workers, beside the in-process rollout of the same scenario
# (gamatr-train's collection time) and the per-step lockstep latency beside
# ddsperf's ping round trip, all in this session on this machine.
#   bench/distributed.sh [--scenario paper-2x8] [--steps 200] [--out bench/results]
set -uo pipefail
cd "$(dirname "$0")/.."
bin=${GAMATR_BIN:-build/bin}
scenario=paper-2x8 T=200 out=bench/results iters=4
while (($#)); do
  case $1 in
    --scenario) scenario=$2; shift 2 ;;
    --steps) T=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    *) echo "distributed.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
case $scenario in paper-2x8) M=2 ;; paper-3x9) M=3 ;; paper-4x16) M=4 ;; esac
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'pkill -P $$ 2>/dev/null; rm -rf "$tmp"' EXIT
sets=(--set "T_max=$T")
rows=()

# Mean over iterations 2.. of env_steps / collect_seconds from a learner CSV.
rate() { awk -F, 'NR > 2 { s += $8; t += $7 } END { if (t > 0) printf "%.0f %.3f", s / t, t / (NR - 2) }' "$1"; }

for W in 1 2; do
  for K in 1 16 64; do
    export GAMATR_DOMAIN=$(( 150 + W * 10 + K % 7 )) GAMATR_PREFIX="bench$$_${W}_${K}" GAMATR_DDS_CONFIG=loopback
    "$bin/gamatr-learner" --scenario "$scenario" --iterations $iters --no-update --min-workers $W \
      --csv "$tmp/l-$W-$K.csv" "${sets[@]}" > "$tmp/l-$W-$K.log" 2>&1 &
    lp=$!
    sims=()
    for ((i = 0; i < W * M; i++)); do "$bin/gamatr-sim" --envs $K > "$tmp/s-$W-$K-$i.log" 2>&1 & sims+=($!); done
    wait $lp
    kill "${sims[@]}" 2>/dev/null; wait "${sims[@]}" 2>/dev/null
    read -r eps secs < <(rate "$tmp/l-$W-$K.csv")
    step_ms=$(awk -v s="$secs" -v T="$T" 'BEGIN { printf "%.3f", 1000 * s / T }')
    rows+=("| distributed | $W | $K | $eps | $((eps * M)) | $step_ms |")
    echo "${rows[-1]}"
  done
done

for K in 1 16 64; do
  "$bin/gamatr-train" --scenario "$scenario" --envs $K --iterations 3 "${sets[@]}" \
    --csv "$tmp/t-$K.csv" > "$tmp/t-$K.log" 2>&1
  read -r eps secs < <(awk -F, 'NR > 2 { s += $2 - p; t += $5 } { p = $2 } END { printf "%.0f %.3f", s / t, t / (NR - 2) }' "$tmp/t-$K.csv")
  step_ms=$(awk -v s="$secs" -v T="$T" 'BEGIN { printf "%.3f", 1000 * s / T }')
  rows+=("| in-process | 1 | $K | $eps | $((eps * M)) | $step_ms |")
  echo "${rows[-1]}"
done

# ddsperf ping (it prints half the round trip: double it).
export CYCLONEDDS_URI="file://$PWD/deploy/cyclonedds-loopback.xml"
ddsperf -i 222 -D 12 pong waitset > "$tmp/pong.txt" 2>&1 &
sleep 1
ddsperf -i 222 -D 8 ping size 64 waitset > "$tmp/ping.txt" 2>&1
wait
half=$(grep -oE '50% [0-9.]+us' "$tmp/ping.txt" | tail -3 | awk '{ gsub("us", "", $2); s += $2; n++ } END { printf "%.1f", s / n }')
rtt=$(awk -v h="$half" 'BEGIN { printf "%.1f", 2 * h }')

{
  echo "Rollout throughput, $scenario, T_max=$T, fixed policy (no learning), $(nproc) cores, $(date -u +%F)."
  echo "W = workers (groups of $M sims), K = envs per sim. Lockstep step time = collection time / T."
  echo
  echo "| mode | W | K | env-steps/s | UAV-steps/s | step time (ms) |"
  echo "|---|---|---|---|---|---|"
  printf '%s\n' "${rows[@]}"
  echo
  echo "ddsperf ping 64 B (same loopback config): median round trip ${rtt} us (printed half: ${half} us)."
} > "$out/distributed-$scenario.md"
cat "$out/distributed-$scenario.md"
