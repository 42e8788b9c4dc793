#!/usr/bin/env bash
# A kanagawa render on a Slurm cluster: one job computes the visual state of
# every frame (`kanagawa state`), then a job array renders the frames from it
# in chunks (`kanagawa render --state`), each task after the state job. The
# chunks are the Flamenco job type's (farm/flamenco/kanagawa.js): FIRST..,
# CHUNK frames each, the last one shorter.
#
# usage: farm/slurm/render.sh --input SIM --preset P --frames A..B --out DIR
#            [--chunk-size N (10)] [--size WxH (1280x720)] [--state FILE]
#            [--view X0,Y0,X1,Y1] [--kanagawa BIN (kanagawa)] [--wait]
#            [-- EXTRA ARGS...]
#
# EXTRA ARGS go to every command (such as --set water_fill=#204080), --view
# to the render tasks only (without it, a render from the state file fits
# the particles of every frame).
# Prints the chunks (render-A..B, one a line), then the two job ids. With
# --wait it returns when every task has ended, with the highest exit status
# of the array's tasks. Paths must mean the same on every node. Slurm's logs
# go to DIR/slurm-logs.
set -euo pipefail

HERE="$(cd "$(dirname "$0")" && pwd)"
kanagawa=kanagawa chunk=10 size=1280x720 view="" state="" input="" preset="" frames="" out="" wait=""
die() { echo "farm/slurm/render.sh: $*" >&2; exit 2; }
while [ $# -gt 0 ]; do
    case "$1" in
        --input) input=$2; shift 2 ;;
        --preset) preset=$2; shift 2 ;;
        --frames) frames=$2; shift 2 ;;
        --out) out=$2; shift 2 ;;
        --chunk-size) chunk=$2; shift 2 ;;
        --size) size=$2; shift 2 ;;
        --state) state=$2; shift 2 ;;
        --view) view=$2; shift 2 ;;
        --kanagawa) kanagawa=$2; shift 2 ;;
        --wait) wait=--wait; shift ;;
        --) shift; break ;;
        *) die "unknown argument $1 (see the usage at the top of this script)" ;;
    esac
done
[ -n "$input" ] && [ -n "$preset" ] && [ -n "$frames" ] && [ -n "$out" ] \
    || die "--input, --preset, --frames and --out are needed"
[[ "$frames" =~ ^(-?[0-9]+)(\.\.|-)(-?[0-9]+)$ ]] || die "--frames $frames: expected A..B"
first=${BASH_REMATCH[1]} last=${BASH_REMATCH[3]}
[ "$first" -le "$last" ] || die "--frames $frames: the first frame is after the last"
[[ "$chunk" =~ ^[1-9][0-9]*$ ]] || die "--chunk-size $chunk: expected a positive whole number"
command -v sbatch >/dev/null || die "sbatch not found: is Slurm installed (apt-get install slurm-wlm)?"

mkdir -p "$out/slurm-logs"
out=$(cd "$out" && pwd)
state=${state:-$out/kanagawa.state}
tasks=$(( (last - first) / chunk + 1 ))
for ((k = 0; k < tasks; k++)); do
    a=$((first + k * chunk)); b=$((a + chunk - 1)); [ "$b" -gt "$last" ] && b=$last
    echo "render-$a..$b"
done

state_job=$(sbatch --parsable --job-name=kanagawa-state --cpus-per-task=1 \
    --output="$out/slurm-logs/state-%j.log" \
    --wrap "$(printf '%q ' "$kanagawa" state "$input" --preset "$preset" --out "$state" --overwrite "$@")")
echo "state job $state_job"
render_job=$(sbatch --parsable $wait --dependency="afterok:$state_job" --kill-on-invalid-dep=yes \
    --array="0-$((tasks - 1))" --output="$out/slurm-logs/render-%A_%a.log" \
    "$HERE/render_chunk.sh" "$kanagawa" "$input" "$preset" "$first" "$last" "$chunk" \
    "$state" "$out" "$size" "$view" "$@") || status=$?
render_job=${render_job%%;*}
echo "render job $render_job"
[ -n "$wait" ] || exit 0
# sbatch --wait gives the tasks' highest exit status, but 0 for tasks that
# never ran (the state job failed): every job must have completed.
failed=0
for job in "$state_job" "$render_job"; do
    while read -r line; do
        id=$(grep -o 'JobId=[0-9]*' <<<"$line" | head -n 1)
        st=$(grep -o 'JobState=[A-Z_]*' <<<"$line")
        task=$(grep -o 'ArrayTaskId=[0-9]*' <<<"$line" || true)
        if [ "$st" != "JobState=COMPLETED" ]; then
            echo "farm/slurm/render.sh: $id $task ${st#JobState=} (logs in $out/slurm-logs)" >&2
            failed=1
        fi
    done < <(scontrol -o show job "$job")
done
[ "$failed" = 0 ] || exit 1
exit "${status:-0}"
