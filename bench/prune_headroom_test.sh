#!/bin/sh
# PruneHeadroom.AgreesWithAFreshPsoTrace (bench/CMakeLists.txt): QTUNE PRUNE_HEADROOM DIR.
set -eu
qtune=$1 headroom=$2 dir=$3
rm -rf "$dir"
"$qtune" optimize --controller lqr --optimizer pso --budget 150 --seed 3 --quiet --out "$dir" >/dev/null
"$headroom" lqr "$dir/trace.csv" 2>/dev/null >"$dir/headroom.json"  # exit 1 on any mismatch
counted=$(sed -n 's/.*"pruned": \([0-9]*\), "with_physical_tail".*/\1/p' "$dir/headroom.json")
run=$(sed -n 's/^  "rhs_calls": \([0-9]*\)\.0,$/\1/p' "$dir/summary.json")
if [ -z "$counted" ] || [ "$counted" != "$run" ]; then
  echo "RHS calls with pruning: the analysis counts '$counted', the run's summary.json says '$run'" >&2
  exit 1
fi
