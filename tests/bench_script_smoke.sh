#!/usr/bin/env bash
# One smoke run of a bench/*.sh script at a small size, as ctest's BenchScript.* cases run it:
#   bash tests/bench_script_smoke.sh SCRIPT [--expect FILE]... -- ARGS...
# Every "@OUT@" in ARGS becomes a scratch directory of this run's own (removed at the end). Fails when
# the script fails, when an expected file is missing or empty in that directory afterwards, or when
# the script's own checks say so in its output (ctest's FAIL_REGULAR_EXPRESSION on these cases).
# REGBENCH_BUILD_DIR (set by ctest) names the build whose binaries the script runs.
set -euo pipefail
script=$1
shift
expect=()
while (($#)) && [[ $1 != -- ]]; do
  case $1 in
    --expect) expect+=("$2"); shift 2 ;;
    *) echo "bench_script_smoke.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[[ ${1:-} == -- ]] && shift
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
args=()
for a in "$@"; do args+=("${a//@OUT@/$out}"); done
bash "$script" "${args[@]}"
for f in "${expect[@]}"; do
  [[ -s $out/$f ]] || { echo "bench_script_smoke.sh: $(basename "$script") wrote no $f" >&2; exit 1; }
done
echo "bench_script_smoke.sh: $(basename "$script") ran; wrote ${expect[*]:-nothing it was asked for}"
