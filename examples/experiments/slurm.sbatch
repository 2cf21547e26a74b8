#!/bin/sh
# One grid run per Slurm array task: task i runs line i of DIR/jobs.txt.
# Submit the whole grid with slurm-submit.sh, which prepares the inputs,
# writes the job list and queues the report after the array.
#SBATCH --job-name=auvsurvey-run
#SBATCH --cpus-per-task=1
#SBATCH --mem=4G
#SBATCH --time=00:30:00
set -eu
dir=$1
here=${AUVSURVEY_EXPERIMENTS:-$(dirname "$0")}
line=$(sed -n "${SLURM_ARRAY_TASK_ID}p" "$dir/jobs.txt")
[ -n "$line" ] || { echo "slurm.sbatch: no job $SLURM_ARRAY_TASK_ID in $dir/jobs.txt" >&2; exit 2; }
# shellcheck disable=SC2086
set -- $line
# The task's CPUs are the run's threads (run-one.sh passes -j).
export THREADS=${SLURM_CPUS_PER_TASK:-1}
test -f "$dir/runs/$1-$2-$3-$4/log.csv" || sh "$here/run-one.sh" "$dir" "$@"
