#!/usr/bin/env bash
# Runs the whole benchmark suite (Release build in build/ or $QTUNE_BUILD_DIR) and writes Google Benchmark's JSON
# to OUT (default bench-results/qtune_bench-<commit>.json), the console table to stderr. Everything but the
# thread-scaling benchmarks runs pinned to one core (taskset -c 1, when taskset exists), as the figures in
# bench/README.md were measured; BM_PsoGeneration_* (1 and 2 worker threads) run unpinned, since they measure
# what a second core buys. Both parts go into the one JSON file (the first part's context, the commit in it).
#   scripts/bench.sh [OUT.json] [extra Google Benchmark flags, e.g. --benchmark_repetitions=3]
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir="${QTUNE_BUILD_DIR:-build}"
bench="$build_dir/bench/qtune_bench"
[ -x "$bench" ] || bash scripts/build.sh
commit="$(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
out="${1:-bench-results/qtune_bench-$commit.json}"
[ $# -gt 0 ] && shift
for arg in "$@"; do
  case "$arg" in
    --benchmark_filter*|--benchmark_out*) echo "bench.sh: $arg: the script sets the filter and the output itself" >&2; exit 2 ;;
  esac
done
mkdir -p "$(dirname "$out")"
pin=()
command -v taskset > /dev/null && pin=(taskset -c 1)
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
export QTUNE_DATA_DIR="${QTUNE_DATA_DIR:-$PWD/data}"
"${pin[@]}" "$bench" --benchmark_filter='-BM_PsoGeneration' --benchmark_out="$tmp/pinned.json" \
  --benchmark_out_format=json --benchmark_context=commit="$commit" "$@" >&2
"$bench" --benchmark_filter='BM_PsoGeneration' --benchmark_out="$tmp/threads.json" --benchmark_out_format=json \
  --benchmark_context=commit="$commit" "$@" >&2
python3 - "$tmp/pinned.json" "$tmp/threads.json" "$out" <<'PY'
import json, sys
pinned, threads = (json.load(open(p)) for p in sys.argv[1:3])
pinned["benchmarks"] += threads["benchmarks"]
json.dump(pinned, open(sys.argv[3], "w"), indent=2)
PY
echo "bench: $out" >&2
