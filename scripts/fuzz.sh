#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, -fsanitize=fuzzer,address,undefined)
# into ${GAMATR_ASAN_BUILD_DIR:-build-asan} and runs each from its
# committed corpus (tests/fuzz/<target>/) for --seconds S or --runs N
# executions, whichever ends first. A finding is written as
# tests/fuzz/<target>/crash-* (or leak-*, timeout-*) and fails the run; new
# coverage goes to a scratch corpus only. Prints one line per target:
# executions, executions per second, corpus size.
#
#   scripts/fuzz.sh [--seconds 20] [--runs 0 (unbounded)] [TARGET ...]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=20 runs=0 targets=()
while (($#)); do
  case $1 in
    --seconds) seconds=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    -*) echo "fuzz.sh: unknown argument $1" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done
((${#targets[@]})) || targets=(envelope_fuzz trajectory_fuzz weights_fuzz eval_fuzz config_fuzz)
# The ASan+UBSan build of scripts/sanitize.sh: one build of the libraries
# serves the fuzz targets and the sanitized tests.
dir=$(scripts/sanitize.sh configure asan)
cmake --build "$dir" -j "$(nproc)" --target gamatr_fuzz_all
scratch=$(mktemp -d /tmp/gamatr-fuzz-XXXX)
trap 'rm -rf "$scratch"' EXIT
failed=0
for t in "${targets[@]}"; do
  seeds=tests/fuzz/$t
  mkdir -p "$scratch/$t"
  log="$scratch/$t.log"
  set +e
  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    "$dir/fuzz/$t" -max_total_time="$seconds" -runs="${runs/#0/-1}" -timeout=10 \
    -rss_limit_mb=4096 -max_len=65536 -print_final_stats=1 \
    -artifact_prefix="$seeds/" "$scratch/$t" "$seeds" > "$log" 2>&1
  code=$?
  set -e
  execs=$(sed -nE 's/^stat::number_of_executed_units: *([0-9]+).*/\1/p' "$log")
  rate=$(sed -nE 's/^stat::average_exec_per_sec: *([0-9]+).*/\1/p' "$log")
  corpus=$(find "$scratch/$t" -type f | wc -l)
  if ((code != 0)); then
    failed=$((failed + 1))
    echo "fuzz: $t FAILED (exit $code) after ${execs:-?} executions; see below"
    grep -E '^==[0-9]+==|runtime error|SUMMARY|artifact' "$log" | head -n 20
  else
    echo "fuzz: $t ${execs:-?} executions, ${rate:-?}/s, $corpus new corpus inputs, 0 findings"
  fi
done
((failed == 0))
