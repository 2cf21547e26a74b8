#!/bin/sh
# Insertion into a map set as a Slurm array, one task a row of tiles
# (sonar2oct or oct-insert --tile-row; auvsurvey-formats(5), "Map sets"):
#
#   sbatch --array=0-41 --export=ALL,ROW0=-1 examples/insert-rows-slurm.sh \
#       sonar2oct -t site -r 0.1 --frame-origin 0,0,0 -o prior/ path.csv
#
# Task k runs the command given with --tile-row ROW0 + k (ROW0 0 unless
# given): on a 1000 m site from (0, 0) in 25.6 m tiles, rows -1 to 40 (a
# swath reaches past the site's edge). Every task writes the same index
# and only its row's tiles, so the tasks together write the sequential
# run's set, byte for byte; a row that nothing reaches writes the index
# alone. Rows of the grid: j from floor((YMIN - y0) / edge) to
# floor((YMAX - y0) / edge), y0 the frame origin (--frame-origin gives it
# beforehand), edge the tile edge. The same command runs under GNU parallel
# (seq -1 40 | parallel sonar2oct ... --tile-row {}) and gives the same bytes.
#SBATCH --job-name=insert-rows
#SBATCH --cpus-per-task=1
set -e
if [ $# -eq 0 ]; then
    echo "usage: insert-rows-slurm.sh sonar2oct|oct-insert ARGUMENTS... -o DIR/" >&2
    exit 2
fi
task=${SLURM_ARRAY_TASK_ID:?run as a Slurm array task}
exec "$@" --tile-row "$((${ROW0:-0} + task))"
