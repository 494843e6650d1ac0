# Sourced by the tests that drive a whole launcher run (chaos_test.sh,
# garble_test.sh): `launcher_run NAME TAIL` makes the work directory
# /tmp/gamatr-NAME-XXXX with the run directory $run in it, and installs
# cleanup (the launcher, then every process it started; the work directory
# unless KEEP is set) and fail MESSAGE (prints it and the last TAIL lines
# of $work/launch.out, exits 1). The test sets launch_pid when it starts
# the launcher. `launch_small DOMAIN [ARGS...]` starts a small endless run
# in the background (ARGS go to the launcher) (hatrpo, paper-2x8 at T_max 100, 1 worker x 2 sims, small nets,
# no restarts, monitor on any port); `iteration` prints the learner's last
# iteration, `wait_iteration N` waits up to 180 s for it to reach N, and
# `monitor_port` prints the monitor's HTTP port.
launcher_run() {
  work=$(mktemp -d "/tmp/gamatr-$1-XXXX")
  run="$work/run"
  launch_pid=""
  fail_tail=$2
  trap cleanup EXIT
}
cleanup() {
  [[ -n $launch_pid ]] && kill -TERM "$launch_pid" 2>/dev/null
  wait 2>/dev/null
  [[ -f $run/pids ]] && while read -r _ p; do kill -9 "$p" 2>/dev/null; done < "$run/pids"
  [[ -z ${KEEP:-} ]] && rm -rf "$work"
}
fail() { echo "FAIL: $*"; tail -n "$fail_tail" "$work/launch.out"; exit 1; }
launch_small() {
  GAMATR_BIN=$BIN "$here/deploy/gamatr-launch" --algo hatrpo --workers 1 --envs 2 \
    --iterations 100000 --max-restarts 0 --domain "$1" --http-port 0 --run-dir "$run" \
    --set T_max=100 --set train.actor_hidden=32 --set train.critic_hidden=32 --set train.embed=16 \
    "${@:2}" > "$work/launch.out" 2>&1 &
  launch_pid=$!
}
iteration() { local k; k=$(grep -oE "^iter [0-9]+" "$run/logs/learner.log" 2>/dev/null | tail -n 1 | cut -d" " -f2); echo "${k:-0}"; }
wait_iteration() {
  local deadline=$((SECONDS + 180))
  until (( $(iteration) >= $1 )); do
    ((SECONDS < deadline)) && kill -0 "$launch_pid" 2>/dev/null || fail "no iteration $1"
    sleep 0.2
  done
}
monitor_port() { grep -oE 'dashboard http://127.0.0.1:[0-9]+' "$run/logs/monitor.log" | tail -n 1 | sed 's/.*://'; }
