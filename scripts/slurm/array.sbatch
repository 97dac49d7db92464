#!/usr/bin/env bash
# A Monte Carlo sweep as a Slurm job array: task K of N runs shard K/N of the experiment into its
# own directory; merge.sbatch (submitted with --dependency=afterok on this array) joins them.
# Results do not depend on the sharding: trial t of grid point g always has seed derive_seed(S, g, t).
#
#   sbatch --array=1-8 scripts/slurm/array.sbatch SCENARIO OUT_DIR [regbench run options...]
#
# Environment: REGBENCH, the regbench binary (see below).
#SBATCH --job-name=regbench-shard
#SBATCH --cpus-per-task=2
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
# Slurm runs a copy of this script from its spool directory, so the binary is found by name:
# $REGBENCH, else regbench on PATH, else build/bin/regbench under the directory sbatch was run from.
regbench=${REGBENCH:-$(command -v regbench || echo "${SLURM_SUBMIT_DIR:-.}/build/bin/regbench")}
scenario=${1:?usage: array.sbatch SCENARIO OUT_DIR [options]}
out=${2:?usage: array.sbatch SCENARIO OUT_DIR [options]}
shift 2
k=${SLURM_ARRAY_TASK_ID:?not inside a Slurm job array}
n=${SLURM_ARRAY_TASK_COUNT:?not inside a Slurm job array}
# Array indices may start anywhere and step (0-7 or 1-8, or 1-16:2): shard = position in the array,
# 1-based.
k=$(((k - ${SLURM_ARRAY_TASK_MIN:-1}) / ${SLURM_ARRAY_TASK_STEP:-1} + 1))
threads=${SLURM_CPUS_PER_TASK:-1}
# --resume makes a requeued task continue from its journal instead of starting over.
exec "$regbench" run "$scenario" --shard "$k/$n" --threads "$threads" --out "$out/shard-$k-of-$n" \
  --no-plots --no-progress --resume "$@"
