#!/usr/bin/env bash
# Integration tests of the distributed runtime: real gamatr-learner and
# gamatr-sim processes on localhost, each test on its own DDS domain and
# topic prefix.   runtime_test.sh one_worker|join|kill_sim|kill_learner|bit_exact|
#                  bit_exact_windows|bit_exact_groups|kill_sim_windows
set -u
BIN="${GAMATR_BIN:?}"
test_name=${1:?test name}
work=$(mktemp -d "/tmp/gamatr-rt-$test_name-XXXX")
hash=$(echo "$test_name" | cksum | cut -d' ' -f1)
export GAMATR_DOMAIN=$(( (($$ + hash) % 180) + 20 ))
export GAMATR_PREFIX="rt$$_${test_name}"
export GAMATR_DDS_CONFIG=loopback
ENV_SETS=(--set T_max=40 --set train.actor_hidden=32 --set train.critic_hidden=32 --set train.embed=16)
pids=()
cleanup() { for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done; wait 2>/dev/null; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; echo "--- logs in $work:"; for f in "$work"/*.log; do echo "== $f"; tail -n 15 "$f"; done; exit 1; }
sim() {  # sim NAME [envs]
  "$BIN/gamatr-sim" --envs "${2:-3}" > "$work/$1.log" 2>&1 &
  pids+=($!); eval "pid_$1=$!"
}
learner() {  # learner LOGNAME ARGS...
  local log=$1; shift
  "$BIN/gamatr-learner" --algo ga-matr --scenario paper-2x8 --seed 3 "${ENV_SETS[@]}" "$@" >> "$work/$log.log" 2>&1 &
  pids+=($!); learner_pid=$!
}
wait_for() {  # wait_for SECONDS FILE PATTERN
  local deadline=$((SECONDS + $1))
  while ((SECONDS < deadline)); do grep -qE "$3" "$2" 2>/dev/null && return 0; sleep 0.2; done
  return 1
}
wait_count() {  # wait_count SECONDS FILE PATTERN N: until PATTERN occurs N times
  local deadline=$((SECONDS + $1))
  while ((SECONDS < deadline)); do
    (( $(grep -cE -- "$3" "$2" 2>/dev/null) >= $4 )) && return 0
    sleep 0.2
  done
  return 1
}
wait_exit() {  # wait_exit PID SECONDS
  local deadline=$((SECONDS + $2))
  while ((SECONDS < deadline)); do kill -0 "$1" 2>/dev/null || { wait "$1"; return $?; }; sleep 0.2; done
  return 124
}

# grouped_bit_exact ITERATIONS [SIM ARGS...]: ga-matr on paper-3x9 with
# 12 envs and OPT_SETS, in process and over DDS (3 sims with SIM ARGS);
# every one of the ITERATIONS batches must be equal, byte for byte.
grouped_bit_exact() {
  local n=$1 i s; shift
  "$BIN/gamatr-train" --algo ga-matr --scenario paper-3x9 --seed 3 --envs 12 --iterations "$n" \
    "${ENV_SETS[@]}" "${OPT_SETS[@]}" --csv "$work/train.csv" \
    --dump-batches "$work/inproc" > "$work/train.log" 2>&1 || fail "gamatr-train failed"
  "$BIN/gamatr-learner" --algo ga-matr --scenario paper-3x9 --seed 3 "${ENV_SETS[@]}" "${OPT_SETS[@]}" \
    --iterations "$n" --dump-batches "$work/dds" >> "$work/learner.log" 2>&1 &
  pids+=($!); learner_pid=$!
  for s in a b c; do
    "$BIN/gamatr-sim" --envs 12 "$@" > "$work/$s.log" 2>&1 &
    pids+=($!)
  done
  wait_exit "$learner_pid" 120 || fail "learner did not finish"
  for ((i = 0; i < n; i++)); do
    [[ -s $work/dds/batch-$i.bin ]] || fail "no DDS batch dump of iteration $i"
    cmp "$work/inproc/batch-$i.bin" "$work/dds/batch-$i.bin" || fail "DDS batch $i differs from the in-process batch"
  done
  echo "identical: $n batches of $(stat -c %s "$work/dds/batch-0.bin") bytes"
}

case $test_name in
one_worker)
  # One worker, two iterations after version 0: versions 1 and 2 are
  # published and every sim applied them.
  learner learner --iterations 3
  sim a; sim b
  wait_exit "$learner_pid" 120 || fail "learner did not finish"
  grep -q '^iter 1/3  version 1' "$work/learner.log" || fail "no version 1"
  grep -q '^iter 2/3  version 2' "$work/learner.log" || fail "no version 2"
  kill -TERM "$pid_a" "$pid_b"; wait "$pid_a" "$pid_b"
  for s in a b; do
    grep -q 'applied versions: 0 1 2$' "$work/$s.log" || fail "sim $s did not apply versions 0 1 2"
  done
  ;;
join)
  # A second worker joins during the run and contributes from the next
  # iteration on.
  learner learner --iterations 200
  sim a; sim b
  wait_for 60 "$work/learner.log" '^iter 2/' || fail "no iteration 2"
  grep -E '^iter ' "$work/learner.log" | grep -qv 'groups 1 ' && fail "two groups before the join"
  sim c; sim d
  wait_for 60 "$work/learner.log" 'worker 1 agent 1' || fail "second worker not formed"
  formed=$(grep -c '^iter ' "$work/learner.log")
  wait_for 60 "$work/learner.log" '^iter [0-9]+/200 .* groups 2 ' || fail "the second worker never contributed"
  first2=$(grep -nE '^iter ' "$work/learner.log" | grep -m1 'groups 2 ' | sed -E 's/.*iter ([0-9]+)\/.*/\1/')
  # The new group works from the iteration after it formed. `formed` is
  # counted when the learner logs the assignment; the sim takes its slot
  # one DDS hop later, and an iteration (~0.1 s here) that starts in
  # between still runs without the group: hence one iteration of slack.
  (( first2 <= formed + 3 )) || fail "second worker joined late (formed after iter $formed, first used in $first2)"
  wait_count 60 "$work/learner.log" '^iter [0-9]+/200 .* groups 2 ' 3 || fail "second worker stopped contributing"
  ;;
kill_sim)
  # SIGKILL one sim: the learner goes on with the other worker; a
  # replacement joins and fills the slot.
  learner learner --iterations 40 --min-workers 2 --iteration-timeout 20
  sim a; sim b; sim c; sim d
  wait_for 60 "$work/learner.log" '^iter 2/40 .* groups 2 ' || fail "two workers never ran"
  victim=$(grep -oE 'sim (sim-[^ ]+) -> worker 1 agent 0' "$work/learner.log" | head -1 | cut -d' ' -f2)
  [[ -n $victim ]] || fail "no sim in worker 1"
  vpid=$(echo "$victim" | cut -d- -f3)
  kill -9 "$vpid"
  wait_for 30 "$work/learner.log" "sim $victim is gone" || fail "loss of the sim not noticed"
  n=$(grep -c '^iter ' "$work/learner.log")
  wait_for 60 "$work/learner.log" "^iter $((n + 2))/40 .* groups 1 " || fail "learner did not go on with one worker"
  before=$(grep -cE '^iter .* groups 2 ' "$work/learner.log")
  sim e
  wait_count 30 "$work/learner.log" '-> worker 1 agent 0' 2 || fail "vacant slot not refilled"
  wait_count 90 "$work/learner.log" '^iter .* groups 2 ' $((before + 2)) || fail "replacement never contributed"
  ;;
