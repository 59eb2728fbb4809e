#!/usr/bin/env bash
# The test suite again, built with AddressSanitizer and UndefinedBehaviorSanitizer (docs/fuzzing.md): a memory
# error, a leak or undefined behaviour fails the test that triggers it. Runs after scripts/test.sh, which installs
# the dependencies. Builds into build-asan/ (or $QTUNE_ASAN_BUILD_DIR) with $QTUNE_JOBS jobs (default: every core).
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir="${QTUNE_ASAN_BUILD_DIR:-build-asan}"
jobs="${QTUNE_JOBS:-$(nproc)}"
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DQTUNE_SANITIZE=address,undefined \
  -DQTUNE_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build_dir" -j "$jobs"
export UBSAN_OPTIONS="print_stacktrace=1"  # a stack trace with each report of undefined behaviour
# Less the tests labelled "long" (tests/ctest_properties.cmake: minutes each under the sanitizers) and the figures
# test (matplotlib drawing from qtune runs that other tests cover under the sanitizers); the Release pass runs
# them.
ctest --test-dir "$build_dir" -j "$jobs" --output-on-failure --label-exclude "long|figures"
