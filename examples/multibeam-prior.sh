#!/bin/sh
# The sonar pass of a simulated survey, as in Li and Johnson-Roberson: a
# 50 m x 75 m synthetic reef, a Zamboni pattern for a vehicle turning on a
# 5 m radius with lanes from the sonar swath at 10 m altitude, and the prior
# map, with the agreement of its top surface with the terrain and a height
# image of each.
#
#   sh examples/multibeam-prior.sh [output-directory] [resolution] [ping-rate]
#
# The auvsurvey tools must be on PATH; gdal_translate (gdal-bin) makes the
# PNG height images. Pings every 0.5 m (2 Hz at 1 m/s) resolve the seafloor
# at about 0.5 m; with a finer map, raise the ping rate so that every row of
# columns is hit (10 Hz for 0.1 m).
set -eu
out=${1:-.}
resolution=${2:-0.5}
rate=${3:-2}
mkdir -p "$out"
terrain-make -k uneven --size 50,75 -r 0.05 --mesh-resolution 0.1 --texture-resolution 0.05 --seed 3 \
    -o "$out/reef"
plan-path --pattern zamboni --area 0,0,50,75 -R 5 -o "$out/zamboni.csv"
sonar2oct -t "$out/reef" -r "$resolution" --ping-rate "$rate" --compare --compare-grid "$out/compare.tif" \
    -o "$out/prior.ot" "$out/zamboni.csv"
if command -v gdal_translate >/dev/null; then
  # Band 1: the map's top occupied voxel; band 2: the terrain; same grey scale.
  gdal_translate -q -b 1 -scale -0.6 1.0 1 255 -ot Byte -of PNG "$out/compare.tif" "$out/map-top-height.png"
  gdal_translate -q -b 2 -scale -0.6 1.0 1 255 -ot Byte -of PNG "$out/compare.tif" "$out/terrain-height.png"
fi
