#!/usr/bin/env bash
# Sanitizer builds (clang) and the tests they run.
#
#   scripts/sanitize.sh asan   ASan+UBSan build in ${GAMATR_ASAN_BUILD_DIR:-build-asan}
#                              (shared with scripts/fuzz.sh: the libraries carry
#                              libFuzzer coverage too); runs the unit and
#                              integration tests, all but the labels in
#                              GAMATR_ASAN_EXCLUDE (default
#                              compose|chaos|netfault|disk: the compose test
#                              runs the Release images, the chaos soak's 20
#                              kills repeat the single-kill integration
#                              tests that do run here, for the time of all
#                              the rest, and the network and disk fault
#                              runs' error paths run here in unit tests).
#   scripts/sanitize.sh tsan   TSan build in ${GAMATR_TSAN_BUILD_DIR:-build-tsan}
#                              of the bus and runtime tests; runs them.
#   scripts/sanitize.sh configure asan|tsan
#                              configures the build directory (if it is not)
#                              and prints its path.
#
# Any report fails the run: UBSan halts on its first finding, ASan and LSan
# exit non-zero, TSan exits 66.
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-}
jobs=$(nproc)
clang=(-DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++)
supp=$PWD/tests/sanitizers

# configure asan|tsan: configures the directory once; prints its path.
configure() {
  local dir flags
  case $1 in
    asan) dir=${GAMATR_ASAN_BUILD_DIR:-build-asan} flags=(-DGAMATR_FUZZ=ON) ;;
    tsan) dir=${GAMATR_TSAN_BUILD_DIR:-build-tsan} flags=(-DGAMATR_TSAN=ON) ;;
    *) echo "sanitize.sh: configure asan|tsan, not '$1'" >&2; exit 2 ;;
  esac
  if [[ ! -f $dir/build.ninja ]]; then
    cmake -S . -B "$dir" -G Ninja "${clang[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      "${flags[@]}" -DGAMATR_BUILD_TESTS=ON > /dev/null
  fi
  echo "$dir"
}

case $mode in
  configure)
    configure "${2:-}"
    ;;
  asan)
    dir=$(configure asan)
    cmake --build "$dir" -j "$jobs"
    export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=0
    export LSAN_OPTIONS=suppressions=$supp/lsan.supp:print_suppressions=0
    export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1:suppressions=$supp/ubsan.supp
    ctest --test-dir "$dir" --output-on-failure -j "$jobs" \
      -LE "${GAMATR_ASAN_EXCLUDE:-compose|chaos|netfault|disk}"
    ;;
  tsan)
    dir=$(configure tsan)
    # bus_test spawns gamatr-bus.
    cmake --build "$dir" -j "$jobs" --target bus_test runtime_test gamatr-bus
    # One intra-op thread: libtorch's OpenMP pool is not instrumented, and
    # TSan cannot see its barriers. ignore_noninstrumented_modules: memory
    # accesses that Cyclone DDS's own (uninstrumented, lock-free) code makes
    # through intercepted calls (free, memcpy, sendmsg, mutex destroy) are
    # not checked; its locks still order ours, and every access of gamatr's
    # code is checked.
    export OMP_NUM_THREADS=1
    export TSAN_OPTIONS=halt_on_error=0:exitcode=66:ignore_noninstrumented_modules=1:second_deadlock_stack=1:suppressions=$supp/tsan.supp
    failed=0
    for t in bus_test runtime_test; do
      echo "tsan: $t"
      "$dir/tests/$t" --gtest_brief=1 || failed=$((failed + 1))
    done
    ((failed == 0))
    ;;
  *)
    echo "usage: scripts/sanitize.sh asan|tsan|configure asan|tsan" >&2
    exit 2
    ;;
esac
