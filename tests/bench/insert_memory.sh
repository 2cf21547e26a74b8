#!/bin/sh
# Peak memory (maximum resident set, /usr/bin/time) of one end-to-end update,
# stock OctoMap against ours, in separate processes of the same binary: read
# a .bt of the first half of the scans, insert the second half, write a .bt.
# The scans are SCALE times bench_insert's (default 10), so that the map
# outweighs the libraries both processes load.
#   sh tests/bench/insert_memory.sh [BUILD_DIR=build] [SCALE=10] [REPETITIONS=3]
set -eu
build=${1:-build}
scale=${2:-10}
reps=${3:-3}
bench=$build/bench/bench_insert
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
printf '%-10s %4s  %-6s %s\n' scans res who "peak KiB (each run)"
for kind in multibeam stereo; do
    for res in 10 5; do
        "$bench" --peak stock $kind $res "$scale" "$dir/base.bt" "$dir/out.bt" >/dev/null 2>&1  # writes base.bt
        for who in stock ours; do
            line=""
            i=0
            while [ $i -lt "$reps" ]; do
                kb=$(/usr/bin/time -f %M "$bench" --peak $who $kind $res "$scale" "$dir/base.bt" "$dir/out-$who.bt" 2>&1 >/dev/null | tail -n 1)
                line="$line $kb"
                i=$((i + 1))
            done
            printf '%-10s 0.%02d  %-6s%s\n' $kind $res $who "$line"
        done
        cmp -s "$dir/out-stock.bt" "$dir/out-ours.bt" && same=same || same=differ
        echo "           the two maps' .bt data: $same bytes" | sed 's/same bytes/the same/'
        rm -f "$dir/base.bt"
    done
done
