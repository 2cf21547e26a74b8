# Parameters of the experiment grid, shared by every script here (sourced).
# Each can be overridden from the environment; GRID=quick selects the reduced
# grid (small site, 2 starts, one terrain) for a first look and for the tests.
GRID=${GRID:-full}
if [ "$GRID" = quick ]; then
    : "${SIZE:=16,16}" "${KINDS:=uneven}" "${STARTS:=2}" "${START_X0:=3}" "${START_Y0:=3}"
    : "${BUDGET:=30}" "${SCORE_EVERY:=10}" "${TILE:=4}" "${WINDOWS:=0.5,1,2,4}" "${SAMPLES:=20000}"
    : "${STRIDE:=16}"
else
    : "${SIZE:=50,75}" "${KINDS:=uneven even}" "${STARTS:=5}" "${START_X0:=15}" "${START_Y0:=10}"
    : "${BUDGET:=600}" "${SCORE_EVERY:=25}" "${TILE:=8}" "${WINDOWS:=0.5,1,2,4}" "${SAMPLES:=200000}"
fi
: "${SCENARIOS:=prior no-prior}"
: "${METHODS:=informed proposed fb zamboni spiral lawnmower}"
: "${START_STEP:=5}"                # starts 5 m apart along x (the paper's stand-in for navigation error)
: "${CAMERA:=fast}"
# How a score reconstructs the map (survey's and mesh-eval's --recon and
# --score-top): by default a height field of the sub-voxel top surface,
# one point a column, so that a window's score depends on its own columns
# alone and tiles give the whole site's numbers (survey(1)); RECON=poisson
# SCORE_TOP=voxel is the paper's Poisson of the occupied voxel centres, whose
# score of the same voxels changes with what lies around them, at about five
# times the grid's time.
: "${RECON:=heightfield}"
: "${SCORE_TOP:=subvoxel}"
: "${RESOLUTION:=0.1}"
: "${STRIDE:=8}"                    # the proposed planner's gain rays: every STRIDE-th pixel
: "${SUMMARY_WINDOW:=1}"            # the rugosity window (m) of the summary table
# The rugosity score of the summary and figures: rugosity_site_mse (every
# window of the site, one the map does not cover counting as flat ground, so
# that maps covering different ground compare) or rugosity_mse (the windows
# the map covers only: without the prior, a score of the ground each path saw).
: "${SUMMARY_METRIC:=rugosity_site_mse}"
: "${CHECKPOINT_EVERY:=100}"         # metres between a run's checkpoints (survey --checkpoint-every), for resuming a killed run
: "${SCORE_SEED:=1}"                # one sample draw scores every run alike (and shares the prior's score cache)
# THREADS: the -j of each run's tools (survey, and prepare.sh's terrain-make
# and sonar2oct), so that runs side by side do not start a thread a core each.
# parallel.sh sets it to the cores over its jobs and slurm.sbatch to the
# task's CPUs; under make -j N (a recipe's MAKEFLAGS holds -jN) it is the
# cores over N here, and 1 under a bare make -j; otherwise unset: each tool's
# default, the CPUs the process may use.
if [ -z "${THREADS:-}" ]; then
    for _flag in ${MAKEFLAGS:-}; do
        case $_flag in
            -j) THREADS=1 ;;
            -j[0-9]*) _jobs=${_flag#-j} _cpus=$(nproc); THREADS=$((_cpus / _jobs > 0 ? _cpus / _jobs : 1)) ;;
        esac
    done
fi
: "${THREADS:=}"
export GRID SIZE KINDS STARTS START_X0 START_Y0 BUDGET SCORE_EVERY TILE WINDOWS SAMPLES SCENARIOS METHODS \
    START_STEP CAMERA RECON SCORE_TOP RESOLUTION STRIDE SUMMARY_WINDOW SUMMARY_METRIC SCORE_SEED CHECKPOINT_EVERY THREADS

# The tools' -j option for THREADS (nothing when it is unset).
threads_option() {
    if [ -n "$THREADS" ]; then echo "-j $THREADS"; fi
}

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

# remove_on_exit PATH...: remove these when the script ends, also when a
# signal ends it (make passes SIGINT on to the whole job; a shell killed by
# a signal runs no EXIT trap unless a trap of the signal exits first).
remove_on_exit() {
    _remove_on_exit="$*"
    trap 'rm -rf $_remove_on_exit' EXIT
    trap 'exit 129' HUP
    trap 'exit 130' INT
    trap 'exit 143' TERM
}
