#!/bin/bash
# The table and the picture of the K shard files of docs/cluster/sweep.slurm:
#   sbatch --dependency=afterok:<jobid of the array> docs/cluster/sweep-report.slurm
#SBATCH --job-name=skyrelay-sweep-report
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=00:10:00
#SBATCH --output=results/sweep-report-%j.log
set -euo pipefail
SKYRELAY=${SKYRELAY:-./target/release/skyrelay}
OUT_DIR=${OUT_DIR:-results}

"$SKYRELAY" sweep-report "$OUT_DIR"/shard-*.jsonl --svg "$OUT_DIR/sweep.svg" \
  | tee "$OUT_DIR/sweep.txt"
"$SKYRELAY" sweep-report "$OUT_DIR"/shard-*.jsonl --json > "$OUT_DIR/sweep.json"
