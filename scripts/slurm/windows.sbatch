#!/usr/bin/env bash
# A windowed solve of a recording (e.g. a day) as a Slurm job array: task K of N solves block K of
# N of the windows (`regbench solve --window-shard K/N`) into OUT_DIR/part-K-of-N.json;
# windows_merge.sbatch (submitted with --dependency=afterok on this array, with the same solve
# options) takes the windows from the parts and writes OUT_DIR/RESULT.json, the file a single
# `regbench solve --window W …` writes (timing aside): a window's answer depends on its plots and
# the options alone.
#
#   sbatch --array=1-24 scripts/slurm/windows.sbatch SENSORS.json PLOTS.csv OUT_DIR --window 3600 \
#          --method ml-track [other regbench solve options...]
#
# Environment: REGBENCH, the regbench binary (see below).
#SBATCH --job-name=regbench-windows
#SBATCH --cpus-per-task=2
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
# Slurm runs a copy of this script from its spool directory, so the binary is found by name:
# $REGBENCH, else regbench on PATH, else build/bin/regbench under the directory sbatch was run from.
regbench=${REGBENCH:-$(command -v regbench || echo "${SLURM_SUBMIT_DIR:-.}/build/bin/regbench")}
usage="usage: windows.sbatch SENSORS.json PLOTS.csv OUT_DIR --window W [solve options]"
sensors=${1:?$usage}
plots=${2:?$usage}
out=${3:?$usage}
shift 3
k=${SLURM_ARRAY_TASK_ID:?not inside a Slurm job array}
n=${SLURM_ARRAY_TASK_COUNT:?not inside a Slurm job array}
# Array indices may start anywhere and step (0-23 or 1-24, or 1-16:2): block = position in the array,
# 1-based.
k=$(((k - ${SLURM_ARRAY_TASK_MIN:-1}) / ${SLURM_ARRAY_TASK_STEP:-1} + 1))
threads=${SLURM_CPUS_PER_TASK:-1}
mkdir -p "$out"
# A requeued task solves its block again and replaces its part (written atomically).
exec "$regbench" solve --sensors "$sensors" --plots "$plots" --window-shard "$k/$n" --threads "$threads" \
  --out "$out/part-$k-of-$n.json" "$@"
