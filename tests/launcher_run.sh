# Sourced by the tests that drive a whole launcher run (chaos_test.sh,
# garble_test.sh): `launcher_run NAME TAIL` makes the work directory
# /tmp/gamatr-NAME-XXXX with the run directory $run in it, and installs
# cleanup (the launcher, then every process it started; the work directory
# unless KEEP is set) and fail MESSAGE (prints it and the last TAIL lines
# of $work/launch.out, exits 1). The test sets launch_pid when it starts
# the launcher.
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
