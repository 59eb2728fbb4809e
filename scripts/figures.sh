#!/usr/bin/env bash
# The paper's Figures 5-15 and qtune's own (the flip-robustness envelope, optimizer convergence, run-time ECDFs)
# from qtune's runs, in one command: runs the qtune commands the figures need into OUT_DIR/data (JSON and CSV),
# then scripts/figures.py draws OUT_DIR/*.png and *.pdf from those files only. docs/figures.md shows the result.
#
#   scripts/figures.sh [options] OUT_DIR
#
# Options:
#   --qtune PATH        the qtune executable (default: ${QTUNE_BUILD_DIR:-build}/cli/qtune)
#   --reproduce DIR     an existing `qtune reproduce --out DIR`: its study (DIR/study) gives the convergence and
#                       ECDF figures and reproduce.json the reference J values (default: run reproduce, ~1 min)
#   --study DIR         a study directory (`qtune study run ... --out DIR`): convergence as median and IQR over
#                       its seeds, and its ECDFs (instead of the reproduce runs)
#   --study-export DIR  the same from an existing `qtune study export DIR --format csv --out ...` directory
#   --data DIR          plot an existing data directory (an earlier OUT_DIR/data) without running qtune (its
#                       study-csv/ and reproduce.json included)
#   --quick             coarse and small, for tests: D3 every 30 deg, the envelope every 45 deg to 5 %, and the
#                       smoke study (data/studies/smoke.json) instead of reproduce
#   --so3               also the fifth controller, PID-SO3 (so3-baseline), in the response, sweep and envelope
#                       figures
#   --threads N         parallel evaluations of reproduce, study and envelope (default 2)
#   --no-pdf            PNG only
# Exit status: 0 when every figure was written; 1 with a one-line message otherwise.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"

die() { echo "figures: $*" >&2; exit 1; }

qtune="${QTUNE_BUILD_DIR:-build}/cli/qtune"
reproduce="" study="" study_export="" data_in="" quick=0 so3=0 threads=2 pdf=1 out=""
while [ $# -gt 0 ]; do
  case "$1" in
    --qtune|--reproduce|--study|--study-export|--data|--threads)
      [ $# -ge 2 ] && [ -n "$2" ] || die "$1 needs a value"
      case "$1" in
        --qtune) qtune="$2" ;;
        --reproduce) reproduce="$2" ;;
        --study) study="$2" ;;
        --study-export) study_export="$2" ;;
        --data) data_in="$2" ;;
        --threads) threads="$2" ;;
      esac
      shift 2 ;;
    --quick) quick=1; shift ;;
    --so3) so3=1; shift ;;
    --no-pdf) pdf=0; shift ;;
    -h|--help) sed -n '2,/^# Exit status/p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) die "unknown option $1 (see --help)" ;;
    *) [ -z "$out" ] || die "one OUT_DIR only (got '$out' and '$1')"; out="$1"; shift ;;
  esac
