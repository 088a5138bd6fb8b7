#!/bin/bash
# A Slurm job array flying campaigns/cessna172_gust.toml in 100 shards: array task I flies
# the runs whose index mod 100 is I (`sixdof batch --shard I/100`), each on the cores Slurm
# gives it; then one merge puts the shards' tables together, in run order:
#
#   jobid=$(sbatch --parsable campaigns/slurm/cessna172_gust.sbatch)
#   sbatch --dependency=afterok:$jobid --wrap "campaigns/slurm/cessna172_gust.sbatch merge"
#
# A requeued or re-submitted task resumes its shard (--resume) without redoing its finished
# runs. The same script runs without Slurm: SLURM_ARRAY_TASK_ID=I for each I in turn, then
# `merge` (docs/campaigns.md, Slurm). Environment: SIXDOF (the binary), CAMPAIGN, OUT,
# SHARDS, RUNS (only the first RUNS runs).
#SBATCH --job-name=cessna172-gust
#SBATCH --array=0-99
#SBATCH --cpus-per-task=4
#SBATCH --time=00:20:00
#SBATCH --output=cessna172-gust-%A_%a.log
set -euo pipefail
SIXDOF=${SIXDOF:-sixdof}
CAMPAIGN=${CAMPAIGN:-campaigns/cessna172_gust.toml}
OUT=${OUT:-cessna172-gust}
SHARDS=${SHARDS:-${SLURM_ARRAY_TASK_COUNT:-100}}
runs=()
if [ -n "${RUNS:-}" ]; then
    runs=(--runs "$RUNS")
fi
if [ "${1:-}" = merge ]; then
    shards=()
    for ((i = 0; i < SHARDS; i++)); do
        shards+=("$OUT/shard-$i")
    done
    exec "$SIXDOF" batch "$CAMPAIGN" "${runs[@]}" --merge "${shards[@]}" --out "$OUT/all"
fi
i=${SLURM_ARRAY_TASK_ID:?run as a Slurm array task, or set SLURM_ARRAY_TASK_ID}
exec "$SIXDOF" batch "$CAMPAIGN" "${runs[@]}" --shard "$i/$SHARDS" \
    --jobs "${SLURM_CPUS_PER_TASK:-1}" --resume --out "$OUT/shard-$i"
