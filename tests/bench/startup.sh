#!/bin/sh
# Start-up of every tool against OctoMap's convert_octree (issue 10, item 5):
# the shared libraries each loads (and whether GDAL, VTK or PCL's
# visualisation is among them), then `--version` timed side by side with
# `convert_octree` (no arguments: it prints its usage and exits 0).
# usage: tests/bench/startup.sh [BUILD_DIR [ROUNDS]]
set -e
build=${1:-build}
rounds=${2:-30}
bin=$build/bin
tools="oct-insert plan-path oct-rugosity oct-infogain sonar2oct cam-sim stereo2cloud stereo-calib terrain-make mesh-eval"

printf '%-14s %9s %5s %4s %4s\n' tool libraries gdal vtk pcl_vis
libs() { LD_TRACE_LOADED_OBJECTS=1 "$1" | grep -c '=>\|ld-linux' || true; }
has() { LD_TRACE_LOADED_OBJECTS=1 "$1" | grep -c "$2" || true; }
convert=$(command -v convert_octree)
printf '%-14s %9s %5s %4s %4s\n' convert_octree "$(libs "$convert")" "$(has "$convert" libgdal)" \
    "$(has "$convert" libvtk)" "$(has "$convert" libpcl_vis)"
for t in $tools; do
    [ -x "$bin/$t" ] || continue
    printf '%-14s %9s %5s %4s %4s\n' "$t" "$(libs "$bin/$t")" "$(has "$bin/$t" libgdal)" \
        "$(has "$bin/$t" libvtk)" "$(has "$bin/$t" libpcl_vis)"
done
echo

set -- convert_octree
for t in $tools; do
    [ -x "$bin/$t" ] && set -- "$@" "$bin/$t --version"
done
"$build/bench/bench_startup" "$rounds" "$@"
