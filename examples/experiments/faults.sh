#!/bin/sh
# The fault campaign (issue 30): the probe families that found the faults of
# issue 30, run again in bounded time, with a table of probes, passes and
# failures (markdown, also in DIR/faults.md).
#   sh examples/experiments/faults.sh DIR [SEED]
# Families, each probe bounded by a timeout (PROBE_SECONDS, default 60):
#   signals         SIGTERM, SIGINT and SIGHUP at 4 moments of a survey: it
#                   ends (130 for TERM and INT, or 143 before its handler
#                   is in; 129 for HUP; 0 if it had finished), leaves no
#                   temporary, and its log is the first
#                   rows of the unsignalled run's
#   kill-resume     SIGKILL at random moments, resumed with survey --resume:
#                   the log, map and path of the unkilled run (a probe a kill)
#   workers         every Poisson worker of a survey -j 2 killed with
#                   SIGKILL as it appears: the log and map of a run left alone
#   special-files   FIFOs with no writer and devices as caches, sidecars and
#                   checkpoints: a one-line error (exit 1) within the bound,
#                   never a wait or a read without end
#   clashing-paths  an output naming an input or another output: exit 2,
#                   the inputs unchanged
#   corrupt-caches  one bit flipped in a score cache, a gain cache and a
#                   checkpoint, at seeded places: the cache is noted and not
#                   used (the log is the uncached run's but for tiles_rebuilt),
#                   or the run ends with a one-line error (exit 1); never a
#                   changed log
# Exits 1 when a probe fails; each failure is listed under the table.
set -u
dir=$1
seed=${2:-1}
here=$(cd "$(dirname "$0")" && pwd)
limit=${PROBE_SECONDS:-60}
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
cd "$dir" || exit 1
rm -rf work && mkdir work && cd work || exit 1
: > ../faults-failures.txt
results=../faults-results.txt
: > "$results"

# probe FAMILY NAME STATUS: records one probe (STATUS 0: pass).
probe() {
    echo "$1 $3" >> "$results"
    [ "$3" = 0 ] || echo "$1: $2" >> ../faults-failures.txt
}
# bounded CMD...: runs CMD under the timeout; its status in $rc (124/137: over).
bounded() {
    rc=0
    timeout -s KILL "$limit" "$@" > out.txt 2> err.txt || rc=$?
}
same_map() {
    for f in "$1" "$2"; do sed '/^data$/,$!{/^# auvsurvey \(version\|command\) /d}' "$f" > "$f.content"; done
    cmp -s "$1.content" "$2.content"
}
one_line_error() { [ "$(wc -l < err.txt)" -ge 1 ] && grep -q "^$1: " err.txt; }
no_temporaries() { [ -z "$(find . -name '.*.tmp.*' | head -n 1)" ]; }

terrain-make -q -k uneven --size 12,12 --seed 3 -o t
S="t --method lawnmower --no-prior --start 3,3 --budget 40 --score-every 5 --tile 4 --samples 2000 --recon heightfield --no-times"
# shellcheck disable=SC2086
survey -q $S --log ref.csv -o ref.ot --path-out ref.path
sums() { cksum t.ply t.tif t.png ref.ot | awk '{ print $1 }' | tr '\n' ' '; }
inputs=$(sums)

# Signals at 4 moments.
for sig in TERM INT HUP; do
    for d in 0.4 1.0 1.8 3.0; do
        rm -f s.csv s.ot
        # shellcheck disable=SC2086
        survey -q $S --log s.csv -o s.ot 2> err.txt &
        pid=$!
        sleep "$d"
        kill -s "$sig" $pid 2> /dev/null
        status=0
        wait $pid || status=$?
        ok=1
        # Before survey's own handler is in (the terrain still loading), the
        # signal ends it as it ends any tool: 143, 130, 129.
        case $sig:$status in TERM:130 | TERM:143 | INT:130 | HUP:129 | *:0) ;; *) ok=0 ;; esac
        no_temporaries || ok=0
        if [ -f s.csv ]; then
            n=$(wc -l < s.csv)
            head -n "$n" ref.csv | cmp -s - s.csv || ok=0
        fi
        probe signals "SIG$sig after $d s: exit $status" $((1 - ok))
    done
