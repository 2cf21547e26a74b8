# Parameters of the experiment grid, shared by every script here (sourced).
# Each can be overridden from the environment; GRID=quick selects the reduced
# grid (small site, 2 starts, one terrain, and the height-field reconstruction
# of the sub-voxel top surface instead of Poisson, which is most of a score's
# cost) for a first look and for the tests.
GRID=${GRID:-full}
if [ "$GRID" = quick ]; then
    : "${SIZE:=16,16}" "${KINDS:=uneven}" "${STARTS:=2}" "${START_X0:=3}" "${START_Y0:=3}"
    : "${BUDGET:=30}" "${SCORE_EVERY:=10}" "${TILE:=4}" "${WINDOWS:=0.5,1,2,4}" "${SAMPLES:=20000}"
    : "${RECON:=heightfield}" "${SCORE_TOP:=subvoxel}" "${STRIDE:=16}"
else
    : "${SIZE:=50,75}" "${KINDS:=uneven even}" "${STARTS:=5}" "${START_X0:=15}" "${START_Y0:=10}"
    : "${BUDGET:=300}" "${SCORE_EVERY:=25}" "${TILE:=8}" "${WINDOWS:=0.5,1,2,4}" "${SAMPLES:=200000}"
fi
: "${SCENARIOS:=prior no-prior}"
: "${METHODS:=proposed fb zamboni spiral lawnmower}"
: "${START_STEP:=5}"                # starts 5 m apart along x (the paper's stand-in for navigation error)
: "${CAMERA:=fast}"
: "${RECON:=poisson}"
# The map's points the score reconstructs (survey --score-top, mesh-eval
# --top): voxel, every occupied voxel's centre (the paper's), or subvoxel, one
# point a column at its sub-voxel top height; with RECON=heightfield a
# window's score then depends on its own columns alone (survey(1)).
: "${SCORE_TOP:=voxel}"
: "${RESOLUTION:=0.1}"
: "${STRIDE:=8}"                    # the proposed planner's gain rays: every STRIDE-th pixel
: "${SUMMARY_WINDOW:=1}"            # the rugosity window (m) of the summary table
# The rugosity score of the summary and figures: rugosity_site_mse (every
# window of the site, one the map does not cover counting as flat ground, so
# that maps covering different ground compare) or rugosity_mse (the windows
# the map covers only: without the prior, a score of the ground each path saw).
: "${SUMMARY_METRIC:=rugosity_site_mse}"
: "${SCORE_SEED:=1}"                # one sample draw scores every run alike (and shares the prior's score cache)
export GRID SIZE KINDS STARTS START_X0 START_Y0 BUDGET SCORE_EVERY TILE WINDOWS SAMPLES SCENARIOS METHODS \
    START_STEP CAMERA RECON SCORE_TOP RESOLUTION STRIDE SUMMARY_WINDOW SUMMARY_METRIC SCORE_SEED

# How the scores reconstruct the map, in words, for titles and the summary.
scoring_words() {
    case $SCORE_TOP in
        subvoxel) echo "scored by a $RECON reconstruction of the sub-voxel top surface" ;;
        *) echo "scored by a $RECON reconstruction of the occupied voxel centres" ;;
    esac
}

# start_xy INDEX: the start position X,Y of start INDEX.
start_xy() {
    awk -v i="$1" -v x0="$START_X0" -v y0="$START_Y0" -v d="$START_STEP" 'BEGIN { printf "%g,%g", x0 + i * d, y0 }'
}

# The scoring options of every run, and of the prior's score cache that
# prepare.sh makes with them (survey --score-cache takes a tile from it only
# when they match).
score_options() {
    echo "--tile $TILE --windows $WINDOWS --samples $SAMPLES --recon $RECON --score-top $SCORE_TOP -r $RESOLUTION" \
        "--score-seed $SCORE_SEED"
}
