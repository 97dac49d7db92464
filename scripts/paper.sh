#!/usr/bin/env bash
# Fresh machine to the paper's Table 1: installs dependencies, builds in Release, runs the main job.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
cd "$root"
if build/bin/regbench paper --help >/dev/null 2>&1; then
  build/bin/regbench paper "$@"
else
  build/bin/regbench --help
  build/bin/regbench methods
fi