done

# SIGKILL and resume.
kills=${KILLS:-5}
if sh "$here/kill-resume.sh" kr "$kills" "$seed" > kr.txt 2>&1; then kr=0; else kr=1; fi
k=$(sed -n 's/^kills \([0-9]*\),.*/\1/p' kr.txt)
for i in $(seq 1 "$kills"); do probe kill-resume "kill-resume.sh (see $dir/work/kr.txt)" "$kr"; done
[ "${k:-0}" = "$kills" ] || probe kill-resume "kill-resume.sh did not reach $kills kills" 1

# Poisson workers killed.
P="t --method lawnmower --no-prior --start 3,3 --budget 20 --score-every 5 --tile 4 --samples 2000 --stride 16 --no-times -j 2 --recon poisson"
# shellcheck disable=SC2086
survey -q $P --log pref.csv -o pref.ot
for round in 1 2; do
    # shellcheck disable=SC2086
    survey -q $P --log p.csv -o p.ot &
    pid=$!
    killed=0 i=0
    while [ $i -lt 2000 ] && kill -0 $pid 2> /dev/null; do
        for w in $(pgrep -P $pid); do kill -9 "$w" 2> /dev/null && killed=$((killed + 1)); done
        sleep 0.02
        i=$((i + 1))
    done
    status=0
    wait $pid || status=$?
    ok=1
    # The maps' header comments name the command that made them (another --log).
    [ "$status" = 0 ] && cmp -s pref.csv p.csv && same_map pref.ot p.ot || ok=0
    probe workers "round $round: $killed workers killed, exit $status" $((1 - ok))
done

# Special files.
rm -f fifo && mkfifo fifo
mkdir -p ck
special() {
    name=$1 tool=$2
    shift 2
    bounded "$@"
    ok=1
    [ "$rc" = 1 ] && one_line_error "$tool" || ok=0
    probe special-files "$name: exit $rc" $((1 - ok))
}
# shellcheck disable=SC2086
special "score cache FIFO" survey survey -q $S --log x.csv -o x.ot --score-cache fifo
# shellcheck disable=SC2086
special "score cache /dev/zero" survey survey -q $S --log x.csv -o x.ot --score-cache /dev/zero
# shellcheck disable=SC2086
special "score cache /dev/full" survey survey -q $S --log x.csv -o x.ot --score-cache /dev/full
G="--grid-step 2 --stride 16"
special "gain cache FIFO" oct-infogain oct-infogain ref.ot $G --cache fifo -o g.csv
special "gain cache /dev/zero" oct-infogain oct-infogain ref.ot $G --cache /dev/zero -o g.csv
cp ref.ot side.ot && rm -f side.frame && mkfifo side.frame
# A map without its frame header comment reads the sidecar: strip the comment.
grep -av '^# auvsurvey' ref.ot > side.ot
special "frame sidecar FIFO" oct-rugosity oct-rugosity side.ot -o r.csv
rm -rf ckf && mkdir ckf && mkfifo ckf/checkpoint
special "checkpoint FIFO" survey survey -q --resume ckf

# Clashing paths.
clash() {
    name=$1
    shift
    bounded "$@"
    ok=1
    [ "$rc" = 2 ] && [ "$(sums)" = "$inputs" ] || ok=0
    probe clashing-paths "$name: exit $rc" $((1 - ok))
}
# shellcheck disable=SC2086
clash "--log over the DEM" survey -q $S --log t.tif -o x.ot
# shellcheck disable=SC2086
clash "-o over the mesh" survey -q $S --log x.csv -o t.ply
# shellcheck disable=SC2086
clash "--path-out over the texture" survey -q $S --log x.csv -o x.ot --path-out t.png
# shellcheck disable=SC2086
clash "--mesh-out over the mesh" survey -q $S --log x.csv -o x.ot --mesh-out t.ply
# shellcheck disable=SC2086
clash "--score-cache = --log" survey -q $S --log c.bin -o x.ot --score-cache c.bin
# shellcheck disable=SC2086
clash "-o = --log" survey -q $S --log x.ot -o x.ot
# shellcheck disable=SC2086
clash "--log in --checkpoint-dir" survey -q $S --log ck/x.csv -o x.ot --checkpoint-every 5 --checkpoint-dir ck
clash "--cache = -o" oct-infogain ref.ot $G --cache g.csv -o g.csv
clash "-o over the map" oct-rugosity ref.ot -o ref.ot

