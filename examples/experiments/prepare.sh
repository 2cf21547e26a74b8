#!/bin/sh
# The inputs every run of one terrain kind shares, in DIR: the terrain
# (terrain-make) and its reef mask, its sonar prior (a Zamboni pass at 10 m through sonar2oct:
# the very pass survey would fly, made once) and the prior's score (survey
# --score-cache, from a run of no length), which every run with the prior
# would otherwise compute again.
#   sh examples/experiments/prepare.sh DIR KIND
set -eu
. "$(dirname "$0")/params.sh"
dir=$1 kind=$2
mkdir -p "$dir"
width=${SIZE%,*} length=${SIZE#*,}
# What a run interrupted half way (make's SIGINT) must not leave behind.
remove_on_exit "$dir/tmp-terrain-$kind.tif" "$dir/tmp-terrain-$kind.png" "$dir/tmp-terrain-$kind.ply" \
    "$dir/tmp-reef-$kind.tif" "$dir/tmp-prior-score-$kind.csv" "$dir/tmp-prior-score-$kind.ot"
# The terrain's reef weight (reef-KIND.tif, 0 sand .. 1 reef on the DEM's
# grid) comes with it, for prior-fidelity.sh's reef and sand windows; a
# terrain made again (a folder from before the masks) makes its prior and
# score again.
if [ ! -f "$dir/terrain-$kind.ply" ] || [ ! -f "$dir/reef-$kind.tif" ]; then
    # shellcheck disable=SC2046
    terrain-make -q $(threads_option) -k "$kind" --size "$SIZE" -r 0.05 --seed 1 --reef-mask "$dir/tmp-reef-$kind.tif" \
        -o "$dir/tmp-terrain-$kind"
    for ext in tif png ply; do mv "$dir/tmp-terrain-$kind.$ext" "$dir/terrain-$kind.$ext"; done
    mv "$dir/tmp-reef-$kind.tif" "$dir/reef-$kind.tif"
    rm -f "$dir/prior-$kind.ot" "$dir/score-cache-$kind.bin"
fi
if [ ! -f "$dir/prior-$kind.ot" ]; then
    plan-path -q --pattern zamboni --area "0,0,$width,$length" --altitude 10 -R 5 -o "$dir/zamboni-$kind.csv"
    # shellcheck disable=SC2046
    sonar2oct -q $(threads_option) -t "$dir/terrain-$kind" -r "$RESOLUTION" --ping-rate 10 -o "$dir/prior-$kind.ot" "$dir/zamboni-$kind.csv"
fi
if [ ! -f "$dir/score-cache-$kind.bin" ]; then
    # shellcheck disable=SC2046
    survey -q $(threads_option) "$dir/terrain-$kind" --method lawnmower --prior-map "$dir/prior-$kind.ot" --start "$(start_xy 0)" \
        --budget 0 $(score_options) --score-cache "$dir/score-cache-$kind.bin" \
        --log "$dir/tmp-prior-score-$kind.csv" -o "$dir/tmp-prior-score-$kind.ot"
    rm -f "$dir/tmp-prior-score-$kind.csv" "$dir/tmp-prior-score-$kind.ot"
fi
