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
# regbench-mpi is installed beside regbench when the build has it.
if [[ -x "$build/bin/regbench-mpi" ]]; then
  [[ -x "$tmp/prefix/bin/regbench-mpi" ]] || { echo "regbench-mpi not installed" >&2; exit 1; }
  "$tmp/prefix/bin/regbench-mpi" run --help >/dev/null
fi
# The Python package, when built, is installed and imports from the prefix alone (not the build
# tree's python/), finding its presets and methods there.
if [[ -d "$build/python/regbench" ]]; then
  mapfile -t packages < <(find "$tmp/prefix" -path '*/dist-packages/regbench/__init__.py')
  ((${#packages[@]} == 1)) || { echo "the Python package is not installed once: ${packages[*]}" >&2; exit 1; }
  site=$(dirname "$(dirname "${packages[0]}")")
  (cd "$tmp" && PYTHONPATH="$site" /usr/bin/python3 - "$tmp/prefix" "${#names[@]}" <<'PY'
import os, sys
import regbench
prefix, count = os.path.realpath(sys.argv[1]), int(sys.argv[2])
assert os.path.realpath(regbench.__file__).startswith(prefix + os.sep), regbench.__file__
assert len(regbench.methods()) == count, (regbench.methods(), count)
assert "crossing" in regbench.presets()
sensors, plots, truth = regbench.simulate("crossing", trial=0)
result = regbench.solve(sensors, plots, methods=["ls-linear"])
assert result["methods"][0]["ok"], result["methods"][0]
trials, summary = regbench.run("crossing", trials=2, threads=1, methods=["ls-linear"], out="run")
assert len(regbench.load("run").trials) == 2 * len(summary["parameters"])
PY
  )
fi
echo "install test: consumer, installed CLI, regbench-mpi and Python package passed"
