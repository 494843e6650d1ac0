#!/usr/bin/env bash
# Env kernel benchmark (not a test): `gamatr-env bench` (random feasible
# joint actions, observations built) on one core, as UAV-steps per second
# and ns per UAV-step, median of --reps runs of --seconds each:
#   - paper-4x16 at K = 1, 16, 64, 1024 envs;
#   - M x N from 2 x 8 to 64 x 1024 at K = 16 (K = 1 from 16 x 256 up);
# With --baseline BIN (a gamatr-env built from another commit) every row
# alternates the baseline and this build and adds their ratio; before that,
# both builds' digests (gamatr-env digest: all, state, observations) are
# compared on three scenarios, which says whether the two kernels compute
# the same bits.
#
# --cpu-time reports UAV-steps per CPU second of the process instead of
# per wall-clock second: the figure to compare on a machine that other work
# shares, where the wall-clock rate counts the time spent waiting for a core.
#
# --instructions reports instructions per UAV-step instead, counted by
# valgrind's callgrind: a 2 s run less a run of no steps, so the set-up
# cancels; once per row, as the count does not depend on the machine's
# load. Needs valgrind; under callgrind the AVX2 clones run at most.
#
#   bench/env.sh [--baseline BIN] [--reps 3] [--seconds 2] [--quick]
#                [--cpu-time | --instructions]
# Every run is pinned to one core (GAMATR_BENCH_CPU, default the last).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${GAMATR_BIN:-build/bin}/gamatr-env
cpu=${GAMATR_BENCH_CPU:-$(( $(nproc) - 1 ))}  # the core every run is pinned to
baseline="" reps=3 seconds=2 quick=0 field=uav_steps_per_s unit=UAV-steps/s instructions=0
while (($#)); do
  case $1 in
    --baseline) baseline=$2; shift 2 ;;
    --reps) reps=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --quick) quick=1; shift ;;
    --cpu-time) field=uav_steps_per_cpu_s unit=UAV-steps/CPU-s; shift ;;
    --instructions) instructions=1; reps=1; shift ;;
    *) echo "env.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
[[ -x $bin ]] || { echo "env.sh: $bin not built" >&2; exit 2; }
[[ -z $baseline || -x $baseline ]] || { echo "env.sh: --baseline $baseline is not executable" >&2; exit 2; }
source bench/lib.sh  # median
rate() {  # rate BIN ARGS... -> UAV-steps/s
  local b=$1; shift
  taskset -c "$cpu" "$b" bench --seconds "$seconds" "$@" | awk -v f="$field:" '$1 == f { print $2 }'
}
instr() {  # instr BIN ARGS... -> instructions per UAV-step
  local b=$1; shift
  local out ir steps sec ir1="" st1=""
  out=$(mktemp -d)
  for sec in 0 2; do
    valgrind --tool=callgrind --callgrind-out-file="$out/cg" "$b" bench --seconds "$sec" "$@" \
      > "$out/txt" 2> "$out/err"
    ir=$(awk '/Collected :/ { print $NF }' "$out/err")
    # UAV-steps = rate x the seconds the bench printed.
    steps=0
    ((sec)) && steps=$(awk '/^scenario/ { for (i = 1; i <= NF; ++i) if ($i ~ /^seconds=/) { split($i, f, "="); s = f[2] } }
                 $1 == "uav_steps_per_s:" { printf "%.0f", $2 * s }' "$out/txt")
    if [[ -z $ir1 ]]; then ir1=$ir st1=$steps; fi
  done
  rm -rf "$out"
  awk -v a="$ir1" -v b="$ir" -v x="$st1" -v y="$steps" 'BEGIN { printf "%.0f", (b - a) / (y - x) }'
}
if ((instructions)); then
  command -v valgrind > /dev/null || { echo "env.sh: --instructions needs valgrind" >&2; exit 2; }
  rate() { instr "$@"; }
fi
if [[ -n $baseline ]]; then
  for s in "--scenario paper-2x8" "--scenario paper-4x16" \
           "--scenario paper-4x16 --set random_order=true --set reward=system"; do
    # Every digest line: the whole rollout, and (builds that split it) the
    # state (rewards, rates, positions) and the observations apart.
    # shellcheck disable=SC2086
    a=$("$baseline" digest $s --envs 3 --steps 1200 2>/dev/null | grep '^digest' || echo "digest: (none)")
    # shellcheck disable=SC2086
    b=$("$bin" digest $s --envs 3 --steps 1200 | grep '^digest')
    while read -r key value; do
      old=$(awk -v k="$key" '$1 == k { print $2 }' <<< "$a")
      key=${key%:}
      echo "$key [$s]: baseline ${old:-(none)} this $value $([[ $old == "$value" ]] && echo same || echo DIFFERENT)"
    done <<< "$b"
  done
fi
rows=("paper-4x16 K=1|--scenario paper-4x16 --envs 1"
      "paper-4x16 K=16|--scenario paper-4x16 --envs 16"
      "paper-4x16 K=64|--scenario paper-4x16 --envs 64"
      "paper-4x16 K=1024|--scenario paper-4x16 --envs 1024"
      "2x8 K=16|--scenario paper-2x8 --envs 16"
      "8x64 K=16|--scenario paper-4x16 --set M=8 --set N=64 --envs 16"
      "16x256 K=1|--scenario paper-4x16 --set M=16 --set N=256 --envs 1"
      "64x1024 K=1|--scenario paper-4x16 --set M=64 --set N=1024 --envs 1")
((quick)) && rows=("${rows[1]}")
if ((instructions)); then
  if [[ -n $baseline ]]; then
    printf '| case | baseline instructions/UAV-step | this instructions/UAV-step | baseline / this |\n|---|---|---|---|\n'
  else
    printf '| case | instructions/UAV-step |\n|---|---|\n'
  fi
elif [[ -n $baseline ]]; then
  printf '| case | baseline %s | this %s | this ns/UAV-step | this / baseline |\n|---|---|---|---|---|\n' "$unit" "$unit"
else
  printf '| case | %s | ns/UAV-step |\n|---|---|---|\n' "$unit"
fi
for row in "${rows[@]}"; do
  name=${row%%|*} args=${row#*|}
  this=() base=()
  for _ in $(seq "$reps"); do
    # shellcheck disable=SC2086
    [[ -n $baseline ]] && base+=("$(rate "$baseline" $args)")
    # shellcheck disable=SC2086
    this+=("$(rate "$bin" $args)")
  done
  t=$(printf '%s\n' "${this[@]}" | median)
  if ((instructions)); then
    if [[ -n $baseline ]]; then
      printf '| %s | %s | %s | %.3f |\n' "$name" "${base[0]}" "$t" "$(awk -v t="$t" -v b="${base[0]}" 'BEGIN { print b / t }')"
    else
      printf '| %s | %s |\n' "$name" "$t"
    fi
    continue
  fi
  ns=$(awk -v r="$t" 'BEGIN { printf "%.0f", 1e9 / r }')
  if [[ -n $baseline ]]; then
    b=$(printf '%s\n' "${base[@]}" | median)
    printf '| %s | %.0f | %.0f | %s | %.2f |\n' "$name" "$b" "$t" "$ns" "$(awk -v t="$t" -v b="$b" 'BEGIN { print t / b }')"
  else
    printf '| %s | %.0f | %s |\n' "$name" "$t" "$ns"
  fi
done
