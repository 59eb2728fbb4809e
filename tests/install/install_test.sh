#!/usr/bin/env bash
# Installs this build tree into a temporary prefix, builds examples/custom_study against the installed qtune
# package (find_package(qtune), qtune:: targets), and runs it on the installed data.
set -euo pipefail
build_dir="$1"
source_dir="$2"
extra_flags="${3:-}"  # a sanitizer build's -fsanitize flags: its installed libraries need them at link time
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cmake --install "$build_dir" --prefix "$work/prefix" > "$work/install.log"
test -f "$work/prefix/lib/cmake/qtune/qtuneConfig.cmake"
test -f "$work/prefix/include/qtune/opt/solver.h"
test -f "$work/prefix/share/qtune/data/scenarios/d1.json"
test -x "$work/prefix/bin/qtune"
test -f "$work/prefix/share/doc/qtune/model.md"       # the documents the headers cite
test -f "$work/prefix/share/doc/qtune/studies.md"
test -f "$work/prefix/share/qtune/data/studies/paper.json"
# No internal target in the exported package (qtune_build_flags carries qtune's own warning flags).
if grep -q "qtune_build_flags" "$work/prefix/lib/cmake/qtune/"*.cmake; then
  echo "install test: the internal qtune_build_flags target is exported" >&2
  exit 1
fi
cmake -S "$source_dir/examples/custom_study" -B "$work/example" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS="$extra_flags" -DCMAKE_EXE_LINKER_FLAGS="$extra_flags" \
  > "$work/configure.log"
cmake --build "$work/example" -j 2 > "$work/build.log"
QTUNE_DATA_DIR="$work/prefix/share/qtune/data" "$work/example/custom_study"
QTUNE_DATA_DIR="$work/prefix/share/qtune/data" "$work/prefix/bin/qtune" list > /dev/null
echo "install test: ok"