# Corrupt caches: one bit flipped at seeded places.
flip() {  # flip FILE AT: flips bit (AT % 8) of byte AT
    byte=$(od -An -tu1 -j "$2" -N1 "$1" | tr -d ' ')
    # shellcheck disable=SC2059
    printf "$(printf '\\%03o' $((byte ^ (1 << ($2 % 8)))))" | dd of="$1" bs=1 seek="$2" conv=notrunc 2> /dev/null
}
places() {  # places SIZE COUNT: seeded byte offsets in [0, SIZE)
    awk -v n="$1" -v c="$2" -v s="$seed" 'BEGIN { srand(s); for (i = 0; i < c; i++) print int(rand() * n) }'
}
col=$(head -n 1 ref.csv | tr ',' '\n' | grep -n '^tiles_rebuilt$' | cut -d: -f1)
strip() { cut -d, -f"$col" --complement "$1"; }
strip ref.csv > want.csv
# shellcheck disable=SC2086
survey -q $S --log c.csv -o c.ot --score-cache c.bin
size=$(wc -c < c.bin)
for at in $(places "$size" 8); do
    cp c.bin d.bin && flip d.bin "$at"
    # shellcheck disable=SC2086
    bounded survey $S --log y.csv -o y.ot --score-cache d.bin
    ok=1
    if [ "$rc" = 0 ]; then grep -q 'd.bin: .*not used\|d.bin: score cache' err.txt && strip y.csv | cmp -s want.csv - || ok=0
    else [ "$rc" = 1 ] && one_line_error survey || ok=0; fi
    probe corrupt-caches "score cache, bit flipped at byte $at: exit $rc" $((1 - ok))
done
oct-infogain -q ref.ot $G --cache gc.txt -o g0.csv
size=$(wc -c < gc.txt)
for at in $(places "$size" 6); do
    cp gc.txt gd.txt && flip gd.txt "$at"
    bounded oct-infogain ref.ot $G --cache gd.txt -o g1.csv
    ok=1
    if [ "$rc" = 0 ]; then cmp -s g0.csv g1.csv || ok=0; else [ "$rc" = 1 ] && one_line_error oct-infogain || ok=0; fi
    probe corrupt-caches "gain cache, bit flipped at byte $at: exit $rc" $((1 - ok))
done
rm -rf ck && mkdir -p ck2
# shellcheck disable=SC2086
survey -q $S --log k.csv -o k.ot --checkpoint-every 10 --checkpoint-dir ck2
size=$(wc -c < ck2/checkpoint)
for at in $(places "$size" 6); do
    rm -rf ck3 && cp -r ck2 ck3 && flip ck3/checkpoint "$at"
    bounded survey -q --resume ck3
    ok=1
    [ "$rc" = 1 ] && one_line_error survey || ok=0
    probe corrupt-caches "checkpoint, bit flipped at byte $at: exit $rc" $((1 - ok))
done

cd .. || exit 1
awk 'BEGIN { n = split("signals kill-resume workers special-files clashing-paths corrupt-caches", order, " ") }
     { probes[$1]++; if ($2 == 0) passes[$1]++; else failures[$1]++ }
     END {
         print "| family | probes | passes | failures |"
         print "|---|---|---|---|"
         for (i = 1; i <= n; i++) {
             f = order[i]
             printf "| %s | %d | %d | %d |\n", f, probes[f], passes[f], failures[f]
             tp += probes[f]; tpass += passes[f]; tf += failures[f]
         }
         printf "| all | %d | %d | %d |\n", tp, tpass, tf
     }' faults-results.txt > faults.md
cat faults.md
if [ -s faults-failures.txt ]; then
    echo
    echo "failures:"
    sed 's/^/  /' faults-failures.txt
    exit 1
fi
