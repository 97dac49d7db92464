#!/usr/bin/env bash
# regbench-mpi under `mpirun -n 2` gives the same directory as a one-process run (timing columns
# aside), also when it resumes an interrupted (here: smaller) run or one whose last job has trace
# rows only, and a bad argument is exit 2 on every rank without a hang.
#   mpi_equals_local.sh BIN_DIR MPIEXEC
set -euo pipefail
bin=$1
mpiexec=$2
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
methods=paper-ga,ceres-ml,ls-linear,ekf-bias,pagmo-de
"$bin/regbench" run crossing --methods "$methods" --trials 8 --threads 1 --out "$work/local" --no-plots --no-progress
timeout 300 "$mpiexec" -n 2 "$bin/regbench-mpi" run crossing --methods "$methods" --trials 8 --out "$work/mpi" \
  --no-plots --no-progress
"$bin/regbench" compare "$work/mpi" "$work/local"
timeout 300 "$mpiexec" -n 2 "$bin/regbench-mpi" run crossing --methods "$methods" --trials 3 --out "$work/resumed" \
  --no-plots --no-progress
timeout 300 "$mpiexec" -n 2 "$bin/regbench-mpi" run crossing --methods "$methods" --trials 8 --resume \
  --out "$work/resumed" --no-plots --no-progress
"$bin/regbench" compare "$work/resumed" "$work/local"
# Interrupted between a job's trace rows and its trials rows: the job is run again on resume.
mkdir "$work/torn"
cp "$work/local/run.json" "$work/torn/"
awk -F, 'NR == 1 || $2 != 7' "$work/local/trials.csv" >"$work/torn/trials.partial.csv"
cp "$work/local/trace.csv" "$work/torn/trace.partial.csv"
timeout 300 "$mpiexec" -n 2 "$bin/regbench-mpi" run crossing --methods "$methods" --trials 8 --resume \
  --out "$work/torn" --no-plots --no-progress
"$bin/regbench" compare "$work/torn" "$work/local"
set +e
timeout 120 "$mpiexec" -n 2 "$bin/regbench-mpi" run crossing --methods no-such-method --out "$work/bad" \
  --no-plots >/dev/null 2>&1
status=$?
set -e
[ "$status" -eq 2 ] || { echo "a bad method gave exit status $status, expected 2" >&2; exit 1; }
[ ! -e "$work/bad" ] || { echo "a refused run left $work/bad behind" >&2; exit 1; }
echo "regbench-mpi: equal to the local run, resume equal, bad input exit 2"
