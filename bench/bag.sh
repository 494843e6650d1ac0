#!/usr/bin/env bash
# Recording the README main job (deploy/gamatr-launch defaults: ga-matr,
# paper-2x8, 2 workers x 2 sims x 20 envs, 10-step windows) with
# `gamatr-bus record --all`: three arms alternated, REPS repetitions
# (default 3): no recorder, a recorder storing payloads as they are, a
# recorder with zstd (level 3). Per arm, medians of the run's samples/s
# (UAV-steps over the learner's summed iteration seconds) and of the bag's
# bytes per iteration; each recording's counts against the writers' (the
# protocol's: pairing W x M x steps, trajectory W x M x iterations, weights
# M x (iterations + 1), metrics as many as the live monitor recorded).
# Then, on the last zstd bag: `gamatr-learner --replay` (iterations
# identical, its time against the live run's) and `gamatr-bus play
# --rate 1` (the timing error per message).
#   bench/bag.sh [--iterations 600] [--reps 3] [--bin DIR]
set -uo pipefail
cd "$(dirname "$0")/.."
bin=build/bin iters=600 reps=3 W=2 M=2 steps=10
while (($#)); do
  case $1 in
    --iterations) iters=$2; shift 2 ;;
    --reps) reps=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    *) echo "bag.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
source bench/lib.sh  # median
tmp=$(mktemp -d /tmp/gamatr-bench-bag-XXXX)
trap 'pkill -P $$ 2>/dev/null; [[ -z ${KEEP:-} ]] && rm -rf "$tmp"' EXIT
declare -A rate size
lost=0
for ((r = 1; r <= reps; ++r)); do
  for arm in none plain zstd; do
    dom=$((170 + r))
    d="$tmp/$arm-$r"
    rec=""
    if [[ $arm != none ]]; then
      comp=none; [[ $arm == zstd ]] && comp=zstd
      "$bin/gamatr-bus" record --domain $dom --prefix "g$dom" --all --compress $comp \
        --out "$d.bag" --quiet > "$d.record" 2>&1 &
      rec=$!
    fi
    # The recorder arms' runs wait for it (--recorders 1) before their first
    # publications.
    GAMATR_BIN=$bin deploy/gamatr-launch --iterations "$iters" --http-port 0 --domain $dom \
      --run-dir "$d" --recorders $([[ -n $rec ]] && echo 1 || echo 0) > "$d.launch" 2>&1 ||
      { echo "bag.sh: the launcher run $arm $r failed: $(tail -n 1 "$d.launch")" >&2; exit 1; }
    rate[$arm]+="$(awk -F, -v m=$M 'NR > 1 { n += $8 * m; s += $6 } END { printf "%.0f", n / s }' "$d/learner.csv") "
    if [[ -n $rec ]]; then
      kill -INT $rec; wait $rec
      size[$arm]+="$(( $(stat -c %s "$d.bag") / iters )) "
      count() { sed -nE "s/^recorded: $1 samples=([0-9]+).*/\1/p" "$d.record"; }
      live=$(sqlite3 "$d/monitor.db" "select count(*) from metrics")
      for pair in "pairing $((W * M * iters * steps))" "trajectory $((W * M * iters))" \
                  "weights $((M * (iters + 1)))" "metrics $live"; do
        set -- $pair
        got=$(count "$1")
        ((got == $2)) || { echo "bag.sh: $arm $r: $1 recorded $got, written $2"; lost=$((lost + 1)); }
      done
    fi
    echo "bag.sh: $arm rep $r: $(echo "${rate[$arm]}" | awk '{ print $NF }') samples/s" >&2
  done
done
base=$(echo ${rate[none]} | tr ' ' '\n' | median)
echo "main job, $iters iterations, medians of $reps (samples/s over the learner's iteration seconds):"
printf "%-22s %12s %10s %16s\n" arm samples/s "vs none" "bag B/iteration"
for arm in none plain zstd; do
  m=$(echo ${rate[$arm]} | tr ' ' '\n' | median)
  s=$([[ $arm == none ]] && echo - || echo ${size[$arm]} | tr ' ' '\n' | median)
  printf "%-22s %12s %10s %16s\n" "$arm" "$m" "$(awk -v a="$m" -v b="$base" 'BEGIN { printf "%+.1f %%", 100 * (a - b) / b }')" "$s"
  echo "  runs: ${rate[$arm]}"
done
echo "recordings that lost messages: $lost of $((2 * reps))"
bag="$tmp/zstd-$reps.bag"
"$bin/gamatr-learner" --replay "$bag" | tail -n 2
# Play at rate 1 with no readers: the player's own schedule error.
"$bin/gamatr-bus" play "$bag" --domain 179 --prefix p179 --rate 1 | grep -E "^timing"
