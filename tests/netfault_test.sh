#!/usr/bin/env bash
# Training across an impaired network: the three hosts of
# tests/netns_lib.sh (learner and monitor on host 0, a worker of 2 sims on
# each of hosts 1 and 2), with host 2's link impaired in turn (both ways):
#   none, 1 % random UDP loss, 5 % loss (nftables numgen), a 20 Mbit/s
#   token bucket (tc tbf), 5 % loss and 20 Mbit/s together.
# Each run trains ITERATIONS (12) iterations of 20-step windows and checks:
#   - both workers in every iteration, the monitor has every iteration
#     (netns_train);
#   - no trajectory sample lost or duplicated: every iteration trained on
#     exactly 2 workers x 2 envs x 20 samples per agent, and each worker's
#     sims stepped the envs exactly as often as the learner received
#     samples of that worker (the sims' own env-step counters);
#   - no sample stale: 0 stale segments and 0 discarded groups;
#   - the final checkpoint loads (gamatr-train --resume).
# Prints one line per run: step latency (median collection time / 20 steps)
# and env-steps/s. Needs root (ip netns, nft, tc); exits 77 without it.
set -u
BIN="${GAMATR_BIN:?}"
here=$(cd "$(dirname "$0")/.." && pwd)
ITERATIONS=${ITERATIONS:-12}
R=20 K=2
. "$here/tests/netns_lib.sh"
netns_test_begin netfault "nf$$" nft
SETS=(--set T_max=100 --set "train.rollout_steps=$R" --set train.actor_hidden=32
      --set train.critic_hidden=32 --set train.embed=16)

# check_run NAME: the sample accounting and the checkpoint of a run.
check_run() {
  local name=$1 dir="$work/$1" w a steps last
  local per=$((2 * K * R))
  tail -n +2 "$dir/learner.csv" | awk -F, -v n="$per" '$8 != n { exit 1 }' ||
    fail "$name: an iteration did not train on $per samples: $(cut -d, -f1,8 "$dir/learner.csv" | tr '\n' ' ')"
  last=$(grep -E '^learner: [0-9]+ iterations, ' "$dir/learner.log" | tail -n 1)
  [[ $last =~ ", 0 discarded groups, 0 stale segments," ]] || fail "$name: $last"
  # Samples per worker the learner received: its log names each group's
  # sims; the sims' counters are in their last log lines.
  local total=0
  for h in 1 2; do
    local s0 s1
    s0=$(grep -oE '[0-9]+ env-steps' "$dir/sim-$h-0.log" | tail -n 1 | cut -d' ' -f1)
    s1=$(grep -oE '[0-9]+ env-steps' "$dir/sim-$h-1.log" | tail -n 1 | cut -d' ' -f1)
    [[ -n $s0 && $s0 == "$s1" ]] || fail "$name: host $h's sims stepped ${s0:-?} and ${s1:-?} env-steps"
    total=$((total + s0))
  done
  local learned
  learned=$(tail -n +2 "$dir/learner.csv" | awk -F, '{ n += $8 } END { print n }')
  ((total == learned)) || fail "$name: the sims stepped $total env-steps, the learner trained on $learned"
  "$BIN/gamatr-train" --scenario paper-2x8 --algo hatrpo "${SETS[@]}" --resume "$dir/ck.pt" --until 1 \
    --csv "$work/load-$name.csv" > "$work/load-$name.log" 2>&1 ||
    fail "$name: the final checkpoint does not load: $(tail -n 2 "$work/load-$name.log")"
}

plain_ms=""
for spec in ${SPECS:-none:0: loss1:1: loss5:5: rate20:0:20mbit loss5_rate20:5:20mbit}; do
  IFS=: read -r name loss rate <<< "$spec"
  netns_heal
  netns_impair "$loss" "$rate"
  netns_train "$name" "$ITERATIONS" 300 "${SETS[@]}"
  netns_heal
  check_run "$name"
  ms=$(netns_step_ms "$name" "$R") sps=$(netns_samples_per_s "$name")
  [[ $name == none ]] && plain_ms=$ms plain_sps=$sps
  echo "netfault: $name (loss ${loss} % each way, rate ${rate:-unlimited}): $ITERATIONS iterations, both workers in each, samples lost 0, duplicated 0, stale 0, checkpoint loads; step latency $ms ms, env-steps/s $sps (unimpaired $plain_ms ms, $plain_sps)"
done
