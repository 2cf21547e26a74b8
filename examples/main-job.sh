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
# (tile by tile, only where the map changed) and logs a row. The score
# reconstructs the map's sub-voxel top surface (SCORE_TOP, default subvoxel;
# voxel: the occupied voxel centres, the paper's) by a height field (RECON,
# default heightfield, the tools' and the grid's; poisson: the paper's).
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
#   report.txt                    a short summary: the prior, the score before
#                                 and after the camera pass, the path
# (report.txt, not summary.txt: GDAL takes a summary.txt beside GeoTIFFs for
# an ALOS sidecar.)
set -eu
out=${1:-out/main-job}
method=${METHOD:-informed}
budget=${BUDGET:-150}
score_top=${SCORE_TOP:-subvoxel}
recon=${RECON:-heightfield}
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
    --recon "$recon" --score-top "$score_top" --log survey-log.csv -o survey.ot --path-out camera-path.csv --mesh-out reconstruction.ply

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
  # A short summary for people, 3 significant digits; metrics.csv and the log
  # keep every figure.
  printf 'main job: %s camera pass of %s m from (25, 2) over the 50 x 75 m uneven reef, after a sonar prior\n' \
      "$method" "$budget"
  sed -n 's/^sonar2oct: sub-voxel top surface vs terrain over \([0-9]*\) of \([0-9]*\) columns: mean |dz| \([^ ]*\) m, 95% \([^ ]*\) m.*/prior map: its sub-voxel top within \3 m of the terrain on average (95 %: \4 m), over \1 of \2 columns/p' sonar.log
  awk -F, -v recon="$recon" -v top="$score_top" '
      function g(v) { return v == "" ? "-" : sprintf("%.3g", v) }
      NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
      NR == 2 { printf "before the camera pass: mesh error %s m, 1 m rugosity MSE %s (site)\n", g($c["to_truth_mean_m"]), g($c["rugosity_site_mse_1m"]) }
      { n = split($0, last, ",") }
      END {
          printf "after %s m: mesh error %s m, 1 m rugosity MSE %s (site); %s m2 camera-observed by %s frames\n",
              last[c["path_m"]], g(last[c["to_truth_mean_m"]]), g(last[c["rugosity_site_mse_1m"]]),
              sprintf("%.0f", last[c["observed_area_m2"]]), last[c["frames"]]
          printf "path: %s m2 of new ground a metre, %s %% of it in transit\n", g(last[c["new_ground_m2_per_m"]]),
              sprintf("%.0f", 100 * last[c["transit_share"]])
          printf "scored by %s of the map'"'"'s %s top (RECON, SCORE_TOP); every figure: metrics.csv, survey-log.csv\n", recon, top
      }' survey-log.csv
} > report.txt
cat report.txt
say "outputs in $(pwd)"
