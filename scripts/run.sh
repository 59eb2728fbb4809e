#!/usr/bin/env bash
# Fresh Debian 12 machine -> dependencies, Release build, then qtune's main job on the default configuration.
# The main job is `qtune reproduce`: the 8 tuning runs of Table 6 and Tables 6-10 with the selected sets, beside
# the paper's values. Then the published PSO sets of all four configurations on S1, D1, D2 (Tables 7-9, A5, A6)
# and D3 (Table 10), and the objective J of every published set (Table 6), also beside the paper's values.
# JSON results go to out/ (or $QTUNE_OUT). Last, the figures (scripts/figures.sh, docs/figures.md) in out/figures,
# from the reproduce runs above and new runs of the published sets.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
qtune="${QTUNE_BUILD_DIR:-build}/cli/qtune"
out="${QTUNE_OUT:-out}"
mkdir -p "$out"
"$qtune" reproduce --out "$out/reproduce"
echo
for c in pid lqr hinf smc; do
  for s in s1 d1 d2; do
    "$qtune" evaluate --controller "$c" --params "$c-pso" --scenario "$s"
    "$qtune" evaluate --controller "$c" --params "$c-pso" --scenario "$s" --format json > "$out/$s-$c-pso.json"
    echo
  done
  "$qtune" sweep --controller "$c" --params "$c-pso" --format json --quiet > "$out/d3-$c-pso.json"
  "$qtune" sweep --controller "$c" --params "$c-pso"
  echo
done
for c in pid lqr hinf smc; do
  for s in baseline ga pso; do
    "$qtune" objective --controller "$c" --params "$c-$s"
  done
done
bash scripts/figures.sh --qtune "$qtune" --reproduce "$out/reproduce" "$out/figures"
echo "run: JSON results in $out/, figures in $out/figures/" >&2
