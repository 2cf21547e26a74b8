#!/bin/sh
# Wall and CPU time of every tool call of a main job, side by side for two
# versions of the job run with the same tools (issue 10 item 7: the old
# static job and the adaptive one):
#   sh tests/bench/main-job-stages.sh OUT JOB.sh [JOB2.sh ...]
# e.g. with the job of an older commit:
#   git show 7d8b090:examples/main-job.sh > /tmp/old-main-job.sh
#   PATH=build/bin:$PATH sh tests/bench/main-job-stages.sh /tmp/stages /tmp/old-main-job.sh examples/main-job.sh
# Writes OUT/<job>/stages.csv (tool, wall_s, user_s, sys_s, one row a call)
# and prints the sums per tool and the job totals.
set -eu
out=$1
shift
mkdir -p "$out"
out=$(cd "$out" && pwd)
for job in "$@"; do
    name=$(basename "$job" .sh)
    dir=$out/$name
    rm -rf "$dir"
    mkdir -p "$dir"
    echo "tool,wall_s,user_s,sys_s" > "$dir/stages.csv"
    # Each tool call through /usr/bin/time: a wrapper a tool, first on PATH.
    mkdir -p "$dir/bin"
    for tool in terrain-make plan-path sonar2oct cam-sim stereo2cloud oct-insert oct-rugosity oct-infogain mesh-eval survey; do
        real=$(command -v "$tool") || continue
        printf '#!/bin/sh\nexec /usr/bin/time -a -o "%s" -f "%s,%%e,%%U,%%S" "%s" "$@"\n' \
            "$dir/stages.csv" "$tool" "$real" > "$dir/bin/$tool"
        chmod +x "$dir/bin/$tool"
    done
    start=$(date +%s.%N)
    PATH="$dir/bin:$PATH" sh "$job" "$dir/out" > "$dir/job.log" 2>&1
    end=$(date +%s.%N)
    echo "== $name: $(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.1f", b - a }') s wall"
    awk -F, 'NR > 1 { w[$1] += $2; u[$1] += $3 + $4; n[$1]++; tw += $2; tu += $3 + $4 }
        END { for (t in w) printf "  %-13s %2d calls %8.1f s wall %8.1f s cpu\n", t, n[t], w[t], u[t]
              printf "  %-13s          %8.1f s wall %8.1f s cpu\n", "all tools", tw, tu }' "$dir/stages.csv"
done
