#!/bin/sh
# Runs every fuzz target for RUNS executions from its seed corpus and prints,
# per target, the executions done, their rate, the findings (crash/timeout/oom
# files) and the code edges covered from the seeds and at the end.
# usage: sh tests/fuzz/run-all.sh BUILD_DIR [RUNS [SECONDS_EACH [TARGET...]]]
#   SECONDS_EACH: stop a target after this long even short of RUNS (0: no limit)
#   TARGET: only these (pcd, map, mesh, raster, csv, calibration, image, imagelist, gsf)
set -u
build=$1 runs=${2:-1000000} seconds=${3:-0}
shift $(($# < 3 ? $# : 3))
only=" $* "
top=$(cd "$(dirname "$0")/../.." && pwd)
data=$top/tests/data/malformed
out=${AUVSURVEY_FUZZ_OUT:-fuzz-out}
# final_stat NAME LOG: a number of -print_final_stats' "stat::NAME:" lines.
final_stat() { grep -o "stat::$1: *[0-9]*" "$2" | grep -o '[0-9]*$'; }
# edges EVENT LOG: the code edges covered ("cov:") on libFuzzer's status line
# EVENT: INITED (the seeds alone) or DONE (the end).
edges() { grep -E "^#[0-9]+[[:space:]]+$1" "$2" | tail -n 1 | grep -o 'cov: [0-9]*' | grep -o '[0-9]*$'; }
for entry in pcd:pcd map:ot mesh:mesh raster:dem csv:poses,path,soundings,pairs calibration:calibration \
             image:image imagelist:imagelist gsf:gsf; do
    target=${entry%%:*} seeds=${entry#*:}
    [ "$only" = "  " ] || case $only in *" $target "*) ;; *) continue ;; esac
    mkdir -p "$out/$target/corpus" "$out/$target/findings"
    for s in $(echo "$seeds" | tr ',' ' '); do
        find "$data/$s" -type f -exec cp {} "$out/$target/corpus/" \;
    done
    extra= log=$out/$target/log.txt
    [ "$seconds" -gt 0 ] && extra="-max_total_time=$seconds"
    ASAN_OPTIONS=detect_leaks=0:allocator_may_return_null=1 \
        "$build/tests/fuzz/fuzz_$target" -runs="$runs" $extra -max_len=65536 -timeout=10 -rss_limit_mb=1024 \
        -artifact_prefix="$out/$target/findings/" -print_final_stats=1 "$out/$target/corpus" \
        >"$log" 2>&1
    execs=$(final_stat number_of_executed_units "$log") rate=$(final_stat average_exec_per_sec "$log")
    found=$(ls "$out/$target/findings" | wc -l)
    seed_cov=$(edges INITED "$log") done_cov=$(edges DONE "$log")
    echo "$target: ${execs:-?} executions (${rate:-?}/s), $found findings, edges ${seed_cov:-?} from the seeds -> ${done_cov:-?}"
done
