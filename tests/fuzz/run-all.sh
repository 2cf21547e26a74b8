#!/bin/sh
# Runs every fuzz target for RUNS executions from its seed corpus and prints,
# per target, the executions done, their rate, the findings (crash/timeout/oom
# files) and the code edges covered from the seeds and at the end.
# usage: sh tests/fuzz/run-all.sh BUILD_DIR [RUNS [SECONDS_EACH [TARGET...]]]
#   SECONDS_EACH: stop a target after this long even short of RUNS (0: no limit)
#   TARGET: only these (pcd, map, mesh, raster, csv, calibration, image, imagelist)
set -u
build=$1 runs=${2:-1000000} seconds=${3:-0}
shift $(($# < 3 ? $# : 3))
only=" $* "
top=$(cd "$(dirname "$0")/../.." && pwd)
data=$top/tests/data/malformed
out=${AUVSURVEY_FUZZ_OUT:-fuzz-out}
for entry in pcd:pcd map:ot mesh:mesh raster:dem csv:poses,path,soundings,pairs calibration:calibration \
             image:image imagelist:imagelist; do
    target=${entry%%:*} seeds=${entry#*:}
    [ "$only" = "  " ] || case $only in *" $target "*) ;; *) continue ;; esac
    mkdir -p "$out/$target/corpus" "$out/$target/findings"
    for s in $(echo "$seeds" | tr ',' ' '); do
        find "$data/$s" -type f -exec cp {} "$out/$target/corpus/" \;
    done
    extra=
    [ "$seconds" -gt 0 ] && extra="-max_total_time=$seconds"
    ASAN_OPTIONS=detect_leaks=0:allocator_may_return_null=1 \
        "$build/tests/fuzz/fuzz_$target" -runs="$runs" $extra -max_len=65536 -timeout=10 -rss_limit_mb=1024 \
        -artifact_prefix="$out/$target/findings/" -print_final_stats=1 "$out/$target/corpus" \
        >"$out/$target/log.txt" 2>&1
    execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$out/$target/log.txt" | grep -o '[0-9]*$')
    found=$(ls "$out/$target/findings" | wc -l)
    # libFuzzer's last status line: edges covered and corpus kept, at the end
    # and from the seeds alone.
    done_cov=$(grep -E '^#[0-9]+[[:space:]]+DONE' "$out/$target/log.txt" | tail -n 1 | grep -o 'cov: [0-9]*' | grep -o '[0-9]*')
    seed_cov=$(grep -E '^#[0-9]+[[:space:]]+INITED' "$out/$target/log.txt" | head -n 1 | grep -o 'cov: [0-9]*' | grep -o '[0-9]*')
    rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$out/$target/log.txt" | grep -o '[0-9]*$')
    echo "$target: ${execs:-?} executions (${rate:-?}/s), $found findings, edges ${seed_cov:-?} from the seeds -> ${done_cov:-?}"
done
