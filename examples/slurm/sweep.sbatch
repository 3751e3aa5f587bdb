#!/bin/bash
# A scenario-family sweep as a Slurm job array: each array task runs its shard (workcell
# reads SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT), all into one folder, and a
# requeued task continues where it stopped (--resume). Submit from the repository's root
# after `cargo build --release`:
#
#   sbatch --array=0-3 examples/slurm/sweep.sbatch benchmarks/walk_in.toml out/sweeps/walk_in
#
# then, when the array is done: target/release/workcell report out/sweeps/walk_in
#SBATCH --job-name=workcell-sweep
#SBATCH --cpus-per-task=2
#SBATCH --time=02:00:00
#SBATCH --output=workcell-sweep-%A_%a.log
set -euo pipefail
family=${1:?usage: sbatch --array=0-N examples/slurm/sweep.sbatch FAMILY.toml [OUT_DIR]}
out=${2:-out/sweeps/$(basename "$family" .toml)}
workcell=${WORKCELL:-target/release/workcell}
# RUNS, when set, overrides the family's number of draws.
exec "$workcell" sweep "$family" --out "$out" --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  ${RUNS:+--runs "$RUNS"} --resume
