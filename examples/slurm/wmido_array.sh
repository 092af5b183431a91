#!/usr/bin/env bash
# A cohort on a Slurm cluster: one array task per shard of a `wmido batch`
# manifest; task k of N runs shard k+1 of N (`--shard` counts from 1,
# array indices from --array's first), each trial on its own core.
#
#   sbatch --array=0-3 examples/slurm/wmido_array.sh cohort.csv
#
# Four tasks, each solving every fourth trial (trial j, from 0 in manifest
# order, in shard j mod 4 + 1) into the folders the manifest names (on a
# file system the nodes share), and writing batch_summary.I-of-4.csv beside
# the manifest. Resubmitting the same array after a failure or a timeout
# solves only the trials not complete (`wmido batch` skips the rest).
#SBATCH --job-name=wmido
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --output=wmido-%A_%a.out
set -euo pipefail

manifest=${1:?usage: sbatch --array=0-N wmido_array.sh MANIFEST}
wmido=${WMIDO:-wmido}
: "${SLURM_ARRAY_TASK_ID:?not an array task (submit with sbatch --array=...)}"
: "${SLURM_ARRAY_TASK_COUNT:?}"
# --array=0-3: task 0 is shard 1; --array=1-4 works too (from the first index)
first=${SLURM_ARRAY_TASK_MIN:-0}
shard=$((SLURM_ARRAY_TASK_ID - first + 1))

exec "$wmido" batch "$manifest" --jobs "${SLURM_CPUS_PER_TASK:-1}" \
    --shard "$shard/$SLURM_ARRAY_TASK_COUNT"
