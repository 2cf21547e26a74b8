#!/bin/sh
# The main job: a complete two-pass adaptive survey, in simulation, of the
# built-in default terrain (terrain-make's 50 x 75 m uneven reef, like the
# paper's model A), with every product a user looks at.
#
#   sh examples/main-job.sh [output-directory]      (the tools on PATH)
#
# Pass 1, high altitude: a Zamboni pattern for a vehicle turning on a 5 m
# radius, lanes from the multibeam swath at 10 m, simulated multibeam into a
# prior map (0.1 m voxels). Pass 2, low altitude: survey(1) flies the camera
# pass from the south edge of the site, replanning every 10 m from the map as
# it stands (METHOD, default informed: it plans the whole camera pass over
# the prior's rugosity, lanes over the roughest ground first, which the grid
# of examples/experiments finds best with a prior; proposed is the paper's
# planner, toward the rough, camera-observed frontier by an A* path that
# trades length for information gain), a downward stereo frame every metre at 3 m,
# simulated with cam-sim's fast mode (ray-cast depth and the stereo error
# model) and inserted into the same map with the camera's sensor model; every
# 50 m it scores the map against the terrain's true mesh as mesh-eval does
# (tile by tile, only where the map changed) and logs a row.
#
# Writes into the output directory:
#   terrain.{ply,tif,png}         ground truth: mesh, DEM, texture
#   zamboni.csv, camera-path.csv  the two passes' paths (camera: as flown)
#   prior.ot                      the map after the sonar pass
#   prior-rugosity.png            its fast rugosity (2 m windows, 0.5 m grid, sub-voxel top)
#   survey.ot                     the map after both passes
#   survey-log.csv                survey's log: mesh error, rugosity error and
#                                 camera-observed area against path length
#   survey-rugosity.tif, .png     fast rugosity of the final map (all layers; picture)
#   paths.png                     both paths over the prior's fast rugosity: where
#                                 the camera pass went, and what the prior showed there
#   states.png                    both paths over the final map's column states:
#                                 observed, uncertain, unknown; the frontiers are
#                                 the edges of the observed region
#   reconstruction.ply            the surface the last score rebuilt from the map
#   metrics.csv                   the last score: mesh-eval's columns for the whole site
#   report.txt                     the figures above, one line each
# (report.txt, not summary.txt: GDAL takes a summary.txt beside GeoTIFFs for
# an ALOS sidecar.)
set -eu
out=${1:-out/main-job}
method=${METHOD:-informed}
budget=${BUDGET:-150}
mkdir -p "$out"
cd "$out"
say() { printf '%s\n' "main-job: $*" >&2; }

say "terrain: 50 x 75 m uneven reef (DEM 2 cm, mesh 5 cm, seed 1)"
terrain-make -q -k uneven --seed 1 -o terrain

say "pass 1: Zamboni at 10 m, simulated multibeam into prior.ot"
plan-path -q --pattern zamboni --area 0,0,50,75 --altitude 10 -R 5 -o zamboni.csv
sonar2oct -t terrain -r 0.1 --ping-rate 10 --compare -o prior.ot zamboni.csv 2> sonar.log
cat sonar.log >&2
oct-rugosity -q prior.ot -r 0.5 -w 2 --top subvoxel --area 0,0,50,75 -o prior-rugosity.png

say "pass 2: survey --method $method, $budget m of camera pass from (25, 2)"
survey -q terrain --method "$method" --prior-map prior.ot --start 25,2 --budget "$budget" --score-every 50 --stride 16 \
    --log survey-log.csv -o survey.ot --path-out camera-path.csv --mesh-out reconstruction.ply

say "products"
oct-rugosity -q survey.ot -r 0.5 -w 2 --top subvoxel --area 0,0,50,75 -o survey-rugosity.tif -o survey-rugosity.png
oct-rugosity -q prior.ot -r 0.5 -w 2 --top subvoxel --area 0,0,50,75 --layer rugosity --path zamboni.csv --path camera-path.csv \
    -o paths.png
oct-rugosity -q survey.ot -r 0.25 --area 0,0,50,75 --layer state --path zamboni.csv --path camera-path.csv \
    -o states.png
# The last log row is the final score: mesh-eval's columns, as mesh-eval writes them.
awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "recon_method") first = i
                   for (i = first; i <= NF && $i != "planner"; i++) last = i }
         { row = $first; for (i = first + 1; i <= last; i++) row = row "," $i
           if (NR == 1) { sub(/^recon_method/, "method", row); print row } else final = row }
         END { print final }' survey-log.csv > metrics.csv

{
  grep 'top surface vs terrain' sonar.log | sed 's/^sonar2oct: /prior map: /'
  printf 'camera pass: %s, %s m budget, from (25, 2)\n' "$method" "$budget"
  # Six significant digits for people; metrics.csv and the log keep them all.
  six_digits='function g(v) { return v ~ /^-?[0-9]+$/ || v !~ /^[-+0-9.eE]+$/ ? v : sprintf("%.6g", v) }'
  awk -F, "$six_digits"'
      NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
      NR == 2 { printf "before the camera pass: to_truth_mean_m %s, rugosity_mse_1m %s\n", g($c["to_truth_mean_m"]), g($c["rugosity_mse_1m"]) }
      { last = $0 }
      END { split(last, f, ","); printf "after %s m: to_truth_mean_m %s, rugosity_mse_1m %s, camera-observed %s m2, %s frames\n",
            g(f[c["path_m"]]), g(f[c["to_truth_mean_m"]]), g(f[c["rugosity_mse_1m"]]), g(f[c["observed_area_m2"]]), f[c["frames"]] }' survey-log.csv
  awk -F, "$six_digits"'
      NR == 1 { for (i = 1; i <= NF; i++) h[i] = $i; next } { for (i = 1; i <= NF; i++) print h[i] ": " g($i) }' metrics.csv
} > report.txt
cat report.txt
say "outputs in $(pwd)"
