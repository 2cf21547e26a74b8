#!/bin/sh
# Replays malformed inputs through a tool that reads their format and checks
# what every tool owes bad input (tests/malformed/README.md):
#   - an exit status of 1 (bad data) for a file of the kept corpus, 0 or 1 for
#     a generated variant (some variants are still valid), never a signal;
#   - for a kept file named warn-* (damaged, but readable with a loss, such
#     as a GeoTIFF whose GeoKeys GDAL ignores): exit 1, or exit 0 with a
#     "tool: warning: ..." line on stderr, never a silent exit 0;
#   - a failing run says why in one line "tool: ..." on stderr;
#   - the old output is intact after a failure, and no temporary is left;
#   - no run takes over 10 s or more than AUVSURVEY_MAX_VM_KB of memory.
# usage: replay.sh BIN_DIR DATA_DIR FORMAT TOOL [VARIANTS [SEED]]
#   FORMAT: a folder of DATA_DIR/malformed; TOOL: a reader of that format
#   VARIANTS: also run this many variants generated from FORMAT/seeds/*
set -u
bin=$1 data=$2 format=$3 tool=$4 variants=${5:-0} seed=${6:-1}
here=$(cd "$(dirname "$0")" && pwd)
corpus=$data/malformed/$format
limit_s=${AUVSURVEY_MAX_SECONDS:-10}
# A sanitizer build maps terabytes of shadow memory: no address-space limit there.
vm_kb=${AUVSURVEY_MAX_VM_KB:-4194304}
PATH="$bin:$PATH" DATA=$data
export PATH DATA
export LC_ALL=C
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1

# Valid companions the commands need besides the malformed file.
sh "$here/companions.sh" "$format" "$tool" >setup.log 2>&1 || { cat setup.log; echo "FAIL: companions"; exit 1; }

# Every output the command may write, filled with a sentinel before each run.
seed_outputs() {
    for f in old old.csv old.ply old.ot old.pcd old.png old.yml old.tif; do printf 'old\n' >"$f"; done
    mkdir -p oldviews && printf 'old\n' >oldviews/view-0000.pcd && printf 'old\n' >oldviews/left-0000.pcd
}
outputs_intact() {
    for f in old old.csv old.ply old.ot old.pcd old.png old.yml old.tif oldviews/view-0000.pcd oldviews/left-0000.pcd; do
        [ "$(cat "$f" 2>/dev/null)" = old ] || { echo "$f"; return 1; }
    done
    return 0
}

export format tool
runs=0 failures=0 warned=0
check() {
    in=$1 kept=$2
    runs=$((runs + 1))
    seed_outputs
    rm -f .stderr
    status=0
    # A copy beside the companions: tables name their images relative to themselves.
    local_in=in-$(basename "$in")
    cp "$in" "$local_in"
    timeout -s KILL "$limit_s" sh -c 'ulimit -v "$1" 2>/dev/null; . "$2"; run_tool "$3"' sh \
        "$vm_kb" "$here/commands.sh" "$local_in" >/dev/null 2>.stderr </dev/null || status=$?
    rm -f "$local_in"
    grep -q "^$tool: warning: " .stderr && warned=$((warned + 1))
    why=
    if [ "$status" = 137 ] || [ "$status" = 124 ]; then why="ran over $limit_s s (or was killed)"
    elif [ "$status" -gt 128 ]; then why="killed by signal $((status - 128))"
    elif grep -q 'out of memory' .stderr; then why="ran out of the $vm_kb kB memory limit"
    elif [ "$kept" = 1 ] && [ "$status" != 1 ]; then why="exit status $status, expected 1 (bad data)"
    elif [ "$kept" = warn ] && [ "$status" = 0 ] && ! grep -q "^$tool: warning: " .stderr; then
        why="exit status 0 on a damaged file with no '$tool: warning: ...' line"
    elif [ "$status" != 0 ] && [ "$status" != 1 ]; then why="exit status $status, expected 0 or 1"
    elif [ "$status" != 0 ] && ! head -n 1 .stderr | grep -q "^$tool: "; then why="no one-line '$tool: ...' error on stderr"
    elif [ "$status" != 0 ] && ! bad=$(outputs_intact); then why="old output $bad was replaced by a failed run"
    elif [ -n "$(find . -name '.*.tmp.*' | head -n 1)" ]; then why="a temporary file was left behind"
    fi
    if [ -n "$why" ]; then
        failures=$((failures + 1))
        echo "FAIL: $format/$tool: $(basename "$in"): $why"
        head -n 3 .stderr | sed 's/^/    /'
        mkdir -p "${AUVSURVEY_MALFORMED_KEEP:-$work/failed}" && cp "$in" "${AUVSURVEY_MALFORMED_KEEP:-$work/failed}/" 2>/dev/null
    fi
    find . -name '.*.tmp.*' -exec rm -f {} +
}

for f in "$corpus"/*; do
    [ -f "$f" ] || continue
    case $(basename "$f") in
        valid-*) check "$f" 0 ;;
        warn-*) check "$f" warn ;;
        *) check "$f" 1 ;;
    esac
done
if [ "$variants" -gt 0 ]; then
    mkdir -p variants
    for s in "$corpus"/seeds/*; do
        [ -f "$s" ] || continue
        "${AUVSURVEY_MALFORM:-malform}" "$s" "$variants" "$seed" variants/ || { echo "FAIL: malform $s"; exit 1; }
    done
    for f in variants/*; do
        [ -f "$f" ] || continue
        check "$f" 0
    done
fi
echo "$format/$tool: $runs runs, $failures failures, $warned warned"
[ "$failures" = 0 ]
