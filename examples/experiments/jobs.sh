#!/bin/sh
# The experiment grid as a job list: one line "KIND SCENARIO METHOD START" a
# run, every run independent of the others. GNU parallel, a Slurm array and
# Makefile.data all read this list, so they run the same grid.
#   sh examples/experiments/jobs.sh
set -eu
. "$(dirname "$0")/params.sh"
for kind in $KINDS; do
    for scenario in $SCENARIOS; do
        for method in $METHODS; do
            i=0
            while [ "$i" -lt "$STARTS" ]; do
                echo "$kind $scenario $method $i"
                i=$((i + 1))
            done
        done
    done
done
