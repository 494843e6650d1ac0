#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite: ctest in
# the Release build, then every libFuzzer target for 20 s from its corpus
# (scripts/fuzz.sh; an ASan+UBSan clang build in build-fuzz).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
ctest --test-dir "${GAMATR_BUILD_DIR:-build}" --output-on-failure -j "$(nproc)"
scripts/fuzz.sh --seconds "${GAMATR_FUZZ_SECONDS:-20}"