kill_learner)
  # SIGKILL the learner and start it again: it resumes at the checkpointed
  # version; the sims carry on without a restart.
  ck="$work/ck.pt"
  learner learner1 --iterations 30 --checkpoint "$ck" --checkpoint-every 1
  sim a; sim b
  wait_for 90 "$work/learner1.log" '^iter 3/30' || fail "no iteration 3"
  kill -9 "$learner_pid"; wait "$learner_pid" 2>/dev/null
  v=$(grep '^iter ' "$work/learner1.log" | tail -1 | sed -E 's/^iter ([0-9]+).*/\1/')
  learner learner2 --iterations $((v + 3)) --checkpoint "$ck"
  wait_exit "$learner_pid" 120 || fail "restarted learner did not finish"
  # The checkpoint of an iteration is written before its "iter" line, so a
  # kill between the two resumes one past the last line.
  grep -qE "resumed from .* at iteration ($((v - 1))|$v|$((v + 1))), policy version ($((v - 1))|$v|$((v + 1)))" \
    "$work/learner2.log" || fail "did not resume at the checkpointed version"
  grep -q "^iter $((v + 3))/" "$work/learner2.log" || fail "restarted learner made no progress"
  kill -0 "$pid_a" && kill -0 "$pid_b" || fail "a sim died"
  [[ $(grep -c 'waiting for a slot' "$work/a.log") -eq 1 ]] || fail "sim restarted"
  ;;
bit_exact)
  # Same seed, one worker: the first iteration's observations and rewards
  # over DDS equal the in-process trainer's, bit for bit.
  "$BIN/gamatr-train" --algo ga-matr --scenario paper-2x8 --seed 3 --envs 3 --iterations 1 \
    "${ENV_SETS[@]}" --csv "$work/train.csv" --dump-first-batch "$work/inproc.bin" > "$work/train.log" 2>&1 \
    || fail "gamatr-train failed"
  learner learner --iterations 1 --dump-first-batch "$work/dds.bin"
  sim a; sim b
  wait_exit "$learner_pid" 120 || fail "learner did not finish"
  [[ -s $work/dds.bin ]] || fail "no DDS batch dump"
  cmp "$work/inproc.bin" "$work/dds.bin" || fail "DDS batch differs from the in-process batch"
  echo "identical: $(stat -c %s "$work/dds.bin") bytes"
  ;;
