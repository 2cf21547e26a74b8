#!/bin/sh
# The grid as a Slurm job array (sbatch --array), then the report:
#   sh examples/experiments/slurm-submit.sh DIR
# DIR must be on a filesystem every node sees, with the tools on PATH there.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
. "$here/params.sh"
dir=$(mkdir -p "$1" && cd "$1" && pwd)
for kind in $KINDS; do sh "$here/prepare.sh" "$dir" "$kind"; done
sh "$here/jobs.sh" > "$dir/jobs.txt"
n=$(wc -l < "$dir/jobs.txt")
array=$(AUVSURVEY_EXPERIMENTS=$here sbatch --parsable --export=ALL --array="1-$n" \
    --output="$dir/slurm-%A_%a.log" "$here/slurm.sbatch" "$dir")
sbatch --parsable --export=ALL --dependency="afterok:$array" --output="$dir/slurm-report.log" \
    --wrap "sh $here/report.sh $dir"
echo "slurm-submit: $n runs in array job $array" >&2