done
[ -n "$out" ] || die "usage: scripts/figures.sh [options] OUT_DIR (see --help)"
[[ "$threads" =~ ^[1-9][0-9]*$ ]] || die "--threads must be a positive integer, got '$threads'"
[ $(( (${#study} > 0) + (${#study_export} > 0) )) -le 1 ] || die "--study and --study-export exclude each other"
# The Python that draws: $QTUNE_PYTHON if set, else Debian's (python3-matplotlib), else the first python3.
python=""
for p in ${QTUNE_PYTHON:+"$QTUNE_PYTHON"} ${QTUNE_PYTHON:-/usr/bin/python3 python3}; do
  if command -v "$p" > /dev/null 2>&1 && "$p" -c 'import matplotlib, numpy' 2> /dev/null; then python="$p"; break; fi
done
[ -n "$python" ] || die "no python3 that imports matplotlib and numpy${QTUNE_PYTHON:+ (QTUNE_PYTHON=$QTUNE_PYTHON)} \
(Debian: apt-get install python3-matplotlib; scripts/install-deps.sh installs it)"

plot_args=()
[ "$pdf" -eq 1 ] || plot_args+=(--no-pdf)

if [ -n "$data_in" ]; then
  # Plot only: the data directory must hold what an earlier run wrote.
  [ -z "$reproduce$study$study_export" ] || die "--data plots an existing data directory: no --reproduce, --study or --study-export with it"
  [ -d "$data_in" ] || die "--data $data_in: no such directory"
  mkdir -p "$out" || die "cannot create $out"
  exec "$python" "$here/figures.py" --data "$data_in" --out "$out" "${plot_args[@]}"
fi

[ -e "$qtune" ] || die "no qtune executable at $qtune (build first: scripts/build.sh, or pass --qtune PATH)"
[ -x "$qtune" ] && [ -f "$qtune" ] || die "$qtune is not an executable file"
[ -z "$reproduce" ] || [ -f "$reproduce/reproduce.json" ] ||
  die "--reproduce $reproduce: no reproduce.json there (a directory written by 'qtune reproduce --out DIR')"
[ -z "$study" ] || [ -f "$study/study.db" ] ||
  die "--study $study: no study.db there (a directory written by 'qtune study run SPEC --out DIR')"
[ -z "$study_export" ] || [ -f "$study_export/convergence.csv" ] ||
  die "--study-export $study_export: no convergence.csv there (written by 'qtune study export DIR --format csv')"

data="$out/data"
mkdir -p "$data/responses" "$data/sweep" "$data/envelope" || die "cannot create $data"
log="$data/qtune-stderr.log"
: > "$log" || die "cannot write $log"

# Runs qtune with the given arguments, stdout to the file $1; on failure, one line naming the command and the
# last line qtune printed on stderr.
q() {
  local dest="$1"; shift
  echo "figures: qtune $*" >&2
  local rc=0
  "$qtune" "$@" > "$dest" 2>> "$log" || rc=$?
  if [ "$rc" -ne 0 ]; then
    die "'qtune $*' failed (exit $rc): $(tail -n 1 "$log")"
  fi
}

sets=(pid-pso lqr-pso hinf-pso smc-pso)
[ "$so3" -eq 0 ] || sets+=(so3-baseline)
if [ "$quick" -eq 1 ]; then
  sweep_step=30 env_step=45 env_tol=0.05
else
  sweep_step=15 env_step=15 env_tol=0.01
fi

# Figures 5, 6 (S1, D1: the baseline PID and the PSO sets), 8-10 (D2). A 10 ms output grid (the paper's).
for s in s1 d1 d2; do
  list=("${sets[@]}")
  [ "$s" = d2 ] || list=(pid-baseline "${sets[@]}")
  for p in "${list[@]}"; do
    q "$data/responses/$s-$p.json" evaluate --params "$p" --scenario "$s" --format json \
      --trajectory "$data/responses/$s-$p.csv" --output-interval 0.01
  done
done
# Figures 11-15: the D3 sweep.
for p in "${sets[@]}"; do
  q "$data/sweep/d3-$p.json" sweep --params "$p" --azimuth-step "$sweep_step" --format json --quiet
done
# The flip-robustness envelope s*(alpha).
for p in "${sets[@]}"; do
  q "$data/envelope/envelope-$p.json" envelope --params "$p" --azimuth-step "$env_step" --rel-tol "$env_tol" \
    --threads "$threads" --format json --quiet
done
# Convergence and ECDFs: a study's export (given, or exported here from a study, or from reproduce's study), kept
# in DATA/study-csv; reproduce.json (the J of the published sets) in DATA/reproduce.json.
rm -rf "$data/study-csv" "$data/reproduce.json"
if [ -n "$study_export" ]; then
  mkdir -p "$data/study-csv"
  cp "$study_export"/convergence.csv "$data/study-csv/" || die "cannot copy $study_export/convergence.csv"
  [ ! -f "$study_export/ecdf.csv" ] || cp "$study_export/ecdf.csv" "$data/study-csv/" ||
    die "cannot copy $study_export/ecdf.csv"
else
  if [ -z "$study" ]; then
    if [ -n "$reproduce" ]; then
      study="$reproduce/study"
    elif [ "$quick" -eq 1 ]; then
      rm -rf "$data/smoke-study"
      q "$data/smoke-study.txt" study run "${QTUNE_DATA_DIR:-$here/../data}/studies/smoke.json" \
        --out "$data/smoke-study" --threads "$threads" --quiet
      study="$data/smoke-study"
    else
      rm -rf "$data/reproduce"
      q "$data/reproduce.txt" reproduce --out "$data/reproduce" --threads "$threads" --quiet
      reproduce="$data/reproduce"
      study="$reproduce/study"
    fi
  fi
  q "$data/study-export.txt" study export "$study" --format csv --out "$data/study-csv"
fi
[ -z "$reproduce" ] || cp "$reproduce/reproduce.json" "$data/reproduce.json" || die "cannot copy reproduce.json"

exec "$python" "$here/figures.py" --data "$data" --out "$out" "${plot_args[@]}"
