#!/usr/bin/env bash
# What DDS Security costs: plain against secure (deploy/pki.sh credentials:
# authenticated participants, encrypted discovery, liveliness and data),
# alternated, ROUNDS rounds (default 3), medians, same loopback config:
#   - the 64 B round trip (gamatr-bus ping / pong, median of 2000);
#   - 1 MB policy-weights throughput (gamatr-bus throughput, 200 messages);
#   - the lockstep step of paper-2x8 (gamatr-learner --no-update with
#     1 worker x 2 sims, 1 env each, T_max 200: collection time / T).
#   bench/security.sh [--rounds 3]
set -uo pipefail
cd "$(dirname "$0")/.."
bin=${GAMATR_BIN:-build/bin}
rounds=3
while (($#)); do
  case $1 in
    --rounds) rounds=$2; shift 2 ;;
    *) echo "security.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
tmp=$(mktemp -d)
trap 'pkill -P $$ 2>/dev/null; rm -rf "$tmp"' EXIT
deploy/pki.sh "$tmp/pki" --bin "$bin" > /dev/null || exit 1
source bench/lib.sh  # median
declare -A rtt thr step
T=200
measure() {  # measure MODE ROUND
  local mode=$1 r=$2 dom pre="secb$$_$2"
  dom=$((180 + r * 2)); [[ $mode == secure ]] && dom=$((dom + 1))
  local s_learner=() s_sim=()
  if [[ $mode == secure ]]; then
    s_learner=(--secure "$tmp/pki/learner") s_sim=(--secure "$tmp/pki/sim")
  fi
  "$bin/gamatr-bus" pong --domain $dom --prefix "$pre" --timeout 60 "${s_sim[@]}" > /dev/null 2>&1 &
  local pp=$!
  sleep 1
  rtt[$mode]+="$("$bin/gamatr-bus" ping --domain $dom --prefix "$pre" --sizes 64 --count 2000 --warmup 200 "${s_learner[@]}" | awk '/^rtt_median_us:/ { print $2 }') "
  kill $pp 2>/dev/null; wait $pp 2>/dev/null
  thr[$mode]+="$("$bin/gamatr-bus" throughput --domain $dom --prefix "${pre}t" --count 200 --bytes 1000000 "${s_learner[@]}" | awk '/^MB_per_s:/ { print $2 }') "
  "$bin/gamatr-learner" --scenario paper-2x8 --iterations 4 --no-update --min-workers 1 --domain $dom \
    --prefix "${pre}l" --csv "$tmp/l-$mode-$r.csv" --set T_max=$T --set train.rollout_steps=100 "${s_learner[@]}" > "$tmp/l-$mode-$r.log" 2>&1 &
  local lp=$! sims=()
  for i in 0 1; do
    "$bin/gamatr-sim" --envs 1 --domain $dom --prefix "${pre}l" "${s_sim[@]}" > "$tmp/s-$mode-$r-$i.log" 2>&1 &
    sims+=($!)
  done
  wait $lp
  kill "${sims[@]}" 2>/dev/null; wait "${sims[@]}" 2>/dev/null
  # Mean collection seconds of iterations 2.. over T steps, in ms.
  step[$mode]+="$(awk -F, -v T=$T 'NR > 2 { t += $7; n++ } END { if (n) printf "%.3f", 1000 * t / n / T }' "$tmp/l-$mode-$r.csv") "
  echo "round $r $mode: rtt ${rtt[$mode]}| MB/s ${thr[$mode]}| step ms ${step[$mode]}" >&2
}
for ((r = 1; r <= rounds; r++)); do
  if ((r % 2)); then measure plain $r; measure secure $r; else measure secure $r; measure plain $r; fi
done
echo "| bus | 64 B round trip, median (us) | 1 MB weights (MB/s) | lockstep step, paper-2x8 (ms) | rounds |"
echo "|---|---|---|---|---|"
for mode in plain secure; do
  m_rtt=$(tr ' ' '\n' <<< "${rtt[$mode]}" | grep . | median)
  m_thr=$(tr ' ' '\n' <<< "${thr[$mode]}" | grep . | median)
  m_step=$(tr ' ' '\n' <<< "${step[$mode]}" | grep . | median)
  echo "| $mode | $m_rtt | $m_thr | $m_step | ${rtt[$mode]}/ ${thr[$mode]}/ ${step[$mode]}|"
done
