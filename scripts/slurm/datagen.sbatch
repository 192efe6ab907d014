#!/usr/bin/env bash
# Labels an object set as a Slurm job array: array task K labels objects K, K+N, K+2N, ... of the sorted
# manifest, where N is the array size. Safe to resubmit: finished objects are skipped and interrupted
# ones resume from their last checkpointed chunk.
#
#   sbatch --array=0-31 scripts/slurm/datagen.sbatch runs/study/objects runs/study/grasps
#   (extra gf-datagen options after the two folders, e.g. --antipodal 20000 --random 5000)
#
# The log of task K is gf-datagen-<job>_<K>.out in the folder sbatch was run from. Slurm does not
# create the folders of --output (a missing one fails the task before it starts, with no log at all),
# so a log folder must exist first:  mkdir -p logs && sbatch --output=logs/%x-%A_%a.out ...
# Command-line options override the directives below (e.g. --cpus-per-task=2 --mem=1G on small nodes).
# Use a contiguous range (--array=0-31, a %limit is fine): the shard is the task ID minus the smallest ID,
# out of the number of tasks, so a step (0-30:2) or a list (3,7) is a different split, or an error. To
# rerun failed tasks, resubmit the whole array: finished objects are skipped at no cost.
#
#SBATCH --job-name=gf-datagen
#SBATCH --cpus-per-task=8
#SBATCH --mem=4G
#SBATCH --time=04:00:00
#SBATCH --output=gf-datagen-%A_%a.out
set -euo pipefail
OBJECTS=${1:?usage: sbatch --array=0-N scripts/slurm/datagen.sbatch OBJECTS_DIR OUTPUT_DIR [options]}
OUTPUT=${2:?usage: sbatch --array=0-N scripts/slurm/datagen.sbatch OBJECTS_DIR OUTPUT_DIR [options]}
shift 2
BIN=${GF_BIN:-build/bin}
# gf-datagen reads SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT itself when --shard is not given.
exec "$BIN/gf-datagen" --objects "$OBJECTS" --output "$OUTPUT" \
  --threads "${SLURM_CPUS_PER_TASK:-0}" --progress=false "$@"
