#!/bin/sh
# The whole grid with GNU parallel (Debian "parallel"), then the figures and
# the summary table:
#   sh examples/experiments/parallel.sh DIR [JOBS]
# JOBS defaults to the number of cores. Over several machines that share DIR
# (NFS) and have the tools on PATH, add parallel's own options through
# PARALLEL, e.g. PARALLEL="-S 4/node1,4/node2 --wd $PWD".
# Runs already finished (DIR/runs/*/log.csv) are not run again.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
. "$here/params.sh"
dir=$1 jobs=${2:-0}
[ "$jobs" = 0 ] && jobs=$(nproc)
# Each run's threads: the cores over the jobs (run-one.sh passes -j).
THREADS=${THREADS:-$(($(nproc) / jobs > 0 ? $(nproc) / jobs : 1))}
export THREADS
for kind in $KINDS; do sh "$here/prepare.sh" "$dir" "$kind"; done
sh "$here/jobs.sh" | parallel --colsep ' ' -j "$jobs" --halt now,fail=1 \
    "test -f $dir/runs/{1}-{2}-{3}-{4}/log.csv || sh $here/run-one.sh $dir {1} {2} {3} {4}"
sh "$here/report.sh" "$dir"
