#!/usr/bin/env bash
# Rollout throughput of the distributed sims (fixed policy, no learning:
# gamatr-learner --no-update) for K in {1, 16, 64} envs per sim and W in
# {1, 2} workers, beside the in-process rollout of the same scenario
# (gamatr-train's collection time), and the lockstep step beside ddsperf's
# ping round trip, all in this session on this machine. For each K the
# in-process run and the distributed ones alternate (odd repetitions
# in-process first), REPS repetitions (default 3), medians. A lockstep step
# of a group's K envs takes W K / (env-steps/s). Then the ratios:
#   - the DDS overhead of one step at K = 1, W = 1 (distributed step minus
#     in-process step) against M x 1.5 x ddsperf's one-way latency, in both
#     of ddsperf's modes (waitset, and its default, listener);
#   - distributed / in-process throughput at K = 64, W = 1 (target >= 0.8).
# --iterations N: the distributed runs' iterations (default 4; the first
# is not counted), the in-process ones N - 1: at K = 64 an iteration of
# 100-step windows takes about 40 ms, so the default measures 0.1 s.
#   bench/distributed.sh [--scenario paper-2x8] [--steps 200] [--reps 3]
#                        [--iterations 4] [--out bench/results]
set -uo pipefail
cd "$(dirname "$0")/.."
bin=${GAMATR_BIN:-build/bin}
scenario=paper-2x8 T=200 out=bench/results iters=4 reps=3
while (($#)); do
  case $1 in
    --scenario) scenario=$2; shift 2 ;;
    --steps) T=$2; shift 2 ;;
    --reps) reps=$2; shift 2 ;;
    --iterations) iters=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    *) echo "distributed.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
case $scenario in paper-2x8) M=2 ;; paper-3x9) M=3 ;; paper-4x16) M=4 ;;
  *) echo "distributed.sh: --scenario: paper-2x8, paper-3x9 or paper-4x16" >&2; exit 2 ;; esac
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'pkill -P $$ 2>/dev/null; rm -rf "$tmp"' EXIT
sets=(--set "T_max=$T" --set train.rollout_steps=100)  # 100-step windows
source bench/lib.sh  # median
declare -A eps_of

distributed() {  # distributed W K REP -> env-steps/s over iterations 2..
  local W=$1 K=$2 r=$3 lp sims=() i
  export GAMATR_DOMAIN=$(( 150 + W * 10 + K % 7 + r * 3 )) GAMATR_PREFIX="bench$$_${W}_${K}_$r" GAMATR_DDS_CONFIG=loopback
  "$bin/gamatr-learner" --scenario "$scenario" --iterations $iters --no-update --min-workers "$W" \
    --csv "$tmp/l-$W-$K-$r.csv" "${sets[@]}" > "$tmp/l-$W-$K-$r.log" 2>&1 &
  lp=$!
  for ((i = 0; i < W * M; i++)); do "$bin/gamatr-sim" --envs "$K" > "$tmp/s-$W-$K-$r-$i.log" 2>&1 & sims+=($!); done
  wait $lp
  kill "${sims[@]}" 2>/dev/null; wait "${sims[@]}" 2>/dev/null
  awk -F, 'NR > 2 { s += $8; t += $7 } END { if (t > 0) printf "%.0f", s / t }' "$tmp/l-$W-$K-$r.csv"
}

inprocess() {  # inprocess K REP -> env-steps/s over iterations 2..
  local K=$1 r=$2
  "$bin/gamatr-train" --scenario "$scenario" --envs "$K" --iterations $((iters - 1)) "${sets[@]}" \
    --csv "$tmp/t-$K-$r.csv" > "$tmp/t-$K-$r.log" 2>&1
  awk -F, 'NR > 2 { s += $2 - p; t += $5 } { p = $2 } END { if (t > 0) printf "%.0f", s / t }' "$tmp/t-$K-$r.csv"
}

for ((r = 1; r <= reps; r++)); do
  for K in 1 16 64; do
    if ((r % 2)); then
      eps_of[in,$K]+="$(inprocess $K $r) "
      for W in 1 2; do eps_of[d$W,$K]+="$(distributed $W $K $r) "; done
    else
      for W in 1 2; do eps_of[d$W,$K]+="$(distributed $W $K $r) "; done
      eps_of[in,$K]+="$(inprocess $K $r) "
    fi
    echo "rep $r K=$K: in-process ${eps_of[in,$K]}| W=1 ${eps_of[d1,$K]}| W=2 ${eps_of[d2,$K]}" >&2
  done
