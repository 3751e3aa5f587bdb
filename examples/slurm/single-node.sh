#!/bin/bash
# Proves the cluster path on one Debian machine: stands up a single-node Slurm cluster
# (slurm-wlm and munge, installed if missing; run as root), submits a scenario-family sweep
# as a job array through examples/slurm/sweep.sbatch, waits for it, and writes the report
# from the shards' parts. Not part of `cargo test`.
#
#   examples/slurm/single-node.sh [FAMILY.toml] [SHARDS] [RUNS]
#
# Defaults: benchmarks/walk_in.toml, 3 shards, 12 draws. The table and report go to
# out/slurm/<family>/.
set -euo pipefail
cd "$(dirname "$0")/../.."
family=${1:-benchmarks/walk_in.toml}
shards=${2:-3}
runs=${3:-12}
out=out/slurm/$(basename "$family" .toml)

if ! command -v slurmctld > /dev/null || ! command -v munged > /dev/null; then
  apt-get install -y slurm-wlm munge
fi
[ -x target/release/workcell ] || cargo build --release -p workcell-app

# Munge: the key and the daemon slurm authenticates through.
if [ ! -s /etc/munge/munge.key ]; then
  if command -v mungekey > /dev/null; then mungekey --create --force; else create-munge-key -f; fi
fi
chown munge:munge /etc/munge/munge.key && chmod 400 /etc/munge/munge.key
mkdir -p /run/munge && chown munge:munge /run/munge
pgrep -x munged > /dev/null || runuser -u munge -- /usr/sbin/munged

# Slurm: this machine as controller and only node, without cgroups or accounting.
host=$(hostname -s)
cpus=$(nproc)
memory=$(awk '/MemTotal/ { print int($2 / 1024 * 0.8) }' /proc/meminfo)
mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
cat > /etc/slurm/slurm.conf <<CONF
ClusterName=workcell
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=main Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
pgrep -x slurmctld > /dev/null || slurmctld
pgrep -x slurmd > /dev/null || slurmd
for _ in $(seq 30); do
  sinfo -h -o %T 2>/dev/null | grep -qE 'idle|mixed|allocated' && break
  sleep 1
done
sinfo

# The sweep: one array task per shard, each on one CPU, all into one folder.
rm -rf "$out"
mkdir -p "$out"
echo "submitting $shards shards of $runs draws of $family"
RUNS=$runs sbatch --wait --array=0-$((shards - 1)) --cpus-per-task=1 \
  --output="$out/slurm-%A_%a.log" --chdir="$PWD" \
  examples/slurm/sweep.sbatch "$family" "$out"
ls -l "$out"
target/release/workcell report "$out" --worst 1
