#!/usr/bin/env bash
# Memory of the process set (not a test): a launcher run of ALGO on SCENARIO
# with W workers x K envs for ITERATIONS iterations; every second the peak
# resident set (VmHWM) of the learner, the monitor and every sim is read
# from /proc; prints the largest of each role at the end, in MiB.
#
#   bench/memory.sh [--algo ga-matr] [--scenario paper-4x16] [--workers 4]
#                   [--envs 16] [--iterations 3] [--set KEY=VALUE ...]
set -uo pipefail
cd "$(dirname "$0")/.."
bin=${GAMATR_BIN:-build/bin}
algo=ga-matr scenario=paper-4x16 W=4 K=16 iters=3
sets=()
while (($#)); do
  case $1 in
    --algo) algo=$2; shift 2 ;;
    --scenario) scenario=$2; shift 2 ;;
    --workers) W=$2; shift 2 ;;
    --envs) K=$2; shift 2 ;;
    --iterations) iters=$2; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    *) echo "memory.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
work=$(mktemp -d /tmp/gamatr-mem-XXXX)
launch_pid=""
trap '[[ -n $launch_pid ]] && kill -TERM "$launch_pid" 2>/dev/null; wait 2>/dev/null; rm -rf "$work"' EXIT
GAMATR_BIN=$bin deploy/gamatr-launch --algo "$algo" --scenario "$scenario" --workers "$W" --envs "$K" \
  --iterations "$iters" "${sets[@]}" --max-restarts 0 --domain $((100 + $$ % 100)) --http-port 0 \
  --run-dir "$work/run" > "$work/launch.out" 2>&1 &
launch_pid=$!
declare -A peak
while kill -0 "$launch_pid" 2>/dev/null; do
  if [[ -f $work/run/pids ]]; then
    while read -r name pid; do
      kb=$(awk '/^VmHWM:/ { print $2 }' "/proc/$pid/status" 2>/dev/null)
      [[ -n $kb ]] || continue
      role=${name%%-*}; role=${role%%[0-9]*}
      ((kb > ${peak[$role]:-0})) && peak[$role]=$kb
    done < "$work/run/pids"
  fi
  sleep 1
done
wait "$launch_pid"; code=$?
launch_pid=""
echo "memory: $algo $scenario, $W workers x $K envs, $iters iterations ${sets[*]}: $(tail -n 1 "$work/launch.out")"
for role in learner monitor sim; do
  awk -v r="$role" -v kb="${peak[$role]:-0}" 'BEGIN { printf "peak RSS %-8s %7.1f MiB\n", r, kb / 1024 }'
done
exit $code
