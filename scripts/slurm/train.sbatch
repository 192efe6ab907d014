#!/usr/bin/env bash
# Trains one classifier over several nodes, one gf-train process per node (gf-train --distributed true):
# srun starts the processes, each learns its rank and the world size from SLURM_PROCID / SLURM_NTASKS,
# and all of them meet at MASTER_ADDR:MASTER_PORT, the job's first node.
#
#   sbatch --nodes=4 scripts/slurm/train.sbatch --config configs/train/robust.json \
#     --objects runs/study/objects --grasps runs/study/grasps --observations runs/study/observations \
#     --mined runs/study/mined --output runs/study/models/robust --seed 0
#   (every argument goes to gf-train; the folders must be on a file system all nodes share)
#
# The log is gf-train-<job>.out in the folder sbatch was run from, with every rank's output (srun
# --label prefixes each line with its rank). Command-line options override the directives below.
#
#SBATCH --job-name=gf-train
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=8
#SBATCH --mem=16G
#SBATCH --time=12:00:00
#SBATCH --output=gf-train-%j.out
set -euo pipefail
BIN=${GF_BIN:-build/bin}
# Always this job's first node: a MASTER_ADDR exported from the submitting shell would name a machine
# outside the allocation.
MASTER_ADDR=$(scontrol show hostnames "$SLURM_JOB_NODELIST" | head -1)
export MASTER_ADDR
# gf-train prefers torchrun's WORLD_SIZE/RANK to srun's SLURM_NTASKS/SLURM_PROCID; inherited from the
# submitting shell (sbatch exports it), they would give every process the same rank.
unset WORLD_SIZE RANK LOCAL_RANK
# A port per job, so two training jobs that share a first node do not collide (gf-train derives the
# same one itself; exported here so the log shows it and a user can choose another).
export MASTER_PORT=${MASTER_PORT:-$((20000 + SLURM_JOB_ID % 20000))}
echo "gf-train: ${SLURM_NTASKS:-?} processes on ${SLURM_JOB_NODELIST:-?}, rendezvous ${MASTER_ADDR}:${MASTER_PORT}"
# --kill-on-bad-exit: one rank that dies would leave the others waiting for it in a collective.
# --threads before "$@", so an explicit --threads of the user's wins (the last value counts).
exec srun --kill-on-bad-exit=1 --label "$BIN/gf-train" --distributed true \
  --threads "${SLURM_CPUS_PER_TASK:-1}" "$@"
