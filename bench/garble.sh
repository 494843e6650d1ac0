#!/usr/bin/env bash
# Garbled traffic at volume: tests/garble_test.sh with COUNT samples per
# topic (default 100000) into a live run; prints the garbler's report and
# the test's summary line. Usage: bench/garble.sh [--count N] [--bin DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
count=100000 bin="$here/build/bin"
while (($#)); do
  case $1 in
    --count) count=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    *) echo "bench/garble.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
export GAMATR_BIN=$bin COUNT=$count KEEP=1
out=$(bash "$here/tests/garble_test.sh")
echo "$out"
dir=$(ls -dt /tmp/gamatr-garble-* | head -n 1)
cat "$dir/garble.out"
rm -rf "$dir"
[[ $out == garble:* ]]
