#!/usr/bin/env bash
# gamatr-bus record | info | play on a whole launcher run (hatrpo, paper-2x8,
# 2 workers x 2 sims, 30 iterations of 10 steps, episodes of 50 steps,
# small nets):
#   - `record --all --compress zstd` holds every sample the protocol says
#     the writers wrote: pairing W x M x steps, trajectory W x M x
#     iterations, weights M x (iterations + 1), metrics as many as the live
#     monitor recorded;
#   - `info` prints the same counts, the run's scenario, algorithm and seed;
#   - `play --rate 0` of the topics the monitor reads, into a fresh monitor
#     on another domain, gives the live monitor's database row for row
#     (runs: all but the receive time);
#   - `gamatr-learner --replay` retrains from the bag without sims: its
#     weights equal the live learner's at every iteration; --algo ippo
#     re-learns from the same data;
#   - a recorder killed with SIGKILL leaves a bag that opens;
#   - a learner waiting for a recorder that never comes exits 1 naming it;
#   - garbled rows are counted by info and play, which go on; a file that
#     is not a bag exits 2 naming it.
set -u
BIN="${GAMATR_BIN:?}"
here=$(cd "$(dirname "$0")/.." && pwd)
B="$BIN/gamatr-bus"
work=$(mktemp -d /tmp/gamatr-bag-XXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done
  wait 2>/dev/null
  [[ -z ${KEEP:-} ]] && rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }
dom=$(( 20 + ($$ + 31) % 180 ))
pre="g$dom"
iters=30 W=2 M=2 steps=10

"$B" record --domain "$dom" --prefix "$pre" --all --compress zstd \
  --out "$work/run.bag" > "$work/record.out" 2>&1 &
rec=$!; pids+=("$rec")
# A second recorder, killed mid-run.
"$B" record --domain "$dom" --prefix "$pre" --topics metrics,trajectory \
  --out "$work/killed.bag" > "$work/killed.out" 2>&1 &
killed=$!; pids+=("$killed")
# Both recorders' readers exist before the launch (on a loaded machine a
# recorder takes more than a second to get there), and the run waits until
# the full recorder has matched each of its topics (--recorders 1): the
# latched weights and control keep only their last sample per key for a
# late match, the volatile pairing nothing.
deadline=$((SECONDS + 60))
until grep -q "Ctrl-C stops" "$work/record.out" && grep -q "Ctrl-C stops" "$work/killed.out"; do
  ((SECONDS < deadline)) || fail "the recorders did not start: $(cat "$work/record.out" "$work/killed.out")"
  kill -0 "$rec" && kill -0 "$killed" || fail "a recorder exited: $(cat "$work/record.out" "$work/killed.out")"
  sleep 0.1
done
GAMATR_BIN=$BIN "$here/deploy/gamatr-launch" --algo hatrpo --workers $W --envs 2 --recorders 1 \
  --iterations $iters --max-restarts 0 --domain "$dom" --http-port 0 --run-dir "$work/run" \
  --set T_max=50 --set train.actor_hidden=32 --set train.critic_hidden=32 --set train.embed=16 \
  > "$work/launch.out" 2>&1 &
launch=$!; pids+=("$launch")
deadline=$((SECONDS + 240))
until grep -qE "^iter 10/" "$work/run/logs/learner.log" 2>/dev/null; do
  ((SECONDS < deadline)) || fail "no iteration 10: $(tail -n 5 "$work/launch.out")"
  sleep 0.2
done
kill -9 "$killed"; wait "$killed" 2>/dev/null
wait "$launch" || fail "launcher: $(tail -n 5 "$work/launch.out")"
grep -q "completed: $iters of $iters iterations" "$work/launch.out" ||
  fail "run: $(tail -n 3 "$work/launch.out")"
kill -INT "$rec"
wait "$rec" || fail "record exited $?: $(cat "$work/record.out")"

