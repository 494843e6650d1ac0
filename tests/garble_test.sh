#!/usr/bin/env bash
# Garbled traffic into a live run: a launcher run (paper-2x8, 1 worker x 2
# sims) takes COUNT (600) garbled samples on each of the 7 topics its
# processes receive (gamatr-bus garble: truncated, bit-flipped, wrong
# schema, wrong version, inconsistent, huge declared size). Then:
#   - no process died (no restart) and training went on;
#   - every receiver of each topic - the learner (hello, trajectory), both
#     sims (control, weights, pairing), the monitor (metrics, hello, trace) -
#     counted exactly the garbler's samples, by reason, as the monitor's
#     /metrics shows them (gamatr_rejected_messages_total).
# Prints one summary line. bench/garble.sh runs COUNT=100000.
set -u
BIN="${GAMATR_BIN:?}"
here=$(cd "$(dirname "$0")/.." && pwd)
COUNT=${COUNT:-600}
. "$here/tests/launcher_run.sh"
launcher_run garble 5
dom=$(( 10 + ($$ + 97) % 200 ))
launch_small "$dom"
wait_iteration 3
before=$(iteration)
"$BIN/gamatr-bus" garble --domain "$dom" --prefix "g$dom" --count "$COUNT" > "$work/garble.out" 2>&1 ||
  fail "garble: $(tail -n 3 "$work/garble.out")"
# Training goes on; the sims report their counts at their next window ends.
after=$(iteration)
wait_iteration $((after + 5))
port=$(monitor_port)
[[ -n $port ]] || fail "no monitor port"
exec 3<>"/dev/tcp/127.0.0.1/$port"
printf 'GET /metrics HTTP/1.0\r\nHost: localhost\r\n\r\n' >&3
metrics=$(cat <&3); exec 3<&-
restarts=$(echo "$metrics" | awk '/^gamatr_process_restarts_total/ { s += $2 } END { print s + 0 }')
((restarts == 0)) || fail "$restarts process restarts"
for p in $(cut -d' ' -f2 "$run/pids"); do kill -0 "$p" 2>/dev/null || fail "pid $p is gone"; done

# Expected per topic and reason, from the garbler's report.
declare -A want
while read -r line; do
  topic=$(echo "$line" | sed -E 's/^garble: ([a-z]+):.*/\1/')
  for r in schema version checksum bytes inconsistent; do
    want[$topic/$r]=$(echo "$line" | sed -E "s/.* $r ([0-9]+).*/\1/")
  done
  [[ $line == *" accepted 0" ]] || fail "the garbler made an acceptable sample: $line"
done < <(grep '^garble: ' "$work/garble.out")
checked=0
check() {  # check PROCESS TOPIC
  for r in schema version checksum bytes inconsistent; do
    got=$(echo "$metrics" | grep -F "gamatr_rejected_messages_total{process=\"$1\",reason=\"$r\",topic=\"$2\"}" | awk '{ print $2 }')
    [[ ${got:-0} == "${want[$2/$r]}" ]] || fail "$1 $2 $r: counted ${got:-0}, sent ${want[$2/$r]}"
    checked=$((checked + 1))
  done
}
for t in hello trajectory; do check learner "$t"; done
for s in sim/0/0 sim/0/1; do for t in control weights pairing; do check "$s" "$t"; done; done
for t in metrics hello trace; do check monitor "$t"; done
total=$(awk '/^garble: / { print }' "$work/garble.out" | wc -l)
echo "garble: $COUNT samples x $total topics, $checked counts (process, topic, reason) all equal to the garbler's, 0 restarts, iterations $before -> $(iteration)"
