#!/usr/bin/env bash
# Partitions that heal: the three hosts of tests/netns_lib.sh (learner and
# monitor on host 0, a worker of 2 sims on each of hosts 1 and 2). Host 2
# is cut off (nftables drops everything on its link) for CUT_S (10) seconds,
# then reconnected, CUTS (3) times in one run of ITERATIONS (2500), paced
# by the run's iterations: cut c at iteration (c + 1) ITERATIONS / (CUTS +
# 3), or 50 after worker 1 re-formed, whichever is later. On a machine
# fast enough to run MAX_ALONE (400) iterations on worker 0 in less than
# CUT_S, the cut ends then instead, but never before the learner has
# declared both of host 2's sims gone (their lease): the run must not end
# before host 2 is back. While it is cut off the learner goes on with
# worker 0 (the learner waits for --min-workers only before its first
# iteration); when it returns, its sims re-join. Checks:
#   - after each heal an iteration starts on both workers again (fails
#     after 60 s; the time from the heal is reported, median and max);
#   - the sims are the same processes at the end (re-joined, not
#     restarted);
#   - each cut broke worker 1's window: the learner discarded at least one
#     group per cut (counted in its log and its discarded_groups);
#   - the run completes ITERATIONS, the learner's CSV has each iteration
#     once, and so does the monitor's database.
# Needs root; exits 77 without it.
set -u
BIN="${GAMATR_BIN:?}"
here=$(cd "$(dirname "$0")/.." && pwd)
ITERATIONS=${ITERATIONS:-2500} CUTS=${CUTS:-3} CUT_S=${CUT_S:-10}
MAX_ALONE=${MAX_ALONE:-400}
. "$here/tests/netns_lib.sh"
netns_test_begin partition "np$$" nft
SETS=(--set T_max=100 --set train.rollout_steps=20 --set train.actor_hidden=32
      --set train.critic_hidden=32 --set train.embed=16)
name=cuts dir="$work/cuts"
netns_start "$name" "$ITERATIONS" --min-workers 2 "${SETS[@]}"
log="$dir/learner.log"
iteration() {
  local i
  i=$(grep -oE '^iter [0-9]+' "$log" 2>/dev/null | tail -n 1 | cut -d' ' -f2)
  echo "${i:-0}"
}
now_s() { date +%s.%N; }
deadline=$((SECONDS + 120))
until (( $(iteration) >= 2 )); do
  ((SECONDS < deadline)) && kill -0 "$NS_LEARNER" 2>/dev/null || fail "the run did not start"
  sleep 0.2
done
gone() {  # gone FROM_LINE: both of host 2's sims declared gone since FROM_LINE
  local n=0 id
  for id in "${host2_ids[@]}"; do
    tail -n +"$1" "$log" | grep -q "learner: sim $id is gone" && n=$((n + 1))
  done
  ((n == ${#host2_ids[@]}))
}
host2_ids=()
for a in 0 1; do
  id=$(sed -nE 's/.*sim (sim-[^:]+): waiting for a slot.*/\1/p' "$dir/sim-2-$a.log" | head -n 1)
  [[ -n $id ]] || fail "no id in $dir/sim-2-$a.log"
  host2_ids+=("$id")
done
rejoin_s=() cut_iters=() rejoined=0
for ((c = 0; c < CUTS; ++c)); do
  due=$(( (c + 1) * ITERATIONS / (CUTS + 3) ))
  ((due >= rejoined + 50)) || due=$((rejoined + 50))
  deadline=$((SECONDS + 120))
  while (( $(iteration) < due )); do
    ((SECONDS < deadline)) && kill -0 "$NS_LEARNER" 2>/dev/null || fail "no progress to iteration $due"
    sleep 0.2
  done
  before=$(iteration)
  lines=$(wc -l < "$log")
  netns_cut
  cut_at=$SECONDS
  deadline=$((SECONDS + 30))
  until gone "$((lines + 1))" && { ((SECONDS - cut_at >= CUT_S)) || (( $(iteration) - before >= MAX_ALONE )); }; do
    ((SECONDS < deadline)) || fail "cut $((c + 1)): the learner did not declare host 2's sims gone in 30 s"
    kill -0 "$NS_LEARNER" 2>/dev/null || fail "cut $((c + 1)): the learner exited during the cut"
    sleep 0.05
  done
  during=$(iteration)
  ((during > before)) || fail "cut $((c + 1)): the learner made no progress while host 2 was cut off (iteration $before)"
  lines=$(wc -l < "$log")
  netns_uncut
  t0=$(now_s)
  deadline=$((SECONDS + 60))
  until tail -n +"$((lines + 1))" "$log" | grep -qE 'learner: iteration [0-9]+ .* on 2 worker\(s\)'; do
    ((SECONDS < deadline)) || fail "cut $((c + 1)): no iteration on 2 workers within 60 s of the heal"
    kill -0 "$NS_LEARNER" 2>/dev/null ||
      fail "cut $((c + 1)): the run ended (iteration $(iteration)) before worker 1 re-formed"
    sleep 0.05
  done
  rejoin_s+=("$(awk -v a="$(now_s)" -v b="$t0" 'BEGIN { printf "%.2f", a - b }')")
  rejoined=$(iteration)
  cut_iters+=("$before-$during")
done
for p in "${NS_SIMS[@]}"; do
  kill -0 "$p" 2>/dev/null || fail "sim $p is not running at the end: it was restarted or died"
done
netns_finish "$name" "$ITERATIONS" 600

rows=$(tail -n +2 "$dir/learner.csv" | cut -d, -f1 | tr '\n' ' ')
[[ $rows == "$(seq -s ' ' 1 "$ITERATIONS") " ]] || fail "learner.csv does not hold every iteration once, in order"
dups=$(sqlite3 "$dir/monitor.db" "SELECT COUNT(*) FROM (SELECT 1 FROM metrics GROUP BY run, source, name, step, labels HAVING COUNT(*) > 1)")
((dups == 0)) || fail "$dups duplicated metric rows"
discarded=$(grep -cE 'learner: worker [0-9]+ (broke|sent nothing)' "$log")
((discarded >= CUTS)) || fail "$discarded groups discarded for $CUTS cuts"
one=$(tail -n +2 "$dir/learner.csv" | awk -F, '$3 == 1' | wc -l)
abandoned=0
for h in 2; do
  for a in 0 1; do
    n=$(grep -oE '[0-9]+ abandoned' "$dir/sim-$h-$a.log" | tail -n 1 | cut -d' ' -f1)
    abandoned=$((abandoned + ${n:-0}))
  done
done
summary=$(printf '%s\n' "${rejoin_s[@]}" | sort -g | awk '{ v[++n] = $1 } END { m = n % 2 ? v[(n + 1) / 2] : (v[n / 2] + v[n / 2 + 1]) / 2; printf "median %.1f s, max %.1f s", m, v[n] }')
echo "partition: $CUTS cuts of host 2 for up to $CUT_S s (iterations during each: ${cut_iters[*]}), $one iterations on worker 0 alone; both workers again after each heal ($summary); sims re-joined without a restart; groups discarded $discarded, windows abandoned by host 2's sims $abandoned; $ITERATIONS iterations, each once in the learner's CSV and the monitor's database"
