#!/usr/bin/env bash
# Fresh machine to green: installs dependencies, builds in Release, runs the whole test suite.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
cd "${REGBENCH_BUILD_DIR:-$root/build}"
ctest --output-on-failure -j"$(nproc)" --timeout 1200
