#!/usr/bin/env bash
# Tries the Slurm scripts on a one-node Slurm cluster on this machine (Debian's slurm-wlm and munge,
# started by hand: no systemd), then checks that the merged result equals a local one-process run
# (timing columns aside). Not part of CI: it installs and starts daemons as root.
#
#   bash scripts/slurm/try_one_node.sh [SCENARIO] [TRIALS] [SHARDS]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
scenario=${1:-crossing}
trials=${2:-40}
shards=${3:-4}
regbench=$root/build/bin/regbench
[ -x "$regbench" ] || { echo "build first: bash scripts/build.sh" >&2; exit 2; }
[ "$(id -u)" -eq 0 ] || { echo "run as root (it installs and starts slurmctld, slurmd, munged)" >&2; exit 2; }

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
fi

host=$(hostname -s)
cpus=$(nproc)
mem=$(($(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 1024))
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm /run/munge /var/lib/munge /var/log/munge
cat > /etc/slurm/slurm.conf <<CONF
ClusterName=regbench
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
ReturnToService=2
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
[ -s /etc/munge/munge.key ] || mungekey --create --keyfile /etc/munge/munge.key 2>/dev/null ||
  dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 2>/dev/null
chown -R munge:munge /etc/munge /run/munge /var/lib/munge /var/log/munge 2>/dev/null || true
chmod 0400 /etc/munge/munge.key
pgrep -x munged >/dev/null || runuser -u munge -- munged --force
pgrep -x slurmctld >/dev/null || slurmctld
pgrep -x slurmd >/dev/null || slurmd
for _ in $(seq 30); do sinfo -h -o %T 2>/dev/null | grep -qE 'idle|mix|alloc' && break; sleep 1; done
sinfo

work=$(mktemp -d /tmp/regbench-slurm.XXXXXX)
export REGBENCH=$regbench  # sbatch passes the environment on to the jobs
cd "$work"
array=$(sbatch --parsable --array=1-"$shards" --cpus-per-task=1 "$root/scripts/slurm/array.sbatch" \
  "$scenario" "$work/out" --trials "$trials")
merge=$(sbatch --parsable --dependency=afterok:"$array" "$root/scripts/slurm/merge.sbatch" "$work/out")
echo "submitted array $array ($shards tasks) and merge $merge; waiting"
t0=$(date +%s)
while squeue -h -j "$array,$merge" 2>/dev/null | grep -q .; do
  if squeue -h -j "$merge" -o %r 2>/dev/null | grep -q DependencyNeverSatisfied; then
    scancel "$merge"
    cat slurm-*.out >&2
    echo "a shard failed; the merge was cancelled" >&2
    exit 1
  fi
  sleep 2
done
echo "Slurm: $(($(date +%s) - t0)) s"
sacct -j "$merge" -n -o State 2>/dev/null | head -1 || true
[ -f "$work/out/merged/trials.csv" ] || { cat slurm-*.out >&2; echo "merge did not finish" >&2; exit 1; }

"$regbench" run "$scenario" --trials "$trials" --threads 1 --out "$work/local" --no-plots --no-progress
"$regbench" compare "$work/out/merged" "$work/local"
echo "Slurm array ($shards shards) = local run"

# The MPI job script, on the same node.
export REGBENCH_MPI=$root/build/bin/regbench-mpi OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
if [ -x "$REGBENCH_MPI" ]; then
  mpi=$(sbatch --parsable --ntasks="$cpus" "$root/scripts/slurm/mpi.sbatch" "$scenario" "$work/mpi" --trials "$trials")
  while squeue -h -j "$mpi" 2>/dev/null | grep -q .; do sleep 2; done
  "$regbench" compare "$work/mpi" "$work/local"
  echo "Slurm MPI job ($cpus ranks) = local run"
fi
echo "all in $work"
