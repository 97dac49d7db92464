#!/usr/bin/env bash
# Installs the build tree BUILD into a temporary prefix, builds tests/install/consumer against it
# with find_package(regbench CONFIG REQUIRED), and runs it with the names of every method the build
# tree's CLI lists (the consumer must see each of them):
#   bash tests/install/run.sh BUILD
# The build tree itself is moved out of reach (REGBENCH_* variables unset), so nothing is found
# in it by accident: the consumer must find presets and modules in the prefix.
set -euo pipefail
build=$(cd "$1" && pwd)
mapfile -t names < <("$build/bin/regbench" methods | cut -f1)
((${#names[@]} > 0))
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
unset REGBENCH_MODULE_DIR REGBENCH_DATA_DIR REGBENCH_PRESET_DIR REGBENCH_SCRIPT_DIR
cmake --install "$build" --prefix "$tmp/prefix" >/dev/null
launcher=()
[[ -n "${CMAKE_CXX_COMPILER_LAUNCHER:-}" ]] && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER="$CMAKE_CXX_COMPILER_LAUNCHER")
cmake -S "$here/consumer" -B "$tmp/consumer" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$tmp/prefix" "${launcher[@]}" >/dev/null
cmake --build "$tmp/consumer" -j2 >/dev/null
"$tmp/consumer/consumer" "${names[@]}" >/dev/null
# The installed CLI finds its presets and the pagmo module relative to itself.
"$tmp/prefix/bin/regbench" methods >/dev/null
"$tmp/prefix/bin/regbench" simulate crossing --out "$tmp/rec" 2>/dev/null
"$tmp/prefix/bin/regbench" solve --sensors "$tmp/rec/SENSORS.json" --plots "$tmp/rec/PLOTS.csv" \
  --method pagmo-de --max-evaluations 500 >/dev/null
echo "install test: consumer and installed CLI passed"