# A run that waits for a recorder that never comes fails, naming it.
odom=$(( dom + 2 > 200 ? 21 : dom + 2 ))
out=$("$BIN/gamatr-learner" --domain "$odom" --prefix "o$odom" --recorders 1 --recorder-wait 1 \
  --iterations 1 2>&1); code=$?
((code == 1)) && [[ $out == *"recorders: weights: 0 of 1 'recorder/' readers matched in 1 s (recorder_wait)"* ]] ||
  fail "a learner without its recorder: exit $code: $out"

count() { sed -nE "s/^recorded: $1 samples=([0-9]+).*/\1/p" "$work/record.out"; }
live_metrics=$(sqlite3 "$work/run/monitor.db" "select count(*) from metrics")
declare -A want=([pairing]=$((W * M * iters * steps)) [trajectory]=$((W * M * iters))
                 [weights]=$((M * (iters + 1))) [metrics]=$live_metrics)
for t in pairing trajectory weights metrics; do
  [[ $(count $t) == "${want[$t]}" ]] || fail "record: $t $(count $t) samples, the writers wrote ${want[$t]}"
done

info=$("$B" info "$work/run.bag") || fail "info: $info"
echo "$info" | grep -q "closed cleanly" || fail "info: not clean: $info"
echo "$info" | grep -q "compression zstd-1" || fail "info: compression: $info"
echo "$info" | grep -qE "run: run, scenario paper-2x8, algorithm hatrpo, seed 1" ||
  fail "info: run line: $info"
for t in pairing trajectory weights metrics; do
  n=$(echo "$info" | awk -v t=$t '$1 == t { print $4 }')
  [[ $n == "$(count $t)" ]] || fail "info: $t $n samples, record printed $(count $t)"
done

pdom=$(( dom + 1 > 200 ? 20 : dom + 1 ))
"$BIN/gamatr-monitor" record --domain "$pdom" --prefix "p$pdom" --db "$work/played.db" \
  --http-port 0 > "$work/monitor.out" 2>&1 &
mon=$!; pids+=("$mon")
deadline=$((SECONDS + 60))
until grep -q "recording into" "$work/monitor.out"; do
  ((SECONDS < deadline)) && kill -0 "$mon" || fail "the monitor did not start: $(cat "$work/monitor.out")"
  sleep 0.1
done
# The topics the monitor reads, each played once its reader is matched.
"$B" play "$work/run.bag" --domain "$pdom" --prefix "p$pdom" --rate 0 --topics metrics,trace,hello \
  --wait-readers 1 > "$work/play.out" 2>&1 || fail "play: $(cat "$work/play.out")"
sleep 1
kill -INT "$mon"; wait "$mon"
grep -q "played: metrics samples=$(count metrics) " "$work/play.out" || fail "play: $(cat "$work/play.out")"
for t in episodes traces; do
  n=$(sqlite3 "$work/run/monitor.db" "select count(*) from $t")
  ((n > 0)) || fail "the live monitor recorded no $t: nothing to compare"
done
for t in metrics episodes traces; do
  a=$(sqlite3 "$work/run/monitor.db" "select * from $t order by 1, 2, 3, 4, 5" | md5sum)
  b=$(sqlite3 "$work/played.db" "select * from $t order by 1, 2, 3, 4, 5" | md5sum)
  [[ $a == "$b" ]] || fail "monitor from the bag: table $t differs from the live one"
done
a=$(sqlite3 "$work/run/monitor.db" "select run, algo, scenario, seed, config from runs order by 1" | md5sum)
b=$(sqlite3 "$work/played.db" "select run, algo, scenario, seed, config from runs order by 1" | md5sum)
[[ $a == "$b" ]] || fail "monitor from the bag: table runs differs from the live one"

