#!/usr/bin/env bash
# Fuzzing benchmark (not a test): every fuzz target for 1e6 executions or
# 10 minutes, whichever ends first (scripts/fuzz.sh); findings land in
# tests/fuzz/<target>/ and fail the run.
#
#   bench/fuzz.sh [--runs 1000000] [--seconds 600] [TARGET ...]
set -euo pipefail
cd "$(dirname "$0")/.."
runs=1000000 seconds=600 args=()
while (($#)); do
  case $1 in
    --runs) runs=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    *) args+=("$1"); shift ;;
  esac
done
exec scripts/fuzz.sh --runs "$runs" --seconds "$seconds" "${args[@]}"
