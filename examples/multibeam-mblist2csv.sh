#!/bin/sh
# Converts MB-System mblist output to an auvsurvey soundings table (see
# auvsurvey-formats(5)), projecting longitude and latitude with gdaltransform
# (gdal-bin) into the projected CRS given, e.g. a UTM zone:
#
#   mblist -I survey.mb121 -MA -G, -ONM_X_Y,DXYz |
#       sh multibeam-mblist2csv.sh EPSG:32658 > soundings.csv
#
# The mblist fields are: ping number, unix time, sensor longitude, sensor
# latitude, sensor depth, beam longitude, beam latitude, beam depth. Depths
# are positive down and are negated here (z up). mblist leaves out flagged
# beams by default.
set -eu
crs=${1:?usage: multibeam-mblist2csv.sh EPSG:CODE < mblist-output > soundings.csv}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM
# Commas, tabs or spaces between fields.
tr ',\t' '  ' | awk 'NF >= 8' > "$tmp/beams"
if [ ! -s "$tmp/beams" ]; then
  echo "multibeam-mblist2csv.sh: no beam rows on the standard input" >&2
  exit 1
fi
awk '{ print $3, $4 }' "$tmp/beams" | gdaltransform -s_srs EPSG:4326 -t_srs "$crs" > "$tmp/sensor"
awk '{ print $6, $7 }' "$tmp/beams" | gdaltransform -s_srs EPSG:4326 -t_srs "$crs" > "$tmp/sounding"
paste -d ' ' "$tmp/beams" "$tmp/sensor" "$tmp/sounding" | awk '
  BEGIN { print "ping_id,time_s,sensor_x_m,sensor_y_m,sensor_z_m,x_m,y_m,z_m" }
  { printf "%d,%s,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f\n", $1, $2, $9, $10, -$5, $12, $13, -$8 }'