# Replay: a fresh learner on the recorded windows makes the live weights,
# bit for bit, at every iteration; another algorithm re-learns unchecked.
"$BIN/gamatr-learner" --replay "$work/run.bag" > "$work/replay.out" 2>&1 ||
  fail "replay exited $?: $(tail -n 3 "$work/replay.out")"
grep -q "replay: hatrpo on paper-2x8, seed 1: $iters iterations, $iters checked, $iters identical" \
  "$work/replay.out" || fail "replay: $(tail -n 3 "$work/replay.out")"
ratio=$(sed -nE 's/.*live run [0-9.]+ s \(([0-9.]+) x\)/\1/p' "$work/replay.out")
"$BIN/gamatr-learner" --replay "$work/run.bag" --algo ippo --iterations 5 > "$work/replay2.out" 2>&1 ||
  fail "replay --algo ippo exited $?: $(tail -n 3 "$work/replay2.out")"
grep -q "replay: ippo on paper-2x8, seed 1: 5 iterations, 0 checked" "$work/replay2.out" ||
  fail "replay --algo ippo: $(tail -n 3 "$work/replay2.out")"
out=$("$BIN/gamatr-learner" --replay "$work/killed.bag" 2>&1); code=$?
((code == 2)) && [[ $out == *"no ASSIGN control"* ]] || fail "replay of a bag without control: exit $code: $out"

kinfo=$("$B" info "$work/killed.bag") || fail "info of the killed recorder's bag: $kinfo"
echo "$kinfo" | grep -q "not closed" || fail "killed bag: $kinfo"
kt=$(echo "$kinfo" | awk '$1 == "trajectory" { print $4 }')
((kt >= W * M * 5)) || fail "killed bag: $kt trajectories (iteration 10 was logged)"

cp "$work/run.bag" "$work/garbled.bag"
sqlite3 "$work/garbled.bag" "update messages set topic_id = 99 where id % 50 = 1;
  update messages set data = x'0badf00d' where id % 50 = 2 and codec = 1;" ||
  fail "sqlite3 garble"
bad=$(sqlite3 "$work/garbled.bag" "select count(*) from messages where id % 50 = 1 or (id % 50 = 2 and codec = 1)")
ginfo=$("$B" info "$work/garbled.bag") || fail "info of a garbled bag exits $?"
echo "$ginfo" | grep -q "bad rows: $bad (skipped)" || fail "info: want $bad bad rows: $ginfo"
gplay=$("$B" play "$work/garbled.bag" --domain "$pdom" --prefix "q$pdom" --rate 0) ||
  fail "play of a garbled bag: $gplay"
echo "$gplay" | grep -q "bad rows: $bad (skipped)" || fail "play: want $bad bad rows: $gplay"

echo "not a database" > "$work/text.bag"
out=$("$B" info "$work/text.bag" 2>&1); code=$?
((code == 2)) && [[ $out == *"text.bag: not a bag"* ]] || fail "info of a text file: exit $code: $out"
out=$("$B" play "$work/text.bag" 2>&1); code=$?
((code == 2)) && [[ $out == *"not a bag"* ]] || fail "play of a text file: exit $code: $out"
out=$("$B" record --domain "$dom" --out "$work/x.bag" 2>&1); code=$?
((code == 2)) && [[ $out == *"--topics / --all"* ]] || fail "record without topics: exit $code: $out"
out=$("$B" record --domain "$dom" --topics nosuch --out "$work/x.bag" 2>&1); code=$?
((code == 2)) && [[ $out == *"nosuch"* ]] || fail "record of an unknown topic: exit $code: $out"

size=$(stat -c %s "$work/run.bag")
echo "bag: $(count trajectory) trajectories, $(count pairing) pairing, $(count weights) weights," \
  "$(count metrics) metrics recorded = the writers'; $size B for $iters iterations;" \
  "monitor from the bag = live; replay $iters/$iters iterations bit-identical in $ratio x the live time;" \
  "killed bag opens ($kt trajectories); $bad garbled rows counted"
