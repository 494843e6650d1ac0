#!/usr/bin/env bash
# deploy/gamatr-launch under failure, 2 workers: the learner gets SIGKILL
# at iteration 2; the launcher restarts it, the run continues from the
# checkpoint, the sims keep their PIDs and both workers run again. Then a
# sim gets SIGKILL; the launcher restarts it, the restarted sim's worker
# forms again and the iterations after it run on both workers to the end
# (40). Both restarts are recorded as a metric, and the last line says the
# run completed. Then a run whose learner cannot start is reported as such,
# and --resume continues a finished run to more iterations.
set -u
BIN="${GAMATR_BIN:?}"
here=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d /tmp/gamatr-launch-XXXX)
launch_pid=""
cleanup() {
  [[ -n $launch_pid ]] && kill -TERM "$launch_pid" 2>/dev/null
  wait 2>/dev/null
  # Whatever a failed check left running.
  for f in "$work"/*/pids; do
    [[ -f $f ]] && while read -r _ p; do kill -9 "$p" 2>/dev/null; done < "$f"
  done
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; echo "--- launcher:"; cat "$work/launch.out"; for f in "$work"/run/logs/*.log; do echo "== $f"; tail -n 8 "$f"; done; exit 1; }
wait_for() {  # wait_for SECONDS FILE PATTERN
  local deadline=$((SECONDS + $1))
  while ((SECONDS < deadline)); do grep -qE "$3" "$2" 2>/dev/null && return 0; sleep 0.05; done
  return 1
}
port=$(( 20000 + $$ % 20000 ))
dom=$(( 30 + $$ % 150 ))
SETS=(--set T_max=400 --set train.actor_hidden=64)
ITER=40
log="$work/run/logs/learner.log"
GAMATR_BIN=$BIN "$here/deploy/gamatr-launch" --algo ga-matr --workers 2 --envs 4 --iterations $ITER \
  --domain $dom --http-port $port --run-dir "$work/run" "${SETS[@]}" > "$work/launch.out" 2>&1 &
launch_pid=$!
wait_for 120 "$log" "^iter 2/$ITER" || fail "no iteration 2"
sims_before=$(grep '^sim' "$work/run/pids" | sort)
learner_pid=$(grep '^learner ' "$work/run/pids" | tail -n 1 | cut -d' ' -f2)
kill -9 "$learner_pid"
# The last iteration it logged (read before the restart, 1 s later, logs
# again): it resumes from that one's checkpoint or the one before, or from
# the next when the kill fell between that checkpoint and its log line.
last=$(grep -oE "^iter [0-9]+/$ITER" "$log" | tail -n 1 | cut -d' ' -f2 | cut -d/ -f1)
wait_for 60 "$log" 'resumed from .* at iteration [0-9]+,' || fail "learner did not resume from its checkpoint"
at=$(grep -oE 'resumed from .* at iteration [0-9]+,' "$log" | tail -n 1 | grep -oE 'iteration [0-9]+' | cut -d' ' -f2)
((at >= 1 && at >= last - 1 && at <= last + 1)) ||
  fail "learner resumed at iteration $at; it had logged iteration $last"
echo "learner killed after iteration $last, resumed at $at"
from=$(grep -n 'resumed from' "$log" | tail -n 1 | cut -d: -f1)
for ((i = 0; i < 600; i++)); do
  tail -n +"$from" "$log" | grep -qE 'learner: iteration [0-9]+ .* on 2 worker\(s\)' && break
  sleep 0.05
done
tail -n +"$from" "$log" | grep -qE 'learner: iteration [0-9]+ .* on 2 worker\(s\)' || fail "no iteration on both workers after the learner's restart"
[[ "$(grep '^sim' "$work/run/pids" | sort)" == "$sims_before" ]] || fail "a sim was restarted: $(cat "$work/run/pids")"
[[ $(grep -c 'waiting for a slot' "$work/run/logs/sim-0.log") -eq 1 ]] || fail "sim 0 started twice"
# A sim of worker 1's group dies; its worker forms again with its successor.
sim_pid=$(grep '^sim1 ' "$work/run/pids" | tail -n 1 | cut -d' ' -f2)
kill -9 "$sim_pid"
t_kill=$SECONDS
for ((i = 0; i < 600; i++)); do
  q=$(grep '^sim1 ' "$work/run/pids" | tail -n 1 | cut -d' ' -f2)
  [[ $q != "$sim_pid" ]] && grep -qE "learner: worker [0-9]+ formed: .*-$q-" "$log" && break
  sleep 0.05
done
formed=$(grep -nE "learner: worker [0-9]+ formed: .*-$q-" "$log" | tail -n 1 | cut -d: -f1)
reform_s=$((SECONDS - t_kill))
[[ -n $formed ]] || fail "the restarted sim1 (pid $q) is in no formed worker 30 s after the kill"
wait "$launch_pid"; code=$?
launch_pid=""
out=$(cat "$work/launch.out")
[[ $code -eq 0 ]] || fail "launcher exit $code"
echo "$out" | grep -q "learner (pid $learner_pid) died (killed by signal 9); restart 1 of 5 in 1 s" || fail "restart not logged"
echo "$out" | grep -q '^gamatr-launch: learner restarted (pid [0-9]*)$' || fail "restart pid not logged"
echo "$out" | grep -q "sim1 (pid $sim_pid) died (killed by signal 9); restart 1 of 5 in 1 s" || fail "sim restart not logged"
echo "$out" | tail -n 1 | grep -qx "gamatr-launch: completed: $ITER of $ITER iterations, 2 restart(s) (learner 1, sim1 1)" || fail "last line: $(echo "$out" | tail -n 1)"
grep -q "^iter $ITER/$ITER" "$log" || fail "learner did not reach iteration $ITER"
# Every iteration started after the re-formed worker runs on both workers,
# and there is at least one.
starts=$(tail -n +"$formed" "$log" | grep -cE 'learner: iteration [0-9]+ ')
whole=$(tail -n +"$formed" "$log" | grep -cE 'learner: iteration [0-9]+ .* on 2 worker\(s\)')
((starts >= 1 && whole == starts)) || fail "$whole of $starts iterations after the re-formed worker on both workers"
[[ $(tail -n 1 "$work/run/learner.csv" | cut -d, -f3) == 2 ]] || fail "last iteration's groups: $(tail -n 1 "$work/run/learner.csv")"
n=$(sqlite3 "$work/run/monitor.db" "SELECT COUNT(DISTINCT labels) FROM metrics WHERE name = 'process_restarts' AND value = 1")
[[ $n == 2 ]] || fail "process_restarts metrics of value 1 in the monitor db: '$n'"
echo "crash: ok ($(echo "$out" | grep -c 'restart') restart lines; the killed sim's worker formed again within $((reform_s + 1)) s, $whole iterations on both workers after it)"

# --resume: the finished run continues for 2 more iterations in the same records.
GAMATR_BIN=$BIN "$here/deploy/gamatr-launch" --resume "$work/run" --iterations $((ITER + 2)) > "$work/launch.out" 2>&1
code=$?
[[ $code -eq 0 ]] || fail "resume exit $code"
tail -n 1 "$work/launch.out" | grep -qx "gamatr-launch: completed: $((ITER + 2)) of $((ITER + 2)) iterations, 0 restart(s)" || fail "resume last line: $(tail -n 1 "$work/launch.out")"
grep -q "^iter $((ITER + 2))/$((ITER + 2))" "$work/run/logs/learner.log" || fail "resumed run did not reach $((ITER + 2))"
echo "resume: ok"

# A learner that cannot start (a bad option) is named, with its log.
GAMATR_BIN=$BIN "$here/deploy/gamatr-launch" --workers 1 --envs 2 --iterations 2 --domain $dom \
  --http-port $port --run-dir "$work/bad" --set train.kl_threshold=-1 > "$work/launch.out" 2>&1
code=$?
[[ $code -eq 1 ]] && grep -qE 'learner (failed to start \(exit 2\)|\(pid [0-9]+\) exited with 2: its input was rejected)' "$work/launch.out" \
  && grep -q 'kl_threshold' "$work/launch.out" && ! grep -q 'restart 1 of' "$work/launch.out" \
  || fail "bad learner option: exit $code"
echo "bad start: ok"
