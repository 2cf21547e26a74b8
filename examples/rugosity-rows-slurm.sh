#!/bin/sh
# The rugosity of a map set as a Slurm array, one task a row of tiles
# (oct-rugosity --tile-row; auvsurvey-formats(5), "Map sets"):
#
#   AREA=0,0,1000,1000 sbatch --array=0-39 --export=ALL,SET=site/,OUT=products \
#       examples/rugosity-rows-slurm.sh
#   for j in $(seq 0 39); do cat products/rows/row-$j.csv; done > products/rugosity.csv
#   gdalbuildvrt products/tiles/mosaic.vrt products/tiles/tile_*.tif
#
# (sbatch's --export splits at commas, so the area goes in the environment,
# and ALL passes it and PATH on to the tasks.)
#
# Rows of the set's grid: j from floor((YMIN - y0) / edge) to
# floor((YMAX - y0) / edge), y0 the frame origin, edge the tile edge; a row
# past the grid writes an empty CSV. The same command runs under GNU
# parallel (seq 0 39 | parallel ...) and gives the same bytes.
#SBATCH --job-name=rugosity-rows
#SBATCH --cpus-per-task=1
set -e
: "${SET:?the map set}" "${AREA:?XMIN,YMIN,XMAX,YMAX}" "${OUT:?the output folder}"
row=${SLURM_ARRAY_TASK_ID:?run as a Slurm array task}
mkdir -p "$OUT/rows" "$OUT/tiles"
exec oct-rugosity -q "$SET" -w "${WINDOW:-1}" --area "$AREA" --tile-row "$row" \
    -o "$OUT/rows/row-$row.csv" -o "$OUT/tiles/"
