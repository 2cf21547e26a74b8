#!/bin/sh
# The experiment grid as a job list: one line "KIND SCENARIO METHOD START" a
# run, every run independent of the others. GNU parallel, a Slurm array and
# Makefile.data all read this list, so they run the same grid.
#   sh examples/experiments/jobs.sh
set -eu
. "$(dirname "$0")/params.sh"
# Starts before methods: a grid stopped part way holds every method for the
# starts it reached, which compares; the other way round it would lack whole
# methods.
for kind in $KINDS; do
    for scenario in $SCENARIOS; do
        i=0
        while [ "$i" -lt "$STARTS" ]; do
            for method in $METHODS; do
                echo "$kind $scenario $method $i"
            done
            i=$((i + 1))
        done
    done
done
