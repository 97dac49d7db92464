#!/usr/bin/env bash
# Start-up benchmark: spawns a command (default `build/bin/regbench methods`) N times (default 15)
# and prints the median, minimum and maximum wall time in milliseconds. The start-up of a command
# that runs no method is what every short command pays (libraries loaded, static initialisation).
#   bash bench/startup.sh [-n N] [--max-ms M] [COMMAND ARGS...]
# With --max-ms, exits 1 when the median exceeds M.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
runs=15
max_ms=""
while (($#)); do
  case "$1" in
    -n) runs=$2; shift 2 ;;
    --max-ms) max_ms=$2; shift 2 ;;
    *) break ;;
  esac
done
(($#)) || set -- "${REGBENCH_BUILD_DIR:-$root/build}/bin/regbench" methods
"$@" >/dev/null  # warm the page cache; fail early if it does not run
times=()
for ((i = 0; i < runs; ++i)); do
  t0=$(date +%s%N)
  "$@" >/dev/null
  t1=$(date +%s%N)
  times+=($(((t1 - t0) / 1000)))
done
read -r median lo hi < <(printf '%s\n' "${times[@]}" | sort -n |
  awk '{v[NR] = $1} END {m = NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2;
       printf "%.1f %.1f %.1f\n", m / 1000, v[1] / 1000, v[NR] / 1000}')
echo "startup: $* — median ${median} ms over ${runs} runs (min ${lo}, max ${hi})"
if [[ -n "$max_ms" ]] && awk -v m="$median" -v x="$max_ms" 'BEGIN {exit !(m > x)}'; then
  echo "startup: median ${median} ms exceeds ${max_ms} ms" >&2
  exit 1
fi
