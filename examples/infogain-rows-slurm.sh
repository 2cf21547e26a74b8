#!/bin/sh
# The gain map of a map set as a Slurm array, one task a row of tiles
# (oct-infogain --tile-row; auvsurvey-formats(5), "Map sets"):
#
#   AREA=0,0,1000,1000 sbatch --array=0-39 --export=ALL,SET=site/,OUT=products \
#       examples/infogain-rows-slurm.sh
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
# for every task. A task whose row holds a cell with no surface within
# --surface-radius also reads every tile's column tops once: the highest
# surface of the whole grid holds that cell's camera.
#SBATCH --job-name=infogain-rows
#SBATCH --cpus-per-task=1
set -e
: "${SET:?the map set}" "${AREA:?XMIN,YMIN,XMAX,YMAX}" "${OUT:?the output folder}"
task=${SLURM_ARRAY_TASK_ID:?run as a Slurm array task}
row=$((${ROW0:-0} + task))
mkdir -p "$OUT/rows" "$OUT/tiles"
# VIEWS is split into words on purpose.
# shellcheck disable=SC2086
exec oct-infogain -q ${VIEWS:--s 10 --stride 16 --max-range 8} "$SET" --area "$AREA" \
    --tile-row "$row" -o "$OUT/rows/row-$row.csv" -o "$OUT/tiles/"
