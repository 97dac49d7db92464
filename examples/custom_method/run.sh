#!/usr/bin/env bash
# Installs the regbench build BUILD into a prefix, builds this directory against it (find_package)
# and runs its harness program on preset crossing, then the installed `regbench compare` on the
# run it wrote (the custom method is compared like any other):
#   bash examples/custom_method/run.sh BUILD [TRIALS] [OUT_DIR]     (defaults: 5 trials, a temporary directory)
set -euo pipefail
build=$(cd "$1" && pwd)
trials=${2:-5}
out=${3:-$(mktemp -d)}
here=$(cd "$(dirname "$0")" && pwd)
unset REGBENCH_MODULE_DIR REGBENCH_DATA_DIR REGBENCH_PRESET_DIR REGBENCH_SCRIPT_DIR
cmake --install "$build" --prefix "$out/prefix" >/dev/null
launcher=()
[[ -n "${CMAKE_CXX_COMPILER_LAUNCHER:-}" ]] && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER="$CMAKE_CXX_COMPILER_LAUNCHER")
cmake -S "$here" -B "$out/build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$out/prefix" \
  "${launcher[@]}" >/dev/null
cmake --build "$out/build" -j2 >/dev/null
"$out/build/custom_method" crossing "$out/run" "$trials"
"$out/prefix/bin/regbench" compare "$out/run" --reference ls-linear
echo "example custom_method: outputs in $out"
