#!/usr/bin/env bash
# The update benchmark: `gamatr-train --bench-update U` (default 3) on one
# collected batch, binaries alternated round by round. By default paper-2x8, 2 agents
# x 4,000 samples (one batch of 4 whole episodes) for hatrpo and ga-matr at
# 1 and 2 torch threads; --scenario, --algos, --envs and --steps choose
# another batch (the grid's: --envs 40 --steps 10). Prints each round's
# median update and phases, then the median of the rounds and the fastest
# single update (the one least disturbed by a noisy machine).
#
#   bench/update.sh [--rounds R] [--threads "1 2"] [--scenario S]
#       [--algos "hatrpo ga-matr"] [--envs E --steps T] [--updates U]
#       NAME=BINDIR[@CORETYPE] [NAME=BINDIR[@CORETYPE]...]
set -euo pipefail
source "$(dirname "$0")/lib.sh"
rounds=3 threads="1 2" builds=() scenario=paper-2x8 algos="hatrpo ga-matr" envs=4 steps=0 updates=3
while (($#)); do
  case $1 in
    --rounds) rounds=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --scenario) scenario=$2; shift 2 ;;
    --algos) algos=$2; shift 2 ;;
    --envs) envs=$2; shift 2 ;;
    --steps) steps=$2; shift 2 ;;
    --updates) updates=$2; shift 2 ;;
    *=*) builds+=("$1"); shift ;;
    *) echo "update.sh: unknown argument '$1' (NAME=BINDIR, --rounds, --threads, --scenario, --algos, --envs, --steps, --updates)" >&2; exit 2 ;;
  esac
done
((${#builds[@]})) || { echo "update.sh: name at least one NAME=BINDIR" >&2; exit 2; }
dir_of() { local d=${1#*=}; echo "${d%%@*}"; }
core_of() { local d=${1#*=}; [[ $d == *@* ]] && echo "${d#*@}"; return 0; }
for b in "${builds[@]}"; do
  [[ -x $(dir_of "$b")/gamatr-train ]] || { echo "update.sh: $(dir_of "$b")/gamatr-train not executable" >&2; exit 2; }
done
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for ((r = 1; r <= rounds; ++r)); do
  for algo in $algos; do
    for t in $threads; do
      for b in "${builds[@]}"; do
        name=${b%%=*} dir=$(dir_of "$b") core=$(core_of "$b")
        env ${core:+OPENBLAS_CORETYPE=$core} "$dir/gamatr-train" --scenario "$scenario" --algo "$algo" --envs "$envs" \
          --seed 1 --bench-update "$updates" --set train.rollout_steps="$steps" \
          --set train.threads="$t" > "$out/log" 2>&1
        line=$(grep '^median' "$out/log")
        echo "round $r $algo threads=$t $name: $line"
        echo "$line" > "$out/$algo-$t-$name-$r"
        grep -o 'blas=[^ ]*' "$out/log" | head -n 1 | cut -d= -f2 > "$out/blas-$name"
        grep '^update ' "$out/log" | awk '{ print $4 }' >> "$out/all-$algo-$t-$name"
      done
    done
  done
done
echo
echo "$scenario, $envs envs x ${steps/#0/whole-episode} steps, $rounds rounds of $updates updates"
echo
echo "| algo | threads | build | BLAS kernels | total | values | actors | critic | rounds' totals | fastest update |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for algo in $algos; do
  for t in $threads; do
    for b in "${builds[@]}"; do
      name=${b%%=*}
      files=("$out/$algo-$t-$name-"*)
      col() { cat "${files[@]}" | awk -v k="$1" '{ for (i = 1; i < NF; ++i) if ($i == k) print $(i + 1) }' | median; }
      totals=$(cat "${files[@]}" | awk '{ for (i = 1; i < NF; ++i) if ($i == "total") printf "%s ", $(i + 1) }')
      fastest=$(sort -n "$out/all-$algo-$t-$name" | head -n 1)
      blas=$(cat "$out/blas-$name" 2> /dev/null)
      echo "| $algo | $t | $name | ${blas:--} | $(col total) | $(col values) | $(col actors) | $(col critic) | ${totals% } | $fastest |"
    done
  done
done
