#!/usr/bin/env bash
# knee_sweep as a Slurm job array (docs/sweep.md). Each array task runs one
# shard, --shard i/N with i counted from the array's first index, into
# OUTDIR/shard_<i>.csv; the merge step joins the shards into the unsharded
# run's CSV, byte for byte (one header, rows sorted by scenario index).
#
#   jid=$(sbatch --parsable --array=0-15 scripts/slurm_sweep.sh config/paper.yaml cohort.yaml out/)
#   sbatch --dependency=afterok:$jid --wrap "scripts/slurm_sweep.sh --merge out/ > out/results.csv"
#
# The same merge serves any sharded run, e.g. GNU parallel on one machine:
#   parallel knee_sweep --config config/paper.yaml --sweep cohort.yaml --shard {}/4 --out out/shard_{}.csv ::: 0 1 2 3
#   scripts/slurm_sweep.sh --merge out/ > results.csv
# Environment: KNEE_SWEEP (the program; default knee_sweep on PATH, or
# build/default/apps/knee_sweep of this checkout), SLURM_CPUS_PER_TASK (--jobs).
#SBATCH --job-name=knee_sweep
#SBATCH --cpus-per-task=1
#SBATCH --output=knee_sweep_%A_%a.log
set -euo pipefail

if [ "${1:-}" = "--merge" ]; then
  dir=${2:?usage: slurm_sweep.sh --merge OUTDIR}
  shopt -s nullglob
  shards=("$dir"/shard_*.csv)
  [ ${#shards[@]} -gt 0 ] || { echo "slurm_sweep.sh: no $dir/shard_*.csv" >&2; exit 2; }
  header=$(head -n 1 "${shards[0]}")
  for s in "${shards[@]}"; do
    [ "$(head -n 1 "$s")" = "$header" ] || { echo "slurm_sweep.sh: $s: another sweep's header" >&2; exit 3; }
  done
  printf '%s\n' "$header"
  tail -q -n +2 "${shards[@]}" | LC_ALL=C sort -t, -k1,1n
  exit 0
fi

base=${1:?usage: slurm_sweep.sh BASE.yaml SWEEP.yaml OUTDIR}
sweep=${2:?usage: slurm_sweep.sh BASE.yaml SWEEP.yaml OUTDIR}
out=${3:?usage: slurm_sweep.sh BASE.yaml SWEEP.yaml OUTDIR}
: "${SLURM_ARRAY_TASK_ID:?not in a Slurm job array (sbatch --array=0-N)}"
: "${SLURM_ARRAY_TASK_COUNT:?not in a Slurm job array}"
shard=$(( SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0} ))
program=${KNEE_SWEEP:-}
if [ -z "$program" ]; then
  # sbatch runs a copy of this script from slurmd's spool directory, so $0
  # names the checkout only when the script is run by hand: under sbatch, set
  # KNEE_SWEEP or put knee_sweep on PATH.
  here=$(cd "$(dirname "$0")/.." && pwd)
  if command -v knee_sweep >/dev/null; then program=knee_sweep; else program=$here/build/default/apps/knee_sweep; fi
fi
command -v "$program" >/dev/null || { echo "slurm_sweep.sh: $program: not found (set KNEE_SWEEP)" >&2; exit 2; }
mkdir -p "$out"
exec "$program" --config "$base" --sweep "$sweep" --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  --shard "$shard/$SLURM_ARRAY_TASK_COUNT" --out "$out/shard_$shard.csv"
