#!/usr/bin/env bash
# Joins the shard directories that array.sbatch wrote under OUT_DIR into OUT_DIR/merged.
#
#   sbatch --dependency=afterok:ARRAY_JOB_ID scripts/slurm/merge.sbatch OUT_DIR
#SBATCH --job-name=regbench-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-merge-%j.out
set -euo pipefail
# Slurm runs a copy of this script from its spool directory, so the binary is found by name:
# $REGBENCH, else regbench on PATH, else build/bin/regbench under the directory sbatch was run from.
regbench=${REGBENCH:-$(command -v regbench || echo "${SLURM_SUBMIT_DIR:-.}/build/bin/regbench")}
out=${1:?usage: merge.sbatch OUT_DIR}
shopt -s nullglob
shards=("$out"/shard-*-of-*)
((${#shards[@]})) || { echo "merge.sbatch: no shard directories under $out" >&2; exit 2; }
# Every shard of the array must be there (a task that failed, or was never run, leaves a hole that
# merge would only warn about): shard-K-of-N for each K of each N found.
missing=()
for n in $(printf '%s\n' "${shards[@]##*-of-}" | sort -u); do
  [[ $n =~ ^[1-9][0-9]*$ ]] || { echo "merge.sbatch: $out/shard-*-of-$n: not a shard directory of array.sbatch" >&2; exit 2; }
  for ((k = 1; k <= n; ++k)); do [[ -d $out/shard-$k-of-$n ]] || missing+=("$out/shard-$k-of-$n"); done
done
((${#missing[@]} == 0)) || { echo "merge.sbatch: missing shard directories: ${missing[*]} (rerun those tasks)" >&2; exit 2; }
exec "$regbench" merge "$out/merged" "${shards[@]}" --no-plots
