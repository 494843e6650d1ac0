#!/usr/bin/env bash
# deploy/gamatr-launch under failure: the learner gets SIGKILL at iteration
# 2 of 5; the launcher restarts it, the run continues from the checkpoint to
# iteration 5, the sims keep their PIDs, the restart is recorded as a
# metric, and the last line says the run completed. Then a run whose
# learner cannot start is reported as such, and --resume continues a
# finished run to more iterations.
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
GAMATR_BIN=$BIN "$here/deploy/gamatr-launch" --algo ga-matr --workers 1 --envs 4 --iterations 5 \
  --domain $dom --http-port $port --run-dir "$work/run" "${SETS[@]}" > "$work/launch.out" 2>&1 &
launch_pid=$!
wait_for 120 "$work/run/logs/learner.log" '^iter 2/5' || fail "no iteration 2"
sims_before=$(grep '^sim' "$work/run/pids" | sort)
learner_pid=$(grep '^learner ' "$work/run/pids" | tail -n 1 | cut -d' ' -f2)
kill -9 "$learner_pid"
wait "$launch_pid"; code=$?
launch_pid=""
out=$(cat "$work/launch.out")
[[ $code -eq 0 ]] || fail "launcher exit $code"
echo "$out" | grep -q "learner (pid $learner_pid) died (killed by signal 9); restart 1 of 5 in 1 s" || fail "restart not logged"
echo "$out" | grep -q '^gamatr-launch: learner restarted (pid [0-9]*)$' || fail "restart pid not logged"
echo "$out" | tail -n 1 | grep -qx 'gamatr-launch: completed: 5 of 5 iterations, 1 restart(s) (learner 1)' || fail "last line: $(echo "$out" | tail -n 1)"
grep -q '^iter 5/5' "$work/run/logs/learner.log" || fail "learner did not reach iteration 5"
# Killed after "iter 2": the checkpoint of 1 or 2, or of 3 when the kill fell
# between iteration 3's checkpoint and its log line.
grep -qE 'resumed from .* at iteration [123]' "$work/run/logs/learner.log" || fail "learner did not resume from its checkpoint"
[[ "$(grep '^sim' "$work/run/pids" | sort)" == "$sims_before" ]] || fail "a sim was restarted: $(cat "$work/run/pids")"
[[ $(grep -c 'waiting for a slot' "$work/run/logs/sim-0.log") -eq 1 ]] || fail "sim 0 started twice"
n=$(sqlite3 "$work/run/monitor.db" "SELECT MAX(value) FROM metrics WHERE name = 'process_restarts'")
[[ $n == 1 || $n == 1.0 ]] || fail "process_restarts metric in the monitor db: '$n'"
echo "crash: ok ($(echo "$out" | grep -c 'restart') restart lines)"

# --resume: the finished run continues to 7 iterations in the same records.
GAMATR_BIN=$BIN "$here/deploy/gamatr-launch" --resume "$work/run" --iterations 7 > "$work/launch.out" 2>&1
code=$?
[[ $code -eq 0 ]] || fail "resume exit $code"
tail -n 1 "$work/launch.out" | grep -qx 'gamatr-launch: completed: 7 of 7 iterations, 0 restart(s)' || fail "resume last line: $(tail -n 1 "$work/launch.out")"
grep -q '^iter 7/7' "$work/run/logs/learner.log" || fail "resumed run did not reach 7"
echo "resume: ok"

# A learner that cannot start (a bad option) is named, with its log.
GAMATR_BIN=$BIN "$here/deploy/gamatr-launch" --workers 1 --envs 2 --iterations 2 --domain $dom \
  --http-port $port --run-dir "$work/bad" --set train.kl_threshold=-1 > "$work/launch.out" 2>&1
code=$?
[[ $code -eq 1 ]] && grep -qE 'learner (failed to start \(exit 2\)|\(pid [0-9]+\) exited with 2: its input was rejected)' "$work/launch.out" \
  && grep -q 'kl_threshold' "$work/launch.out" && ! grep -q 'restart 1 of' "$work/launch.out" \
  || fail "bad learner option: exit $code"
echo "bad start: ok"
