#!/usr/bin/env bash
# A Monte Carlo sweep as one MPI job: regbench-mpi shares the trials among the ranks with dynamic
# load balancing and writes one output directory (identical to a one-process run, timing aside).
#
#   sbatch --ntasks=64 scripts/slurm/mpi.sbatch SCENARIO OUT_DIR [regbench run options...]
#SBATCH --job-name=regbench-mpi
#SBATCH --output=slurm-mpi-%j.out
set -euo pipefail
# Slurm runs a copy of this script from its spool directory, so the binary is found by name:
# $REGBENCH_MPI, else regbench-mpi on PATH, else build/bin/regbench-mpi under the submit directory.
regbench_mpi=${REGBENCH_MPI:-$(command -v regbench-mpi || echo "${SLURM_SUBMIT_DIR:-.}/build/bin/regbench-mpi")}
scenario=${1:?usage: mpi.sbatch SCENARIO OUT_DIR [options]}
out=${2:?usage: mpi.sbatch SCENARIO OUT_DIR [options]}
shift 2
# OpenMPI's mpirun takes the ranks from the Slurm allocation. (`srun --mpi=pmix` needs Slurm built
# with a loadable PMIx; Debian's slurm-wlm on one node could not load it.) --resume: a requeued job
# continues from the journal.
exec ${MPIEXEC:-mpirun} "$regbench_mpi" run "$scenario" --out "$out" --threads 1 --no-plots --no-progress \
  --resume "$@"
