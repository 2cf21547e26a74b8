#!/bin/sh
# How well the sonar prior tells rough ground from smooth, which is what the
# proposed planner ranks frontiers by. For each top surface of the prior's
# fast rugosity (voxel: the paper's voxel centres; subvoxel: the hits' mean
# height) and each rugosity window W (1, 2, 4 m) over the survey area, the
# prior's fast rugosity (oct-rugosity, W cells and W windows) and the
# rugosity error of its reconstruction (mesh-eval, reconstructed as the grid
# scores it: RECON and SCORE_TOP of params.sh) per window, against the true
# rugosity; windows are reef or sand by the terrain's reef weight
# (terrain-make --reef-mask, written by prepare.sh): reef when its mean
# weight is at least REEF_AT (0.5), sand when at most SAND_AT (0.1), the rest
# in neither. One CSV row per top and W (tests/bench/prior_fidelity.cpp):
#   windows, reef_windows, sand_windows   windows compared (both know the window)
#   prior_mse                  mean squared rugosity error of the prior's reconstruction
#   spearman_fast_truth        rank correlation of the fast rugosity with the truth, all windows
#   spearman_fast_truth_reef   the same over the reef windows alone (can the prior rank reef?)
#   auc_reef_sand              probability that a reef window's fast rugosity exceeds a sand
#                              window's (Mann-Whitney, ties half; 0.5 chance)
#   spearman_recon_truth       rank correlation of the reconstruction's rugosity with the truth
#   share_top_fast             share of the prior's squared rugosity error in the quarter of
#                              windows the fast rugosity ranks roughest: what the proposed
#                              planner can go for (0.25: no better than chance)
#   share_top_truth            the same quarter chosen by the true rugosity: what a planner
#                              that knew the truth could go for
# Without a reef mask (a real DEM) the reef and sand columns are empty.
#   sh examples/experiments/prior-fidelity.sh DIR KIND [MAP]   (after prepare.sh; MAP: DIR/prior-KIND.ot)
# Prints the header, then the rows. PRIOR_FIDELITY names the helper
# (default build/bench/prior_fidelity).
set -eu
. "$(dirname "$0")/params.sh"
dir=$1 kind=$2 map=${3:-$1/prior-$2.ot}
helper=${PRIOR_FIDELITY:-build/bench/prior_fidelity}
width=${SIZE%,*} length=${SIZE#*,}
area=0,0,$width,$length
mask=
[ -f "$dir/reef-$kind.tif" ] && mask="--mask $dir/reef-$kind.tif"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mesh-eval -q --no-icp --recon "$RECON" --score-top "$SCORE_TOP" --area "$area" --windows 1,2,4 \
    --windows-out "$tmp/windows.csv" --metrics-out "$tmp/metrics.csv" "$map" "$dir/terrain-$kind.ply"
"$helper" --header
for top in voxel subvoxel; do
    for w in 1 2 4; do
        oct-rugosity -q --top "$top" -r "$w" -w "$w" --area "$area" -o "$tmp/fast.csv" "$map"
        # shellcheck disable=SC2086
        "$helper" --kind "$kind" --top "$top" --window "$w" --windows "$tmp/windows.csv" --fast "$tmp/fast.csv" \
            $mask --reef "${REEF_AT:-0.5}" --sand "${SAND_AT:-0.1}"
    done
done
