#!/usr/bin/env bash
# The installed package as a user gets it: install this build tree into a prefix, MOVE the prefix (the package must
# be relocatable), then, with the source tree and the build tree hidden (a private mount namespace puts empty
# tmpfs over both when the system allows it; otherwise the check that every data path lies in the moved prefix
# stands alone), build examples/custom_study against find_package(qtune), and run it and the installed CLI with no
# QTUNE_DATA_DIR; build examples/pd_plugin with qtune_add_plugin and run evaluate, envelope and a study on it from
# the installed CLI. Also: find_package(qtune COMPONENTS control) needs only control's dependencies.
set -euo pipefail
build_dir="$(cd "$1" && pwd)"
source_dir="$(cd "$2" && pwd)"
extra_flags="${3:-}"  # a sanitizer build's -fsanitize flags: its installed libraries need them at link time
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cmake --install "$build_dir" --prefix "$work/staging" > "$work/install.log"
mv "$work/staging" "$work/moved-prefix"
prefix="$work/moved-prefix"
test -f "$prefix/lib/cmake/qtune/qtuneConfig.cmake"
test -f "$prefix/include/qtune/opt/solver.h"
test -f "$prefix/share/qtune/data/scenarios/d1.json"
test -x "$prefix/bin/qtune"
for doc in model.md studies.md controllers.md objectives.md architecture.md; do
  test -f "$prefix/share/doc/qtune/$doc" || { echo "install test: $doc not installed" >&2; exit 1; }
done
test -f "$prefix/share/qtune/data/studies/paper.json"
# No internal target in the exported package (qtune_build_flags carries qtune's own warning flags).
if grep -q "qtune_build_flags" "$prefix/lib/cmake/qtune/"*.cmake; then
  echo "install test: the internal qtune_build_flags target is exported" >&2
  exit 1
fi
cp -r "$source_dir/examples/custom_study" "$work/example-src"
cp -r "$source_dir/examples/pd_plugin" "$work/plugin-src"
mkdir -p "$work/components-src"
cat > "$work/components-src/CMakeLists.txt" <<'CMAKE'
cmake_minimum_required(VERSION 3.20)
project(components_probe LANGUAGES CXX)
find_package(qtune REQUIRED COMPONENTS control)
foreach(heavy Ceres NLopt SQLite3 MPI)
  if(${heavy}_FOUND)
    message(FATAL_ERROR "find_package(qtune COMPONENTS control) looked for ${heavy}")
  endif()
endforeach()
if(NOT TARGET qtune::control)
  message(FATAL_ERROR "qtune::control missing")
endif()
find_package(qtune COMPONENTS no_such_component QUIET)
if(qtune_FOUND)
  message(FATAL_ERROR "an unknown component was accepted")
endif()
CMAKE

cat > "$work/hidden.sh" <<HIDDEN
set -euo pipefail
unset QTUNE_DATA_DIR
cd "$work"
# The data directory the installed CLI and an embedding program find: the moved prefix's.
"$prefix/bin/qtune" list --data-dir > "$work/cli-data-dir.txt"
case "\$(cat "$work/cli-data-dir.txt")" in
  "$prefix"/*) ;;
  *) echo "install test: the installed CLI uses \$(cat "$work/cli-data-dir.txt"), not the moved prefix" >&2; exit 1 ;;
esac
"$prefix/bin/qtune" list > /dev/null
"$prefix/bin/qtune" objective --params so3-baseline --objective d2-rmse --format json > /dev/null
cmake -S "$work/components-src" -B "$work/components" -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_CXX_FLAGS="$extra_flags" -DCMAKE_EXE_LINKER_FLAGS="$extra_flags" > "$work/components.log"
cmake -S "$work/example-src" -B "$work/example" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_FLAGS="$extra_flags" -DCMAKE_EXE_LINKER_FLAGS="$extra_flags" \
  > "$work/configure.log"
cmake --build "$work/example" -j 2 > "$work/build.log"
"$work/example/custom_study" > "$work/example.log"
grep -q "^data directory: $prefix/" "$work/example.log" || {
  echo "install test: the example did not use the moved prefix's data:" >&2; head -3 "$work/example.log" >&2; exit 1; }
# A plug-in built against the package (qtune_add_plugin), loaded by the installed CLI: evaluate, envelope, a study.
cmake -S "$work/plugin-src" -B "$work/plugin" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_FLAGS="$extra_flags" -DCMAKE_MODULE_LINKER_FLAGS="$extra_flags" > "$work/plugin-configure.log"
cmake --build "$work/plugin" -j 2 > "$work/plugin-build.log"
plugin="$work/plugin/pd_plugin.so"
"$prefix/bin/qtune" evaluate --plugin "\$plugin" --params "$work/plugin-src/pd-example.json" --scenario s1 \
  --format json > "$work/pd-s1.json"
grep -q '"controller": "pd"' "$work/pd-s1.json" || { echo "install test: the plug-in's controller did not run" >&2; exit 1; }
grep -q '"effort_rate"' "$work/pd-s1.json" || { echo "install test: the plug-in's metric is not reported" >&2; exit 1; }
"$prefix/bin/qtune" envelope --plugin "\$plugin" --params "$work/plugin-src/pd-example.json" --azimuth-step 90 \
  > "$work/pd-envelope.txt"
echo '{"name": "pd", "problems": ["pd"], "optimizers": ["random-search", "pso"], "seeds": [1, 2], "budget": 30}' \
  > "$work/pd-study.json"
QTUNE_PLUGINS="\$plugin" "$prefix/bin/qtune" study run "$work/pd-study.json" --out "$work/pd-study" --quiet
"$prefix/bin/qtune" study report "$work/pd-study" | grep -q "4/4 runs finished" || {
  echo "install test: the plug-in's study did not finish" >&2; exit 1; }
HIDDEN

if unshare -rm true 2> /dev/null; then
  # Empty tmpfs over the source and build trees: anything still reading them fails.
  unshare -rm bash -c "mount -t tmpfs none '$build_dir' && mount -t tmpfs none '$source_dir' && \
    test -z \"\$(ls -A '$source_dir')\" && bash '$work/hidden.sh'"
  echo "install test: ok (source and build trees hidden)"
else
  bash "$work/hidden.sh"
  echo "install test: ok (no mount namespace here: the trees were not hidden, the data paths were checked)"
fi
