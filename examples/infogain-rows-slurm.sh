#!/bin/sh
# The gain map of a map set as a Slurm array, one task a row of tiles
# (oct-infogain --tile-row; auvsurvey-formats(5), "Map sets"):
#
#   VIEWS="-s 10 --stride 16 --max-range 8" AREA=0,0,1000,1000
#   HOLD_Z=$(oct-infogain --print-hold-z $VIEWS site/ --area "$AREA")
#   export VIEWS AREA HOLD_Z
#   sbatch --array=0-39 --export=ALL,SET=site/,OUT=products examples/infogain-rows-slurm.sh
#   for j in $(seq 0 39); do cat products/rows/row-$j.csv; done > products/gain.csv
#   gdalbuildvrt products/tiles/mosaic.vrt products/tiles/tile_*.tif
#
# (sbatch's --export splits at commas, so the area goes in the environment,
# and ALL passes it and PATH on to the tasks.)
#
# Rows as for examples/rugosity-rows-slurm.sh; task t computes row ROW0 + t
# (ROW0 default 0), since a Slurm array's task ids are not negative and a
# grid south of the frame origin has rows that are. VIEWS holds the view options
# (default: -s 10 --stride 16 --max-range 8, the scale benchmark's), the same
# for every task, and for the --print-hold-z run before the array. HOLD_Z
# is the z that holds the cameras of cells with no surface within
# --surface-radius, the highest surface of the whole grid: printed once,
# before the array, it is handed to every task (--hold-z), so that no task
# reads more than its row's tiles and their margins. Without it, a task whose
# row holds such a cell finds it itself, reading every tile's column tops
# (on a 1 km2 set, every such task reads the whole set). The outputs are the
# same bytes either way.
#SBATCH --job-name=infogain-rows
#SBATCH --cpus-per-task=1
set -e
: "${SET:?the map set}" "${AREA:?XMIN,YMIN,XMAX,YMAX}" "${OUT:?the output folder}"
task=${SLURM_ARRAY_TASK_ID:?run as a Slurm array task}
row=$((${ROW0:-0} + task))
mkdir -p "$OUT/rows" "$OUT/tiles"
# VIEWS is split into words on purpose.
# shellcheck disable=SC2086
exec oct-infogain -q ${VIEWS:--s 10 --stride 16 --max-range 8} ${HOLD_Z:+--hold-z="$HOLD_Z"} "$SET" \
    --area "$AREA" --tile-row "$row" -o "$OUT/rows/row-$row.csv" -o "$OUT/tiles/"
