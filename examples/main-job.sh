#!/bin/sh
# The main job: a complete two-pass survey, in simulation, of the built-in
# default terrain (terrain-make's 50 x 75 m uneven reef, like the paper's
# model A), with every product a user looks at.
#
#   sh examples/main-job.sh [output-directory]      (the tools on PATH)
#
# Pass 1, high altitude: a Zamboni pattern for a vehicle turning on a 5 m
# radius, lanes from the multibeam swath at 10 m, simulated multibeam into a
# prior map (0.1 m voxels). Its rugosity map points the camera pass at the
# roughest place. Pass 2, low altitude: a lawnmower of downward stereo views
# at 3 m over a 20 x 20 m block around the roughest 5 m cell of the prior,
# simulated with cam-sim's fast mode (ray-cast depth and the stereo error
# model), inserted into the same map with the camera's sensor model. The
# survey is then scored against the terrain's true mesh with mesh-eval.
# (The adaptive planners of the paper come with plan-path's planning methods;
# this job uses the static patterns.)
#
# Writes into the output directory:
#   terrain.{ply,tif,png}         ground truth: mesh, DEM, texture
#   zamboni.csv, lawnmower.csv    the two passes' paths
#   prior.ot                      the map after the sonar pass
#   prior-rugosity.png            its fast rugosity (2 m windows, 0.5 m grid)
#   survey.ot                     the map after both passes
#   survey-rugosity.png, .tif     fast rugosity of the final map (PNG, GeoTIFF)
#   survey-state.png              unknown / uncertain / observed columns
#   paths.png                     both paths over the final map's top surface
#   reconstruction.ply            the surface mesh-eval rebuilt from the map
#   metrics.csv, metrics.json     mesh error and rugosity error of the survey
#   summary.txt                   the figures above, one line each
set -eu
out=${1:-out/main-job}
mkdir -p "$out"
cd "$out"
say() { printf '%s\n' "main-job: $*" >&2; }

say "terrain: 50 x 75 m uneven reef (DEM 2 cm, mesh 5 cm, seed 1)"
terrain-make -q -k uneven --seed 1 -o terrain

say "pass 1: Zamboni at 10 m, simulated multibeam into prior.ot"
plan-path -q --pattern zamboni --area 0,0,50,75 --altitude 10 -R 5 -o zamboni.csv
sonar2oct -t terrain -r 0.1 --ping-rate 10 --compare -o prior.ot zamboni.csv 2> sonar.log
cat sonar.log >&2
oct-rugosity -q prior.ot -r 0.5 -w 2 --area 0,0,50,75 -o prior-rugosity.png

# The roughest 5 m cell of the prior; the camera block is centred on it, kept inside the site.
oct-rugosity -q prior.ot -r 5 -w 5 --area 0,0,50,75 -o prior-5m.csv
block=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
    $col["rugosity"] != "" && $col["rugosity"] > best { best = $col["rugosity"]; x = $col["x_m"]; y = $col["y_m"] }
    END { x0 = x - 10; y0 = y - 10
          if (x0 < 0) x0 = 0; if (y0 < 0) y0 = 0; if (x0 > 30) x0 = 30; if (y0 > 55) y0 = 55
          printf "%g,%g,%g,%g", x0, y0, x0 + 20, y0 + 20 }' prior-5m.csv)
say "pass 2: lawnmower at 3 m over the block $block (roughest in the prior)"
plan-path -q --pattern lawnmower --area "$block" --altitude 3 --overlap 0.2 -R 1.5 --step 2 --z 3 -o lawnmower.csv
cam-sim -q terrain --path lawnmower.csv --altitude 3 --fast --pixel-step 4 --voxel 0.05 --seed 1 -o views
oct-insert -m prior.ot -o survey.ot views/*.pcd

say "products"
oct-rugosity -q survey.ot -r 0.5 -w 2 --area 0,0,50,75 -o survey-rugosity.png
oct-rugosity -q survey.ot -r 0.5 -w 2 --area 0,0,50,75 -o survey-rugosity.tif
oct-rugosity -q survey.ot -r 0.5 -w 2 --area 0,0,50,75 --layer state -o survey-state.png
oct-rugosity -q survey.ot -r 0.25 --area 0,0,50,75 --layer top_z_m --path zamboni.csv --path lawnmower.csv \
    -o paths.png

say "evaluation: the camera block of the map against the true mesh"
mesh-eval survey.ot terrain.ply --area "$block" -o reconstruction.ply --metrics-out metrics.csv
mesh-eval -q survey.ot terrain.ply --area "$block" --json --metrics-out metrics.json

{
  grep 'top surface vs terrain' sonar.log | sed 's/^sonar2oct: /prior map: /'
  printf 'camera block: %s\n' "$block"
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) h[i] = $i; next } { for (i = 1; i <= NF; i++) print h[i] ": " $i }' metrics.csv
} > summary.txt
cat summary.txt
say "outputs in $(pwd)"
