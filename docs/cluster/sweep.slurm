#!/bin/bash
# A skyrelay sweep as a Slurm job array: task I of K runs shard I/K (0-based, as --shard
# takes it) and writes results/shard-I.jsonl; sweep-report merges the K files.
#
#   sbatch docs/cluster/sweep.slurm                      # 10 tasks of 2 cores
#   sbatch --dependency=afterok:<jobid> docs/cluster/sweep-report.slurm
#
# A requeued or re-submitted task continues its file (--resume keeps the finished runs and
# is a fresh start when the file does not exist yet). Settings come from the environment
# (sbatch --export=ALL,RUNS=2000 ...), with the defaults below.
#SBATCH --job-name=skyrelay-sweep
#SBATCH --array=0-9
#SBATCH --cpus-per-task=2
#SBATCH --mem=1G
#SBATCH --time=02:00:00
#SBATCH --output=results/sweep-%A_%a.log
set -euo pipefail

# The binary: built once on a login node (`module load rust` or rustup, then
# `cargo build --release`), or the container of docs/cluster/Dockerfile through your
# site's runtime (e.g. `apptainer exec skyrelay.sif skyrelay ...`).
SKYRELAY=${SKYRELAY:-./target/release/skyrelay}
SCENARIO=${SCENARIO:-scenarios/relay.toml}
RUNS=${RUNS:-10000}
OUT_DIR=${OUT_DIR:-results}

I=${SLURM_ARRAY_TASK_ID:?run this as a job array (sbatch), or set SLURM_ARRAY_TASK_ID}
K=${SLURM_ARRAY_TASK_COUNT:?set SLURM_ARRAY_TASK_COUNT to the number of tasks}
mkdir -p "$OUT_DIR"

"$SKYRELAY" sweep "$SCENARIO" --runs "$RUNS" --jobs "${SLURM_CPUS_PER_TASK:-2}" \
  --vary comms.latency_s=0..0.6/3 --vary comms.loss=0..0.1 \
  --shard "$I/$K" --out "$OUT_DIR/shard-$I.jsonl" --resume
