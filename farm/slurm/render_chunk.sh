#!/usr/bin/env bash
# One task of a Slurm job array made by farm/slurm/render.sh: renders chunk
# number SLURM_ARRAY_TASK_ID of the frames FIRST..LAST (CHUNK frames each)
# from the visual state file.
#
# args: KANAGAWA INPUT PRESET FIRST LAST CHUNK STATE OUT SIZE VIEW [EXTRA...]
# (VIEW: X0,Y0,X1,Y1, or empty for the state file's framing)
#SBATCH --job-name=kanagawa-render
#SBATCH --cpus-per-task=1
set -euo pipefail
kanagawa=$1 input=$2 preset=$3 first=$4 last=$5 chunk=$6 state=$7 out=$8 size=$9 view=${10}
shift 10
a=$((first + ${SLURM_ARRAY_TASK_ID:?not a task of a Slurm job array} * chunk))
b=$((a + chunk - 1))
if [ "$b" -gt "$last" ]; then b=$last; fi
echo "render-$a..$b"
framing=()
if [ -n "$view" ]; then framing=(--view "$view"); fi
exec "$kanagawa" render "$input" --preset "$preset" --state "$state" --frames "$a..$b" \
    --size "$size" "${framing[@]}" --out "$out" --overwrite "$@"
