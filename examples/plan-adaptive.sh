#!/bin/sh
# The first replanning steps of plan-path's adaptive planners on a synthetic
# reef, in simulation, with a sonar prior and without one: each step plans
# from the current map, the fast camera simulator flies it, its clouds go
# into the map, and the next step starts where this one ended. Every step
# is drawn over the rugosity map after it: the paths so far and, where
# oct-rugosity has --marks, the frontier cells, cluster goals and chosen goal
# the step planned from (plan-path --explain, before the step's own views),
# as the paper's figure 8 shows them.
#
#   sh examples/plan-adaptive.sh [output-directory] [bin-directory] [steps]
#
# Writes into the output directory (default: a new scratch folder, printed):
#   reef.{ply,tif,png}                the terrain (20 x 20 m, uneven)
#   prior.ot                          the sonar pass (Zamboni, 10 m altitude)
#   <method>-<prior|none>/step-N.csv  the path of step N (plan-path -o)
#   <method>-<prior|none>/explain-N.csv  its frontiers, goals and cost terms
#   <method>-<prior|none>/step-N.png  the rugosity map after step N, with the paths
#   <method>-<prior|none>/map.ot      the map after the last step
#   summary.txt                       plan-path's line for every step
set -eu
here=$(cd "$(dirname "$0")" && pwd)
out=${1:-$(mktemp -d /tmp/plan-adaptive.XXXXXX)}
PATH=$(cd "${2:-$here/../build/bin}" && pwd):$PATH
steps=${3:-4}
mkdir -p "$out"
cd "$out"
echo "plan-adaptive: writing to $out" >&2

area=3,3,17,17
terrain-make -q -k uneven --size 20,20 -r 0.05 --seed 1 -o reef
plan-path -q --pattern zamboni --area 0,0,20,20 -R 5 -o zamboni.csv
sonar2oct -q -t reef -r 0.1 -o prior.ot zamboni.csv
marks=
if oct-rugosity --help | grep -q -- '--marks'; then marks=yes; fi
: > summary.txt

for method in proposed fb; do
  for prior in prior none; do
    dir=$method-$prior
    mkdir -p "$dir"
    if [ $prior = prior ]; then cp prior.ot "$dir/map.ot"; fi
    start=5,5,45
    paths=
    i=0
    while [ $i -lt "$steps" ]; do
      i=$((i + 1))
      map=
      [ -e "$dir/map.ot" ] && map=$dir/map.ot
      # No map yet (no prior, first step): plan-path takes none.
      plan-path -m $method $map --area $area --start "$start" --stride 16 \
          --explain "$dir/explain-$i.csv" -o "$dir/step-$i.csv" 2>> summary.txt
      [ "$(wc -l < "$dir/step-$i.csv")" -gt 1 ] || break
      cam-sim -q reef --path "$dir/step-$i.csv" --fast --pixel-step 4 --voxel 0.05 -o "$dir/views-$i"
      if [ -e "$dir/map.ot" ]; then
        oct-insert -q -m "$dir/map.ot" -o "$dir/map.ot" "$dir"/views-$i/*.pcd
      else
        oct-insert -q -r 0.1 -o "$dir/map.ot" "$dir"/views-$i/*.pcd
      fi
      paths="$paths --path $dir/step-$i.csv"
      draw="oct-rugosity -q $dir/map.ot --area $area -r 0.5 -w 2 $paths"
      [ -n "$marks" ] && draw="$draw --marks $dir/explain-$i.csv"
      $draw -o "$dir/step-$i.png"
      start=$(tail -1 "$dir/step-$i.csv" | awk -F, '{ printf "%s,%s,%s", $1, $2, $4 * 57.29578 }')
    done
  done
done
cat summary.txt >&2
