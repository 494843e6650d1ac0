#!/usr/bin/env bash
# Bus round trip beside its peer: `gamatr-bus ping` / `pong` against
# `ddsperf ping` / `pong`, each in both receive modes: waitset (a thread
# waits on the reader's WaitSet and wakes per sample) and listener (the
# reply is made in the data-available callback on Cyclone's receive
# thread: ddsperf's default mode, gamatr-bus --listener). The same Cyclone
# config for all (deploy/cyclonedds-loopback.xml unless --config), one pair
# of processes on localhost at a time; the four arms' order rotates with
# the repetition; REPS repetitions (default 5), payloads of 64 B, 64 KB and
# 1 MB.
#   - gamatr-bus: the median of --count round trips after --warmup;
#   - ddsperf: it prints, once a second, percentiles of half the round trip
#     ((now - sent) / 2 in its pong handler): the round trip is twice the
#     median of its per-second 50 % values (the first second dropped).
# Prints each repetition, then a table of the medians over the repetitions
# and the ratio of gamatr-bus to ddsperf in each mode.
#   bench/bus.sh [--reps 5] [--seconds 4] [--count 2000] [--config FILE]
set -uo pipefail
cd "$(dirname "$0")/.."
bin=${GAMATR_BIN:-build/bin}
reps=5 seconds=4 count=2000 config=$PWD/deploy/cyclonedds-loopback.xml
while (($#)); do
  case $1 in
    --reps) reps=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --count) count=$2; shift 2 ;;
    --config) config=$(realpath "$2"); shift 2 ;;
    *) echo "bus.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
command -v ddsperf > /dev/null || { echo "bus.sh: ddsperf not found (cyclonedds-tools)" >&2; exit 2; }
[[ -x $bin/gamatr-bus ]] || { echo "bus.sh: $bin/gamatr-bus not built" >&2; exit 2; }
[[ -f $config ]] || { echo "bus.sh: --config $config: no such file" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'pkill -P $$ 2>/dev/null; rm -rf "$tmp"' EXIT
source bench/lib.sh  # median
sizes=(64 65536 1048576)
declare -A ours peer
dom=$((100 + $$ % 50))

run_ddsperf() {  # run_ddsperf SIZE MODE -> round trip median, us
  local size=$1 mode=$2 d=$((dom++)) arg=""
  [[ $mode == waitset ]] && arg=waitset
  CYCLONEDDS_URI=file://$config ddsperf -i $d -D $((seconds + 3)) pong $arg > "$tmp/pong.txt" 2>&1 &
  local pp=$!
  sleep 0.5
  CYCLONEDDS_URI=file://$config ddsperf -i $d -D "$seconds" ping size "$size" $arg > "$tmp/ping.txt" 2>&1
  kill $pp 2>/dev/null; wait $pp 2>/dev/null
  grep -E " size $size mean " "$tmp/ping.txt" | tail -n +2 |
    sed -E 's/.* 50% ([0-9.]+)us.*/\1/' | median | awk '{ if ($1 != "") printf "%.1f", 2 * $1 }'
}

run_ours() {  # run_ours SIZE MODE -> round trip median, us
  local size=$1 mode=$2 d=$((dom++)) arg=""
  [[ $mode == listener ]] && arg=--listener
  "$bin/gamatr-bus" pong --domain $d --dds-config "file://$config" --timeout 120 $arg > /dev/null 2>&1 &
  local pp=$!
  sleep 0.5
  "$bin/gamatr-bus" ping --domain $d --dds-config "file://$config" --sizes "$size" \
    --count "$count" --warmup 200 $arg | awk '/^rtt_median_us:/ { print $2 }'
  kill $pp 2>/dev/null; wait $pp 2>/dev/null
}

arms=(ours:waitset peer:waitset ours:listener peer:listener)
declare -A res
for ((r = 1; r <= reps; r++)); do
  for s in "${sizes[@]}"; do
    line="rep $r size $s:"
    for ((i = 0; i < ${#arms[@]}; i++)); do
      arm=${arms[$(( (i + r) % ${#arms[@]} ))]}
      who=${arm%%:*} mode=${arm#*:}
      if [[ $who == ours ]]; then v=$(run_ours "$s" "$mode"); else v=$(run_ddsperf "$s" "$mode"); fi
      [[ -n $v ]] || { echo "bus.sh: repetition $r size $s $arm: no result" >&2; exit 1; }
      res[$arm:$s]+="$v "
      line+=" $arm $v us,"
    done
    echo "${line%,}" >&2
  done
done
med() { tr ' ' '\n' <<< "$1" | grep . | median; }
echo "| payload | mode | gamatr-bus round trip, median (us) | ddsperf round trip, median (us) | ratio | gamatr-bus reps | ddsperf reps |"
echo "|---|---|---|---|---|---|---|"
for s in "${sizes[@]}"; do
  for mode in waitset listener; do
    mo=$(med "${res[ours:$mode:$s]}") mp=$(med "${res[peer:$mode:$s]}")
    ratio=$(awk -v a="$mo" -v b="$mp" 'BEGIN { printf "%.2f", a / b }')
    echo "| $s B | $mode | $mo | $mp | $ratio | ${res[ours:$mode:$s]}| ${res[peer:$mode:$s]}|"
  done
done
