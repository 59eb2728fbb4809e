#!/usr/bin/env bash
# Robust against J-only tuning (docs/objectives.md "Robust tuning: the comparison"): for each controller family,
# one PSO run on J (data/objective/j.json) and one on J plus the flip-margin penalty (j-robust.json), same seed,
# same budget (Sec. 2.5.3: 600 evaluations, 300 for H-infinity); then each best set is scored on J, on the D2
# tracking RMSE and by its flip-robustness envelope (24 azimuths, relative tolerance 1e-3). Writes OUT_DIR/<family>-<objective>/
# (the run's trace.csv, summary.json, best-params.json; j.json, d2.json, envelope.json) and OUT_DIR/comparison.json,
# and prints the table. A run whose files exist is not redone: an interrupted script loses nothing finished.
#
#   scripts/robust-comparison.sh [--qtune PATH] [--threads N] [--seed S] [--families "pid lqr ..."] OUT_DIR
set -euo pipefail
cd "$(dirname "$0")/.."
qtune="${QTUNE_BUILD_DIR:-build}/cli/qtune"
threads="$(nproc)"
seed=1
families="pid lqr hinf smc so3"
out=""
while [ $# -gt 0 ]; do
  case "$1" in
    --qtune) qtune="$2"; shift 2 ;;
    --threads) threads="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --families) families="$2"; shift 2 ;;
    -h|--help) sed -n 2,9p "$0"; exit 0 ;;
    -*) echo "robust-comparison.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
    *) [ -z "$out" ] || { echo "robust-comparison.sh: one OUT_DIR, got '$out' and '$1'" >&2; exit 2; }
       out="$1"; shift ;;
  esac
done
[ -n "$out" ] || { echo "robust-comparison.sh: OUT_DIR missing (see --help)" >&2; exit 2; }
[ -x "$qtune" ] || { echo "robust-comparison.sh: no qtune at '$qtune' (build first, or --qtune PATH)" >&2; exit 2; }
mkdir -p "$out"

# A file is written under a temporary name and renamed when complete, so a file that exists is whole.
keep() {  # keep FILE COMMAND...: COMMAND's stdout into FILE unless FILE exists
  local file="$1"; shift
  [ -s "$file" ] && return 0
  "$@" > "$file.part"
  mv "$file.part" "$file"
}

for family in $families; do
  for objective in j j-robust; do
    dir="$out/$family-$objective"
    if [ ! -s "$dir/summary.json" ]; then
      echo "robust-comparison: PSO on $objective for $family (seed $seed, $threads threads)" >&2
      rm -rf "$dir.part"
      "$qtune" optimize --controller "$family" --objective "$objective" --optimizer pso --seed "$seed" \
        --threads "$threads" --out "$dir.part" --format json > /dev/null
      rm -rf "$dir"
      mv "$dir.part" "$dir"
    fi
    set_file="$dir/best-params.json"
    keep "$dir/j.json" "$qtune" objective --params "$set_file" --objective j --format json
    keep "$dir/d2.json" "$qtune" objective --params "$set_file" --objective d2-rmse --format json
    keep "$dir/envelope.json" "$qtune" envelope --params "$set_file" --threads "$threads" --format json --quiet
  done
done

/usr/bin/env python3 - "$out" $families <<'EOF'
import json, sys, pathlib
out = pathlib.Path(sys.argv[1])
rows = []
for family in sys.argv[2:]:
    for objective in ("j", "j-robust"):
        d = out / f"{family}-{objective}"
        summary = json.loads((d / "summary.json").read_text())
        j = json.loads((d / "j.json").read_text())
        d2 = json.loads((d / "d2.json").read_text())
        env = json.loads((d / "envelope.json").read_text())
        s = env["summary"]
        rows.append({
            "family": family, "objective": objective, "problem": summary["problem"],
            "best_cost": summary["best_cost"], "j": j["cost"] if j["status"] == "ok" else None,
            "d2_rmse": d2["cost"] if d2["status"] == "ok" else None,
            "margin": s["margin"], "margin_azimuth_deg": s["margin_azimuth_deg"],
            "mean_critical_scale": s["mean_critical_scale"],
            "azimuths_stable_to_scale_max": s["azimuths_stable_to_scale_max"],
            "evaluations": summary["evaluations"], "evaluations_pruned": summary["evaluations_pruned"],
            "rhs_calls": summary["rhs_calls"], "wall_time_s": summary["wall_time_s"],
            "best_parameters": summary["best_parameters"],
        })
(out / "comparison.json").write_text(json.dumps({"runs": rows}, indent=2) + "\n")
def f(x, spec):
    return "-" if x is None else format(x, spec)
print("| family | objective | J | D2 RMSE [m] | margin s_min (azimuth) | mean s* | stable to 200 | evaluations (pruned) | wall [s] |")
print("|---|---|---:|---:|---|---:|---:|---:|---:|")
for r in rows:
    margin = "-" if r["margin"] is None else f'{r["margin"]:.2f} ({r["margin_azimuth_deg"]:g} deg)'
    print(f'| {r["family"]} | {r["objective"]} | {f(r["j"], ".3f")} | {f(r["d2_rmse"], ".4f")} | {margin} | '
          f'{f(r["mean_critical_scale"], ".1f")} | {r["azimuths_stable_to_scale_max"]} | '
          f'{r["evaluations"]} ({r["evaluations_pruned"]}) | {r["wall_time_s"]:.0f} |')
EOF
