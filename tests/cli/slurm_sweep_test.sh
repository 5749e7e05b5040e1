#!/usr/bin/env bash
# scripts/slurm_sweep.sh with Slurm's array variables set by hand (the array
# starting at 1, as --array=1-3 does): its merge of three shards must be the
# unsharded knee_sweep CSV byte for byte.
# Usage: slurm_sweep_test.sh KNEE_SWEEP SOURCE_DIR WORK_DIR
set -euo pipefail
knee_sweep=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
printf '%s\n' 'seed: 3' 'samples: 4' 'parameters:' \
  '  plant.muscle.c0: {uniform: {min: 70, max: 120}}' \
  '  controller.scheduler.fatigue_threshold: {grid: [0.9, 0.95]}' >"$work/sweep.yaml"
"$knee_sweep" --config "$src/config/paper.yaml" --sweep "$work/sweep.yaml" \
  --set simulation.duration_s=30 >"$work/all.csv" 2>/dev/null
# The script passes no --set: a base file with the same 30 s run.
sed 's/^  duration_s: 100 .*/  duration_s: 30/' "$src/config/paper.yaml" >"$work/base.yaml"
grep -q '^  duration_s: 30$' "$work/base.yaml"
for id in 1 2 3; do
  SLURM_ARRAY_TASK_ID=$id SLURM_ARRAY_TASK_MIN=1 SLURM_ARRAY_TASK_COUNT=3 KNEE_SWEEP="$knee_sweep" \
    "$src/scripts/slurm_sweep.sh" "$work/base.yaml" "$work/sweep.yaml" "$work/out" 2>/dev/null
done
"$src/scripts/slurm_sweep.sh" --merge "$work/out" >"$work/merged.csv"
cmp "$work/all.csv" "$work/merged.csv"
[ "$(wc -l <"$work/all.csv")" -eq 9 ]
echo "merged 3 shards: $(wc -l <"$work/merged.csv") lines, identical to the unsharded run"
