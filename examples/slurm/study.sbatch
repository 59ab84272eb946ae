#!/bin/bash
# One shard of a flexarm study per task of a Slurm job array.
#
#   sbatch --array=1-8 examples/slurm/study.sbatch FILE OUT
#
# Task K of N writes OUT-shard-K-of-N/ (flexarm reads SLURM_ARRAY_TASK_ID,
# _MIN and _COUNT itself; arrays need not start at 1). --resume makes a
# requeued or pre-empted task keep the rows it had finished. Join the
# shards with `flexarm merge OUT-shard-*-of-N --out OUT` (submit.sh queues
# that as a dependent job). Set FLEXARM to the binary if it is not on PATH.
#SBATCH --job-name=flexarm-study
#SBATCH --cpus-per-task=2
#SBATCH --requeue
#SBATCH --output=flexarm-study-%A_%a.out
set -euo pipefail
file=$1
out=$2
flexarm=${FLEXARM:-flexarm}
# rayon uses the task's CPUs, not the node's.
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
k=$((SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN + 1))
exec "$flexarm" study "$file" --resume --quiet --out "$out-shard-$k-of-$SLURM_ARRAY_TASK_COUNT"
