#!/bin/sh
# Real multibeam to a GIS-ready plan, end to end, in the data's own CRS:
# NOAA Ship Okeanos Explorer's EX1604 GSF file (8 Kongsberg pings x 432
# beams, 3850-4310 m deep, about 8.71 N 167.48 E; ../shared/data, MIT, via
# UKHO gsfpy) becomes a prior map, its fast rugosity a GeoTIFF, and one
# replanning step of the proposed planner a path, as a CSV table and as
# GeoJSON, in WGS 84 / UTM zone 58N (EPSG:32658, the first ping's zone), with
# a picture of both in the CRS's axes.
#
#   sh examples/ex1604-gis.sh [FILE.gsf] [OUTPUT-DIRECTORY]
#
# Writes prior.ot, rugosity.tif, path.csv, path.geojson and ex1604-plan.png
# (the picture needs gnuplot; without it the rest is still written). About
# 5 s; QGIS opens rugosity.tif and path.geojson in place.
#
# Scales follow the data: at 4 km the swath is 6 km wide and its beams tens
# of metres apart, so the map has 25 m voxels (--max-range 0: every ray is
# kilometres long), the rugosity window is 75 m (3 columns) and the planner
# plans on 25 m cells for a vehicle 50 m above the seafloor turning on 50 m.
# The area is cropped to 2 x 1.5 km along the ships' track, where the beams
# are densest. A sonar prior has no camera observation yet, so the proposed
# planner's first step is its seeded leg: from the start, straight ahead to
# the area's edge; a survey (survey(1)) then replans from what the camera saw.
set -eu  # the auvsurvey tools must be on PATH
here=$(dirname "$0")
gsf=${1:-$here/../../shared/data/multibeam-ex1604/0029_20160323_185603_EX1604_MB.gsf.mb121}
out=${2:-.}
area=771500,963000,773500,964500
start=771700,964300,-34  # on the track, heading along the swath's ridge (degrees from +x)

sonar2oct -q -r 25 --max-range 0 -o "$out/prior.ot" "$gsf"
oct-rugosity -q "$out/prior.ot" -w 75 --area $area -o "$out/rugosity.tif"
plan-path -q "$out/prior.ot" --method proposed --area $area --start $start --cell 25 --altitude 50 \
    --turn-radius 50 --step 25 --update-period 2000 -w 75 --surface-radius 25 --max-range 200 \
    -o "$out/path.csv" --path-geojson "$out/path.geojson"

if ! command -v gnuplot > /dev/null; then
    echo "ex1604-gis: no gnuplot: ex1604-plan.png not drawn" >&2
    exit 0
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM
# The rugosity band (4: auvsurvey-formats(5), Grid tables) as x y value rows,
# no data as nan, which gnuplot leaves undrawn.
gdal_translate -q -of XYZ -b 4 "$out/rugosity.tif" "$tmp/rugosity.xyz"
tail -n +2 "$out/path.csv" | tr ',' ' ' > "$tmp/path.dat"
crs=$(gdalsrsinfo -o epsg "$out/rugosity.tif" | grep EPSG | head -n 1)
name=$(gdalinfo -json "$out/rugosity.tif" | sed -n 's/.*PROJCRS\[\\"\([^\\]*\)\\".*/\1/p' | head -n 1)
gnuplot <<GP
set terminal pngcairo size 1000,800 noenhanced
set output '$out/ex1604-plan.png'
set title "EX1604 multibeam (8 pings, 3850-4310 m deep): fast rugosity of the prior map (25 m cells, 75 m window)\nand plan-path --method proposed, first replanning step (nothing camera-observed yet: the seeded leg)"
set xlabel 'easting (m), $crs $name'
set ylabel 'northing (m), $crs $name'
set cblabel 'fast rugosity (surface area / plan area, dimensionless)'
set format x '%.0f'
set format y '%.0f'
set size ratio -1
set xrange [${area%%,*}:$(echo $area | cut -d, -f3)]
set yrange [$(echo $area | cut -d, -f2):${area##*,}]
set palette defined (0 '#440154', 0.25 '#3b528b', 0.5 '#21918c', 0.75 '#5ec962', 1 '#fde725')
set key box opaque top right
plot '$tmp/rugosity.xyz' using 1:2:3 with image notitle, \
     '$tmp/path.dat' using 1:2 with lines lw 3 lc rgb 'red' title 'proposed path (path.csv, path.geojson)', \
     '$tmp/path.dat' every ::0::0 using 1:2 with points pt 7 ps 2 lc rgb 'black' title 'start'
GP
