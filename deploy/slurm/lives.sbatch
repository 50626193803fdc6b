#!/usr/bin/env bash
# One Slurm array task = one shard of a single-life protocol: the lives
# I, I+N, I+2N, ... of the plan (mtq-single-life --shard I/N), rows to
# RUN/results/lives-I-of-N.jsonl on the shared file system. A task that is
# cancelled and requeued, or requeued after a node failure, resumes its
# shard: the lives already in the run's rows are skipped.
#
# Submitted by `launch/mtq single-life ... --slurm N` (or `hard-lives --slurm
# N`), which passes the mtq-single-life arguments and sets MTQ_ROOT (the
# repository, built) and MTQ_SHARDS (N):
#   sbatch --array=0-$((N-1))%K --export=ALL,MTQ_ROOT=...,MTQ_SHARDS=N \
#       deploy/slurm/lives.sbatch --config C --run-dir RUN [...]
#SBATCH --job-name=mtq-lives
#SBATCH --cpus-per-task=1
#SBATCH --ntasks=1
#SBATCH --requeue
#SBATCH --open-mode=append
set -euo pipefail
: "${MTQ_ROOT:?MTQ_ROOT: the mtqwale repository (built)}"
: "${MTQ_SHARDS:?MTQ_SHARDS: the number of shards (the size of the array)}"
: "${SLURM_ARRAY_TASK_ID:?not a Slurm array task}"
# One life per core: the learner's algebra on this task's one CPU.
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 BLIS_NUM_THREADS=1
echo "mtq-lives: shard ${SLURM_ARRAY_TASK_ID}/${MTQ_SHARDS} of job ${SLURM_ARRAY_JOB_ID:-?}" \
     "on $(hostname), restart ${SLURM_RESTART_COUNT:-0}"
exec "${MTQ_ROOT}/build/bin/mtq-single-life" "$@" \
    --shard "${SLURM_ARRAY_TASK_ID}/${MTQ_SHARDS}" --id "${SLURM_ARRAY_TASK_ID}"
