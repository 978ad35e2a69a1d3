#!/bin/bash
# A Slurm job array running one rangenav batch in 16 shards (docs/batch.md).
#   sbatch docs/examples/batch-slurm.sh
# then, when every task has ended (or chain it: sbatch --dependency=afterany:JOBID ...):
#   rangenav merge-manifests /data/out/*.json -o /data/out-all.json
#SBATCH --job-name=rangenav-batch
#SBATCH --array=0-15                 # shard indices 0..15: must match --shards below
#SBATCH --cpus-per-task=4
#SBATCH --mem=4G
#SBATCH --time=02:00:00
#SBATCH --requeue                    # a requeued task resumes (--resume) where it stopped
#SBATCH --output=logs/rangenav-%A_%a.log
set -euo pipefail

# The shard index comes from SLURM_ARRAY_TASK_ID (minus SLURM_ARRAY_TASK_MIN); rangenav checks
# that SLURM_ARRAY_TASK_COUNT equals --shards. The glob is quoted: rangenav expands and sorts it,
# so every task sees the same list and takes every 16th file of it.
# Exit status: 0 every input of the shard succeeded, 1 some failed (listed in the shard's
# manifest; Slurm marks the task FAILED), 2 bad usage or a bad pipeline.
srun rangenav batch /data/pipelines/range-planes.yaml \
  --inputs '/data/scans/*.range' \
  --out /data/out \
  -j "${SLURM_CPUS_PER_TASK}" \
  --shards 16 \
  --resume
