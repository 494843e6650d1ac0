#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite: ctest in
# the Release build; the unit and integration tests again in an ASan+UBSan
# clang build (scripts/sanitize.sh asan, build-asan); every libFuzzer
# target for 20 s from its corpus (scripts/fuzz.sh, the same build); the
# bus and runtime tests in a TSan build (scripts/sanitize.sh tsan,
# build-tsan).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
# Every stage runs; the failed ones are named at the end.
failed=()
stage() {  # stage NAME CMD...
  local name=$1; shift
  echo "== $name"
  "$@" || failed+=("$name")
}
stage "ctest (Release)" ctest --test-dir "${GAMATR_BUILD_DIR:-build}" --output-on-failure -j "$(nproc)"
stage "ASan+UBSan tests" scripts/sanitize.sh asan
stage "fuzz" scripts/fuzz.sh --seconds "${GAMATR_FUZZ_SECONDS:-20}"
stage "TSan tests" scripts/sanitize.sh tsan
if ((${#failed[@]})); then
  echo "test.sh: failed: $(IFS=,; echo "${failed[*]}")" >&2
  exit 1
fi
echo "test.sh: all stages passed"
