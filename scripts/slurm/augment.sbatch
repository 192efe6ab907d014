#!/usr/bin/env bash
# Mines perturbations of labelled grasps (gf-augment) as a Slurm job array, sharded like datagen.sbatch:
# array task K mines objects K, K+N, ... of the sorted manifest (the deal is over the whole manifest,
# so --split train leaves some tasks less to do, never a different object). It reads the grasp files,
# so submit it after the datagen array has finished, e.g. with a dependency:
#
#   dg=$(sbatch --parsable --array=0-31 scripts/slurm/datagen.sbatch runs/study/objects runs/study/grasps)
#   sbatch --array=0-31 --dependency=afterok:$dg scripts/slurm/augment.sbatch \
#     runs/study/objects runs/study/grasps runs/study/mined --split train --max_parents 500
#   (extra gf-augment options after the three folders)
#
# Logs, option overrides, array ranges and resubmission: as in datagen.sbatch (gf-augment-<job>_<K>.out
# in the folder sbatch was run from; a contiguous --array range; resubmit the whole array).
#
#SBATCH --job-name=gf-augment
#SBATCH --cpus-per-task=8
#SBATCH --mem=4G
#SBATCH --time=04:00:00
#SBATCH --output=gf-augment-%A_%a.out
set -euo pipefail
usage="usage: sbatch --array=0-N scripts/slurm/augment.sbatch OBJECTS_DIR GRASPS_DIR OUTPUT_DIR [options]"
OBJECTS=${1:?$usage}
GRASPS=${2:?$usage}
OUTPUT=${3:?$usage}
shift 3
BIN=${GF_BIN:-build/bin}
# gf-augment reads SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT itself when --shard is not given.
exec "$BIN/gf-augment" --objects "$OBJECTS" --grasps "$GRASPS" --output "$OUTPUT" \
  --threads "${SLURM_CPUS_PER_TASK:-0}" --progress=false "$@"
