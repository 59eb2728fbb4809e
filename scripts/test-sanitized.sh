#!/usr/bin/env bash
# The test suite again, built with AddressSanitizer and UndefinedBehaviorSanitizer (docs/fuzzing.md): a memory
# error, a leak or undefined behaviour fails the test that triggers it. Runs after scripts/test.sh, which installs
# the dependencies. Builds into build-asan/ (or $QTUNE_ASAN_BUILD_DIR) with $QTUNE_JOBS jobs (default: every core).
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir="${QTUNE_ASAN_BUILD_DIR:-build-asan}"
jobs="${QTUNE_JOBS:-$(nproc)}"
# -O1 -g1: the usual optimization for a sanitizer build (line numbers in the reports, no variable locations); on
# the 2-core machine it builds in 14 min against 22 min at RelWithDebInfo's -O2 -g, and the tests take the same
# time (docs/fuzzing.md).
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DQTUNE_SANITIZE=address,undefined \
  -DQTUNE_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build_dir" -j "$jobs"
export UBSAN_OPTIONS="print_stacktrace=1"  # a stack trace with each report of undefined behaviour
# Less the tests labelled "long" (tests/ctest_properties.cmake: minutes each under the sanitizers) and the figures
# test (matplotlib drawing from qtune runs that other tests cover under the sanitizers); the Release pass runs
# them.
ctest --test-dir "$build_dir" -j "$jobs" --output-on-failure --label-exclude "long|figures"
