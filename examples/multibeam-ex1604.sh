#!/bin/sh
# Real multibeam soundings into an occupancy map: NOAA Ship Okeanos Explorer,
# cruise EX1604, 8 Kongsberg pings x 432 beams at about 8.71 N 167.48 E and
# 3850-4310 m deep (../shared/data/multibeam-ex1604, MIT, via UKHO gsfpy).
#
#   sh examples/multibeam-ex1604.sh [decoded-beams.txt] [output-directory]
#
# sonar2oct reads the GSF file itself, and more exactly (each beam along
# the geodesic from the ship, then projected, so the grid's 0.37 degree
# convergence here is kept):
#
#   sonar2oct -r 10 --max-range 0 -o ex1604.ot \
#       ../shared/data/multibeam-ex1604/0029_20160323_185603_EX1604_MB.gsf.mb121
#
# This script shows the road for beams decoded to a text table instead,
# which turns the offsets by the heading in the UTM grid: up to 25 m off at
# the swath's edges, 4 km from the ship.
#
# The decoded table gives, per beam, the ship's latitude and longitude,
# heading (degrees clockwise from north), depth (positive down), and the
# beam's across-track (positive starboard) and along-track (positive forward)
# offsets in metres. The ship position is projected to UTM zone 58N
# (EPSG:32658) with gdaltransform; the sounding lies at the ship position
# plus the offsets turned by the heading; depths are negated (z up); the
# transducer is taken at the sea surface (z = 0). Flagged beams (flag not 0)
# are left out, as mblist does.
#
# At 4 km depth every ray is kilometres long, so the sonar's 200 m range limit
# is lifted (--max-range 0) and the map is coarse (10 m voxels). The northing
# (~964 km) is far beyond what an octree addresses around zero; sonar2oct
# places the map's frame origin near the data and keeps the UTM coordinates.
set -eu  # the auvsurvey tools must be on PATH
here=$(dirname "$0")
beams=${1:-$here/../../shared/data/multibeam-ex1604/EX1604_beams_decoded.txt}
out=${2:-.}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM

# ping time lat lon heading depth across along beam, good beams only
awk '!/^#/ && NF >= 15 && $15 == 0 { print $1, $2, $3, $4, $5, $10, $11, $12, $9 }' "$beams" > "$tmp/good"
awk '{ print $4, $3 }' "$tmp/good" | gdaltransform -s_srs EPSG:4326 -t_srs EPSG:32658 > "$tmp/ship"
paste -d ' ' "$tmp/good" "$tmp/ship" | awk '
  BEGIN { print "ping_id,time_s,sensor_x_m,sensor_y_m,sensor_z_m,x_m,y_m,z_m,beam"; d = atan2(0, -1) / 180 }
  {
    h = $5 * d; e = $10; n = $11
    x = e + $8 * sin(h) + $7 * cos(h)
    y = n + $8 * cos(h) - $7 * sin(h)
    printf "%d,%s,%.3f,%.3f,0,%.3f,%.3f,%.2f,%d\n", $1, $2, e, n, x, y, -$6, $9
  }' > "$out/ex1604-soundings.csv"

sonar2oct -r 10 --max-range 0 --crs EPSG:32658 -o "$out/ex1604.ot" "$out/ex1604-soundings.csv"
