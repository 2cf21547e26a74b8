#!/bin/sh
# Issue 28's benchmark: a synthetic square site SIDE metres across, at 0.1 m,
# end to end on map sets, one table row a stage: wall time and peak memory
# (GNU time's maximum resident set size) of the stage's one command.
#
#   sh examples/scale-benchmark.sh OUT SIDE [TILE_EDGE]
#
# Wall time depends on what else the machine runs; CPU time (user + system)
# much less. Stages: the truth terrain (terrain-make, in bands), a 10 m Zamboni
# multibeam prior into a map set (sonar2oct), the rugosity mosaic of the set
# (oct-rugosity: GeoTIFF tiles, VRT and CSV), the exact gain mosaic of views
# every 10 m (oct-infogain, stride 16, 8 m rays: within the set's 5 m margin);
# where SIDE is at most 100, the same prior, rugosity and gain on one map for
# comparison. Then one replanning step of the proposed planner on the set
# (plan-path --horizon 10: it reads only the tiles around the vehicle): the
# camera flies a first step east from the site's centre (planned on the prior
# alone: nothing camera-observed, so straight ahead; cam-sim over the truth
# cropped to 30 m around the centre), its views go into the set, and the
# step plans from the end of it over real frontiers (at most 100 m: also on
# the one map, with the same horizon, whose path must be the same bytes, and
# without a horizon, over the whole area). Then the informed planner's step on
# the set, planning 200 m (--plan-length), with its 2D maps cache
# (--maps-cache): cold from the site's centre before the camera flies, then
# warm from the end of the camera's step, where it reads again only the
# blocks whose tiles the views changed (at most 100 m: the same bytes as
# without the cache).
set -e
out=$1
side=$2
edge=${3:-25.6}
[ -n "$out" ] && [ -n "$side" ] || { echo "usage: $0 OUT SIDE [TILE_EDGE]" >&2; exit 2; }
mkdir -p "$out"
cd "$out"
: > log.txt
printf '| stage | side (m) | wall time (s) | CPU time (s) | peak memory (MB) |\n|---|---:|---:|---:|---:|\n' > table.md
stage() {
    name=$1
    shift
    /usr/bin/time -f '%e %U %S %M' -o time.txt "$@" 2>> log.txt
    read -r seconds user system kb < time.txt
    cpu=$(awk -v u="$user" -v s="$system" 'BEGIN { printf "%.2f", u + s }')
    printf '| %s | %s | %s | %s | %d |\n' "$name" "$side" "$seconds" "$cpu" $((kb / 1024)) | tee -a table.md
}
# same ONE SET WHAT: the map set's output is the one map's, byte for byte, or the benchmark fails.
same() {
    if ! cmp -s "$1" "$2"; then
        echo "scale-benchmark: the map set's $3 differs from the one map's ($2, $1)" >&2
        exit 1
    fi
    echo "the map set's $3 is the one map's, byte for byte" | tee -a table.md
}
cat table.md
rm -rf prior rugosity gain maps-cache
stage "truth terrain (terrain-make, 0.1 m)" terrain-make -q --size "$side,$side" -r 0.1 --mesh-resolution 0.1 \
    --texture-resolution 0.1 -o truth
plan-path --pattern zamboni --area "0,0,$side,$side" > path.csv 2>> log.txt
stage "10 m Zamboni prior, map set of $edge m tiles (sonar2oct)" sonar2oct -q -t truth -r 0.1 --tile-edge "$edge" \
    --margin 5 -o prior/ path.csv
stage "rugosity mosaic, 1 m windows (oct-rugosity)" oct-rugosity -q prior/ -w 1 -o rugosity/ -o rugosity.csv
views="-s 10 --stride 16 --max-range 8"
stage "gain mosaic, views every 10 m (oct-infogain)" oct-infogain -q $views prior/ -o gain/ -o gain.csv
if [ "$side" -le 100 ] 2> /dev/null; then
    stage "10 m Zamboni prior, one map (sonar2oct)" sonar2oct -q -t truth -r 0.1 -o prior.ot path.csv
    stage "rugosity, one map (oct-rugosity)" oct-rugosity -q prior.ot -w 1 -o one.csv
    same one.csv rugosity.csv "rugosity CSV"
    stage "gain, one map (oct-infogain)" oct-infogain -q $views prior.ot -o one-gain.csv
    same one-gain.csv gain.csv "gain CSV"
fi
du -sk prior | awk '{ printf "map set: %d MB on disk\n", $1 / 1024 }' > disk.txt
c=$(awk -v s="$side" 'BEGIN { print s / 2 }')
area="0,0,$side,$side"
stage "first step, prior alone, 10 m horizon (plan-path on the set)" plan-path -q -m proposed prior/ --area "$area" \
    --start "$c,$c,0" --horizon 10 -o step1.csv
stage "first step, informed, 200 m plan, 2D maps cache cold (plan-path on the set)" plan-path -q -m informed \
    prior/ --area "$area" --start "$c,$c,0" --plan-length 200 --maps-cache maps-cache -o informed1.csv
crop=$(awk -v c="$c" 'BEGIN { printf "%s,%s,%s,%s", c - 15, c - 15, c + 15, c + 15 }')
terrain-make -q truth.tif --crop "$crop" --mesh-resolution 0.1 --texture-resolution 0.1 -o camera-site 2>> log.txt
rm -rf views
cam-sim -q camera-site --path step1.csv --fast --pixel-step 8 --voxel 0.1 -o views 2>> log.txt
oct-insert -q -m prior/ -o prior/ views/*.pcd 2>> log.txt
start=$(tail -1 step1.csv | awk -F, '{ printf "%s,%s,%s", $1, $2, $4 * 57.29578 }')
stage "one replanning step, proposed, 10 m horizon (plan-path on the set)" plan-path -q -m proposed prior/ \
    --area "$area" --start "$start" --horizon 10 -o step2.csv
stage "one replanning step, informed, 200 m plan, 2D maps cache warm (plan-path on the set)" plan-path -q \
    -m informed prior/ --area "$area" --start "$start" --plan-length 200 --maps-cache maps-cache -o informed2.csv
if [ "$side" -le 100 ] 2> /dev/null; then
    plan-path -q -m informed prior/ --area "$area" --start "$start" --plan-length 200 -o informed2-nocache.csv
    if ! cmp -s informed2-nocache.csv informed2.csv; then
        echo "scale-benchmark: the informed step with the 2D maps cache differs from the step without it" >&2
        exit 1
    fi
    echo "the informed step with the 2D maps cache is the step without it, byte for byte" | tee -a table.md
    oct-insert -q -m prior.ot -o map.ot views/*.pcd 2>> log.txt
    stage "one replanning step, proposed, 10 m horizon, one map" plan-path -q -m proposed map.ot --area "$area" \
        --start "$start" --horizon 10 -o one-step2.csv
    same one-step2.csv step2.csv "replanning step"
    stage "one replanning step, proposed, whole area, one map" plan-path -q -m proposed map.ot --area "$area" \
        --start "$start" -o whole-step2.csv
fi
tee -a table.md < disk.txt
