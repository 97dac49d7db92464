# Sourced by the bench scripts (after `set -euo pipefail`): the checkout, the build and its CLI,
# the Python that sees Debian's packages, and a scratch directory removed when the script ends.
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${REGBENCH_BUILD_DIR:-$root/build}
regbench="$build/bin/regbench"
py=/usr/bin/python3
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