bit_exact_windows)
  # rollout_steps = T_max / 4: an episode spans 4 iterations, with an update
  # after each. Every batch over DDS (5 iterations: the 4 windows of episode
  # 0 and the first of episode 1) equals the in-process trainer's, bit for
  # bit, so the sims carried their worlds across iterations as it does. With
  # reward = system, whose rewards the learner computes from every sim's
  # rates, and with the margin field, the shared pairing term, the pooled
  # velocity term, the term over the GU blocks and the residual base, which
  # the sims take from the run config.
  OPT_SETS=(--set train.rollout_steps=10 --set reward=system --set obs_margin=true
            --set train.pair_shared=true --set train.vel_pool=true --set train.gu_set=8
            --set train.residual=greedy-search)
  "$BIN/gamatr-train" --algo ga-matr --scenario paper-2x8 --seed 3 --envs 3 --iterations 5 \
    "${ENV_SETS[@]}" "${OPT_SETS[@]}" --csv "$work/train.csv" \
    --dump-batches "$work/inproc" > "$work/train.log" 2>&1 || fail "gamatr-train failed"
  learner learner --iterations 5 "${OPT_SETS[@]}" --dump-batches "$work/dds"
  sim a; sim b
  wait_exit "$learner_pid" 120 || fail "learner did not finish"
  for i in 0 1 2 3 4; do
    [[ -s $work/dds/batch-$i.bin ]] || fail "no DDS batch dump of iteration $i"
    cmp "$work/inproc/batch-$i.bin" "$work/dds/batch-$i.bin" || fail "DDS batch $i differs from the in-process batch"
  done
  grep -q 'fresh' "$work/learner.log" && fail "a group was started on fresh worlds"
  echo "identical: 5 batches of $(stat -c %s "$work/dds/batch-0.bin") bytes"
  ;;
bit_exact_groups)
  # Turns acted on in groups (up to 4 of at least 3 envs here; with random
  # orders a position's envs vary from step to step, so does the number of
  # groups): the sims take the grouping from the run config, and every
  # batch equals the in-process trainer's, bit for bit.
  OPT_SETS=(--set random_order=true --set train.rollout_steps=20 --set train.turn_groups=4
            --set train.turn_group_min=3)
  grouped_bit_exact 2
  ;;
bit_exact_pipelined)
  # The fixed order with turns in 4 groups of 3 envs: each sim takes a
  # group's turn of the next step while the later agents still act on
  # another group (the pipelined rows), and the chunks of 7 steps end
  # inside the 20-step windows. Every batch equals the in-process
  # trainer's, bit for bit.
  OPT_SETS=(--set train.rollout_steps=20 --set train.turn_groups=4 --set train.turn_group_min=3)
  grouped_bit_exact 3 --chunk-steps 7
  ;;
kill_sim_windows)
  # rollout_steps = T_max / 4. SIGKILL one sim of worker 1 mid-episode: its
  # replacement's group begins its next window on fresh worlds (the learner
  # says so), and contributes again; worker 0 continues its worlds.
  learner learner --iterations 60 --min-workers 2 --iteration-timeout 20 --set train.rollout_steps=10
  sim a; sim b; sim c; sim d
  wait_for 60 "$work/learner.log" '^iter 2/60 .* groups 2 ' || fail "two workers never ran"
  victim=$(grep -oE 'sim (sim-[^ ]+) -> worker 1 agent 0' "$work/learner.log" | head -1 | cut -d' ' -f2)
  [[ -n $victim ]] || fail "no sim in worker 1"
  kill -9 "$(echo "$victim" | cut -d- -f3)"
  wait_for 30 "$work/learner.log" "sim $victim is gone" || fail "loss of the sim not noticed"
  sim e
  wait_count 30 "$work/learner.log" '-> worker 1 agent 0' 2 || fail "vacant slot not refilled"
  before=$(grep -cE '^iter .* groups 2 ' "$work/learner.log")
  wait_count 90 "$work/learner.log" '^iter .* groups 2 ' $((before + 2)) || fail "replacement never contributed"
  # The first window of both workers after the refill: it begins an episode,
  # or worker 1 begins it on fresh worlds.
  refill=$(grep -nE -- '-> worker 1 agent 0' "$work/learner.log" | sed -n 2p | cut -d: -f1)
  first=$(tail -n +"$refill" "$work/learner.log" | grep -m1 -E 'iteration [0-9]+ .* on 2 worker')
  [[ -n $first ]] || fail "no window of both workers after the refill"
  echo "first window after the refill: ${first#*] }"
  [[ $first == *"steps 0-"* || $first == *"fresh worlds for worker 1" ]] \
    || fail "worker 1 continued worlds its new sim does not have"
  if grep -qE 'fresh worlds for worker 0' "$work/learner.log"; then fail "worker 0 lost its worlds"; fi
  if grep -q 'worlds are not at step' "$work"/*.log; then fail "a sim was asked to continue worlds it did not have"; fi
  ;;
*) echo "unknown test $test_name"; exit 2 ;;
esac
echo "PASS: $test_name"
rm -rf "$work"
