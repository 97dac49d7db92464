#!/usr/bin/env bash
# Merges the parts windows.sbatch wrote under OUT_DIR: the whole-span solve, the windows taken
# from the parts, their fusion and tests → OUT_DIR/RESULT.json. Give the solve options the array
# had (a part of other data, methods or window options is refused, naming the field).
#
#   sbatch --dependency=afterok:ARRAY_JOB_ID scripts/slurm/windows_merge.sbatch SENSORS.json \
#          PLOTS.csv OUT_DIR --window 3600 --method ml-track [the same solve options...]
#SBATCH --job-name=regbench-windows-merge
#SBATCH --cpus-per-task=2
#SBATCH --output=slurm-windows-merge-%j.out
set -euo pipefail
regbench=${REGBENCH:-$(command -v regbench || echo "${SLURM_SUBMIT_DIR:-.}/build/bin/regbench")}
usage="usage: windows_merge.sbatch SENSORS.json PLOTS.csv OUT_DIR --window W [solve options]"
sensors=${1:?$usage}
plots=${2:?$usage}
out=${3:?$usage}
shift 3
shopt -s nullglob
parts=()
for p in "$out"/part-*-of-*.json; do parts+=(--window-part "$p"); done
((${#parts[@]})) || { echo "windows_merge.sbatch: no part files under $out" >&2; exit 2; }
exec "$regbench" solve --sensors "$sensors" --plots "$plots" --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --out "$out/RESULT.json" "${parts[@]}" "$@"
