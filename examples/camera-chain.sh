#!/bin/sh
# The camera pass end to end on a synthetic reef: render rectified stereo
# pairs with the paper's camera (1024 x 768, 60 degrees, 0.12 m baseline) at
# 3 m along a short line, match them with SGBM, insert them into a map, and
# measure how close the clouds are to the true mesh; then the same views in
# cam-sim's fast mode (ray-cast depth + the stereo error model).
#
#   sh examples/camera-chain.sh [output-directory] [bin-directory]
#
# Writes into the output directory (default: a new scratch folder, printed):
#   reef.{ply,tif,png}         the terrain
#   views/                     left/right PNGs, calibration.yml, poses.csv
#   clouds/                    one matched cloud per pair (every pixel)
#   clouds-2cm/                the same downsampled to the 2 cm map grid
#   fast/                      fast-mode clouds, 2 cm grid
#   disparity-0000.png         disparity of the first pair (16-bit, px x 256)
#   disparity-0000-view.png    the same in false colour, to look at
#   map.ot                     the matched clouds in a 2 cm map
#   scores.csv                 distance of each cloud to the mesh (mean, p95)
set -eu
here=$(cd "$(dirname "$0")" && pwd)
out=${1:-$(mktemp -d /tmp/camera-chain.XXXXXX)}
PATH=${2:-$here/../build/bin}:$PATH
mkdir -p "$out"
cd "$out"

terrain-make -q -k uneven --size 12,12 --seed 11 -o reef
# Three waypoints 0.6 m apart heading east over the middle of the reef.
printf 'x_m,y_m,z_m,yaw_rad,s_m\n5.4,6,0,0,0\n6,6,0,0,0.6\n6.6,6,0,0,1.2\n' > path.csv

cam-sim reef --path path.csv --altitude 3 --attenuation 0.1 --backscatter 0.05 -o views
stereo2cloud -c views/calibration.yml --pairs views/poses.csv -o clouds
stereo2cloud -q -c views/calibration.yml --pairs views/poses.csv --voxel 0.02 -o clouds-2cm
# The first pair again, for its disparity image.
pose=$(awk -F, 'NR == 2 { print $3 "," $4 "," $5 "," $6 "," $7 "," $8 }' views/poses.csv)
stereo2cloud -q -c views/calibration.yml views/left-0000.png views/right-0000.png --pose "$pose" \
    --disparity-out disparity-0000.png --disparity-view disparity-0000-view.png -o first.pcd
oct-insert -r 0.02 -o map.ot clouds-2cm/left-0000.pcd clouds-2cm/left-0001.pcd clouds-2cm/left-0002.pcd

cam-sim reef --path path.csv --altitude 3 --fast --voxel 0.02 -o fast

cam-sim reef --score clouds/*.pcd clouds-2cm/*.pcd fast/*.pcd > scores.csv
cat scores.csv
echo "outputs in $out" >&2
