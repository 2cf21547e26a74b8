#!/bin/sh
# The rugosity of a map set as a Slurm array, one task a row of tiles
# (oct-rugosity --tile-row; auvsurvey-formats(5), "Map sets"):
#
#   sbatch --array=0-39 --export=SET=site/,AREA=0,0,1000,1000,OUT=products \
#       examples/rugosity-rows-slurm.sh
#   cat products/rows/row-*.csv (in row order) > products/rugosity.csv
#   gdalbuildvrt products/tiles/mosaic.vrt products/tiles/tile_*.tif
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