done

rows=()
declare -A med
for K in 1 16 64; do
  for mode in d1 d2 in; do
    med[$mode,$K]=$(tr ' ' '\n' <<< "${eps_of[$mode,$K]}" | grep . | median)
    case $mode in d1) name="distributed"; W=1 ;; d2) name="distributed"; W=2 ;; in) name="in-process"; W=1 ;; esac
    e=${med[$mode,$K]:-0}
    # W groups step side by side, K envs each.
    step_ms=$(awk -v e="$e" -v K="$K" -v W="$W" 'BEGIN { if (e > 0) printf "%.3f", 1000 * W * K / e }')
    rows+=("| $name | $W | $K | $e | $((e * M)) | $step_ms | ${eps_of[$mode,$K]}|")
  done
done

# ddsperf ping in both its modes (it prints half the round trip: double
# it): waitset, and the default listener mode (replies in the callback).
export CYCLONEDDS_URI="file://$PWD/deploy/cyclonedds-loopback.xml"
declare -A half rtt
for mode in waitset listener; do
  arg=""; [[ $mode == waitset ]] && arg=waitset
  ddsperf -i 222 -D 12 pong $arg > "$tmp/pong.txt" 2>&1 &
  sleep 1
  ddsperf -i 222 -D 8 ping size 64 $arg > "$tmp/ping.txt" 2>&1
  wait
  half[$mode]=$(grep -oE '50% [0-9.]+us' "$tmp/ping.txt" | tail -3 | awk '{ gsub("us", "", $2); s += $2; n++ } END { printf "%.1f", s / n }')
  rtt[$mode]=$(awk -v h="${half[$mode]}" 'BEGIN { printf "%.1f", 2 * h }')
done

step1_d=$(awk -v e="${med[d1,1]}" 'BEGIN { printf "%.4f", 1000 / e }')
step1_i=$(awk -v e="${med[in,1]}" 'BEGIN { printf "%.4f", 1000 / e }')
overhead_ms=$(awk -v a="$step1_d" -v b="$step1_i" 'BEGIN { printf "%.3f", a - b }')
declare -A bound_ms over_ratio
for mode in waitset listener; do
  bound_ms[$mode]=$(awk -v M="$M" -v h="${half[$mode]}" 'BEGIN { printf "%.3f", M * 1.5 * h / 1000 }')
  over_ratio[$mode]=$(awk -v a="$overhead_ms" -v b="${bound_ms[$mode]}" 'BEGIN { printf "%.2f", a / b }')
done
k64_ratio=$(awk -v a="${med[d1,64]}" -v b="${med[in,64]}" 'BEGIN { printf "%.2f", a / b }')
{
  echo "Rollout throughput, $scenario, T_max=$T, fixed policy (no learning), $(nproc) cores, $(date -u +%F),"
  echo "\`bench/distributed.sh --scenario $scenario --steps $T --reps $reps --iterations $iters\`: in-process and distributed alternated, medians of $reps."
  echo "W = workers (groups of $M sims), K = envs per sim. Lockstep step time = W K / env-steps/s."
  echo
  echo "| mode | W | K | env-steps/s | UAV-steps/s | step time (ms) | env-steps/s of the repetitions |"
  echo "|---|---|---|---|---|---|---|"
  printf '%s\n' "${rows[@]}"
  echo
  echo "ddsperf ping 64 B (same loopback config): median round trip ${rtt[waitset]} us in waitset mode, ${rtt[listener]} us in its default (listener) mode (it prints half: one-way ${half[waitset]} and ${half[listener]} us)."
  echo
  echo "- DDS overhead of one step, K = 1, W = 1: ${step1_d} - ${step1_i} = ${overhead_ms} ms, against M x 1.5 x one-way = ${bound_ms[waitset]} ms (waitset) / ${bound_ms[listener]} ms (listener): ratio ${over_ratio[waitset]} / ${over_ratio[listener]} (target <= 1 against the listener mode)."
  echo "- Throughput at K = 64, W = 1: distributed / in-process = ${k64_ratio} (target >= 0.8)."
} > "$out/distributed-$scenario.md"
cat "$out/distributed-$scenario.md"
