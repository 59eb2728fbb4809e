#!/usr/bin/env bash
# Runs one libFuzzer harness of tests/fuzz (docs/fuzzing.md) on its seed corpus from data/ and tests/data/:
#   scripts/fuzz.sh NAME [SECONDS [LIBFUZZER-OPTIONS...]]
# NAME: json params plant scenario objective study_spec synth_input; SECONDS defaults to 600.
# Needs a fuzz build: CC=clang CXX=clang++ cmake -S . -B build-fuzz -DQTUNE_BUILD_FUZZERS=ON -DQTUNE_BUILD_TESTS=OFF
# -DQTUNE_BUILD_BENCHMARKS=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo && cmake --build build-fuzz --target qtune_fuzzers
# New inputs go to build-fuzz/corpus/NAME (kept between runs), findings to build-fuzz/artifacts/NAME-*; the
# shipped files are only read.
set -euo pipefail
cd "$(dirname "$0")/.."
name="${1:?usage: scripts/fuzz.sh NAME [SECONDS]}"
seconds="${2:-600}"
build_dir="${QTUNE_FUZZ_BUILD_DIR:-build-fuzz}"
# The harness's seed directories: its line of tests/fuzz/seeds.txt (shared with the FuzzReplay tests).
read -r -a seeds < <(awk -v n="$name" '$1 == n { $1 = ""; print }' tests/fuzz/seeds.txt) || true  # no line: empty
if [ "${#seeds[@]}" -eq 0 ]; then
  echo "scripts/fuzz.sh: unknown harness '$name' (expected one of: $(awk '!/^#/ { printf "%s%s", sep, $1; sep = " " }' tests/fuzz/seeds.txt))" >&2
  exit 2
fi
mkdir -p "$build_dir/corpus/$name" "$build_dir/artifacts"
# A reader must answer within 10 s and 2 GiB; inputs up to 64 KiB (the shipped files are at most a few KiB).
exec nice -n 19 "$build_dir/tests/fuzz/qtune_fuzz_$name" "${@:3}" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
  -max_len=65536 -dict=tests/fuzz/json.dict -print_final_stats=1 -artifact_prefix="$build_dir/artifacts/$name-" \
  "$build_dir/corpus/$name" "${seeds[@]}"
