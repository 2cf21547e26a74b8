#!/bin/sh
# The 2D products of a camera-built map of uneven synthetic seafloor: a
# lawnmower of downward views at 3 m over a reef patch on sand, rendered in
# cam-sim's fast mode, inserted into a 5 cm map; then the fast rugosity
# (1 m windows on a 0.25 m grid) as a PNG, every layer as GeoTIFF and CSV, and
# the terrain's true (Friedman) rugosity in the same windows to compare with.
#
#   sh examples/rugosity-uneven.sh [output-directory] [bin-directory]
#
# Writes into the output directory (default: a new scratch folder, printed):
#   reef.{ply,tif,png}     the terrain (terrain-make --kind uneven)
#   path.csv               the views: lanes 2 m apart, a view every 2 m
#   clouds/view-NNNN.pcd   one fast-mode cloud a view
#   map.ot                 the map, 5 cm voxels
#   rugosity.png           fast rugosity, the quick look
#   state.png              unknown / uncertain / observed columns
#   products.tif, .csv     every layer (auvsurvey-formats(5), Grid tables)
#   true-rugosity.tif      terrain-make's DEM rugosity in 1 m windows
#   gain.png               information gain of a view over each metre (stride 8)
set -eu
here=$(cd "$(dirname "$0")" && pwd)
out=${1:-$(mktemp -d /tmp/rugosity-uneven.XXXXXX)}
bin=$(cd "${2:-$here/../build/bin}" && pwd)
PATH=$bin:$PATH
mkdir -p "$out"
cd "$out"

terrain-make -q -k uneven --size 24,24 --seed 4 -r 0.05 --truth-window 1 --rugosity true-rugosity.tif -o reef
# Lanes along x, 2 m apart, a view every 2 m (the footprint at 3 m is 3.5 x 2.6 m).
awk 'BEGIN { print "x_m,y_m,z_m,yaw_rad,s_m"; s = 0
    for (y = 2; y <= 22; y += 2) for (x = 2; x <= 22; x += 2) { print x "," y ",0,0," s; s += 2 } }' > path.csv
cam-sim -q reef --path path.csv --altitude 3 --fast --pixel-step 4 --voxel 0.05 -o clouds
oct-insert -q -r 0.05 -o map.ot clouds/view-*.pcd

oct-rugosity map.ot -r 0.25 -w 1 --area 0,0,24,24 -o rugosity.png
oct-rugosity -q map.ot -r 0.25 -w 1 --area 0,0,24,24 --layer state -o state.png
oct-rugosity -q map.ot -r 0.25 -w 1 --area 0,0,24,24 -o products.tif
oct-rugosity -q map.ot -r 0.25 -w 1 --area 0,0,24,24 -o products.csv
oct-infogain -q --stride 8 -s 1 map.ot -o gain.png
echo "$out"
