#!/usr/bin/env bash
# Fresh machine to the paper's Table 1: installs dependencies, builds in Release, runs the main job.
# The run goes to the build directory (build/paper/ unless --out is given), not over the committed
# results/paper/ (scripts/results.sh regenerates that), so the clone stays as it was checked out:
# the run's timings, thread count and build identity differ from the committed ones on every run.
# A run with the default settings is then compared with the committed table, timings excepted.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${REGBENCH_BUILD_DIR:-$root/build}
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
cd "$root"
regbench="$build/bin/regbench"
if ! "$regbench" paper --help >/dev/null 2>&1; then
  "$regbench" --help
  "$regbench" methods
  exit 0
fi
# build/paper is the build's own copy, replaced on each run (paper refuses a run there without
# --force); a directory given with --out is the caller's, replaced only with their --force.
out=(--out "$build/paper")
force=(--force)
for arg in "$@"; do
  if [[ $arg == --out || $arg == --out=* ]]; then out=(); force=(); fi
  if [[ $arg == --force ]]; then force=(); fi
done
out+=("${force[@]}")
"$regbench" paper "${out[@]}" "$@"
if [[ $# -eq 0 ]]; then
  /usr/bin/python3 "$root/scripts/compare_table1.py" "$root/results/paper/table1.json" "$build/paper/table1.json"
fi
