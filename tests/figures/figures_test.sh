#!/usr/bin/env bash
# figures_test.sh QTUNE SOURCE_DIR WORK_DIR: runs scripts/figures.sh --quick --so3 with the given qtune, checks
# every figure (check_images.py, whose checks are first shown to fail on bad images), then bad input: a missing
# qtune, a missing --reproduce/--study/--data directory, unreadable JSON, a CSV without a needed column. Each must
# exit non-zero with one line on stderr that names the problem.
set -euo pipefail
qtune="$1" src="$2" work="$3"
here="$(cd "$(dirname "$0")" && pwd)"
figures="$src/scripts/figures.sh"
rm -rf "$work"
mkdir -p "$work"
export MPLCONFIGDIR="$work/mplconfig"  # matplotlib's font cache, not in $HOME

python=""
for p in ${QTUNE_PYTHON:+"$QTUNE_PYTHON"} ${QTUNE_PYTHON:-/usr/bin/python3 python3}; do
  if command -v "$p" > /dev/null 2>&1 && "$p" -c 'import matplotlib, numpy' 2> /dev/null; then python="$p"; break; fi
done
if [ -z "$python" ]; then
  echo "FAIL: no python3 with matplotlib: install python3-matplotlib (scripts/install-deps.sh does)"
  exit 1
fi
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# 1. The image checks can fail.
"$python" "$here/check_images.py" --self-test "$work/self-test" || fail "check_images.py --self-test"

# 2. The script on coarse runs, with the fifth controller too.
start=$(date +%s)
if bash "$figures" --quick --so3 --qtune "$qtune" "$work/out" > "$work/figures.out" 2> "$work/figures.err"; then
  echo "figures.sh --quick --so3: $(( $(date +%s) - start )) s"
  "$python" "$here/check_images.py" "$work/out" --so3 || fail "the figures of figures.sh --quick --so3"
  # The plot-only mode redraws from the data directory alone.
  if bash "$figures" --data "$work/out/data" --no-pdf "$work/replot" > /dev/null 2> "$work/replot.err"; then
    "$python" "$here/check_images.py" "$work/replot" --so3 --no-pdf || fail "the figures of figures.sh --data"
  else
    fail "figures.sh --data: $(tail -n 1 "$work/replot.err")"
  fi
else
  fail "figures.sh --quick --so3 exited non-zero: $(tail -n 3 "$work/figures.err" | tr '\n' ' ')"
fi

# 3. Bad input: exit status non-zero, exactly one line on stderr, containing the given text.
expect_error() {
  local text="$1"; shift
  local err="$work/err.txt" rc=0
  "$@" > /dev/null 2> "$err" || rc=$?
  if [ "$rc" -eq 0 ]; then
    fail "accepted: $*"
  elif [ "$(wc -l < "$err")" -ne 1 ]; then
    fail "not one line on stderr for: $* -> $(tr '\n' '|' < "$err")"
  elif ! grep -qF -- "$text" "$err"; then
    fail "message of '$*' does not say '$text': $(cat "$err")"
  else
    echo "ok (exit $rc): $(cat "$err")"
  fi
}
expect_error "no qtune executable at $work/no-such-qtune" bash "$figures" --qtune "$work/no-such-qtune" "$work/o1"
expect_error "is not an executable file" bash "$figures" --qtune "$src/README.md" "$work/o1"
expect_error "--reproduce $work/nothing: no reproduce.json" \
  bash "$figures" --qtune "$qtune" --reproduce "$work/nothing" "$work/o1"
expect_error "--study $work/nothing: no study.db" bash "$figures" --qtune "$qtune" --study "$work/nothing" "$work/o1"
expect_error "--data $work/nothing: no such directory" bash "$figures" --data "$work/nothing" "$work/o1"
expect_error "usage" bash "$figures"
expect_error "unknown option --bogus" bash "$figures" --bogus "$work/o1"
if [ -d "$work/out/data" ]; then
  cp -r "$work/out/data" "$work/bad-json"
  printf '{"azimuths": [' > "$work/bad-json/sweep/d3-lqr-pso.json"
  expect_error "d3-lqr-pso.json: not valid JSON" bash "$figures" --data "$work/bad-json" --no-pdf "$work/o2"
  cp -r "$work/out/data" "$work/missing-file"
  rm "$work/missing-file/envelope/envelope-hinf-pso.json"
  expect_error "missing $work/missing-file/envelope/envelope-hinf-pso.json" \
    bash "$figures" --data "$work/missing-file" --no-pdf "$work/o3"
  cp -r "$work/out/data" "$work/old-csv"
  cut -d, -f1-24 "$work/out/data/responses/d2-lqr-pso.csv" > "$work/old-csv/responses/d2-lqr-pso.csv"
  expect_error "d2-lqr-pso.csv: no column Fw_x" bash "$figures" --data "$work/old-csv" --no-pdf "$work/o4"
  cp -r "$work/out/data" "$work/bad-number"
  sed -i '3s/^[^,]*,/oops,/' "$work/bad-number/responses/s1-smc-pso.csv"
  expect_error "s1-smc-pso.csv: line 3: column t is not a number" \
    bash "$figures" --data "$work/bad-number" --no-pdf "$work/o5"
fi

if [ "$failures" -ne 0 ]; then
  echo "figures test: $failures failures"
  exit 1
fi
echo "figures test: all checks passed"
