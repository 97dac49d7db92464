# Sourced by the bench scripts (after `set -euo pipefail`): the checkout, the build and its CLI,
# the Python that sees Debian's packages, and a scratch directory removed when the script ends.
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${REGBENCH_BUILD_DIR:-$root/build}
regbench="$build/bin/regbench"
py=/usr/bin/python3
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

# The options of the scripts that take only --out DIR and --trials N: `out_and_trials NAME "$@"`
# sets $out and $trials (their defaults set before) and refuses anything else, naming script NAME.
out_and_trials() {
  local name=$1
  shift
  while (($#)); do
    case $1 in
      --out) out=$2; shift 2 ;;
      --trials) trials=$2; shift 2 ;;
      *) echo "bench/$name: unknown argument '$1'" >&2; exit 2 ;;
    esac
  done
}

# How this script's processes were scheduled, for the figures' notes: under SCHED_FIFO
# (`chrt -f 10 bash bench/X.sh`) other work on a shared machine does not take the cores from them.
scheduling_note() {
  if chrt -p $$ 2>/dev/null | grep -q SCHED_FIFO; then
    echo "run under SCHED_FIFO (chrt -f): other work on the machine did not take the cores"
  else
    echo "normal scheduling: other work on the machine shares the cores"
  fi
}
