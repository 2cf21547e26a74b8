#!/bin/sh
# One run of the grid: survey over DIR/terrain-KIND, with or without the
# shared prior, into DIR/runs/KIND-SCENARIO-METHOD-START/ (log.csv, path.csv,
# map.ot). The log appears under its final name only when the run finished,
# so make, GNU parallel and Slurm all see a finished run the same way, and
# all three resume a killed one from DIR/runs/.../checkpoint.
#   sh examples/experiments/run-one.sh DIR KIND SCENARIO METHOD START
#   sh examples/experiments/run-one.sh DIR KIND-SCENARIO-METHOD-START
set -eu
. "$(dirname "$0")/params.sh"
if [ $# = 2 ]; then
    # A run's folder name; the scenario may hold a dash, the others do not.
    dir=$1 kind=${2%%-*} start=${2##*-} rest=${2#*-}
    rest=${rest%-*} method=${rest##*-} scenario=${rest%-*}
else
    dir=$1 kind=$2 scenario=$3 method=$4 start=$5
fi
run=$dir/runs/$kind-$scenario-$method-$start
mkdir -p "$run"
case $scenario in
    prior) prior="--prior-map $dir/prior-$kind.ot --score-cache $dir/score-cache-$kind.bin" ;;
    no-prior) prior=--no-prior ;;
    *) echo "run-one: unknown scenario '$scenario'" >&2; exit 2 ;;
esac
# A run killed before (preempted, a reboot) goes on from its last checkpoint
# with its own options (survey(1), CHECKPOINTS), giving the log, path and map
# it would have given unkilled; one killed before its first starts again.
ck=$run/checkpoint
# THREADS: survey's -j, the CPUs a run has (params.sh: make -j, GNU parallel
# and Slurm each set it), so that runs side by side do not start a thread a
# core each.
threads=$(threads_option)
if [ -f "$ck/checkpoint" ]; then
    # shellcheck disable=SC2086
    survey -q $threads --resume "$ck"
else
    rm -rf "$ck"
    # shellcheck disable=SC2086
    survey -q $threads "$dir/terrain-$kind" --method "$method" $prior --start "$(start_xy "$start")" --start-label "$start" \
        --scenario "$scenario" --budget "$BUDGET" --camera "$CAMERA" --score-every "$SCORE_EVERY" $(score_options) \
        --stride "$STRIDE" --seed $((start + 1)) --checkpoint-every "$CHECKPOINT_EVERY" --checkpoint-dir "$ck" \
        --log "$run/log.part.csv" --path-out "$run/path.csv" -o "$run/map.ot"
fi
rm -rf "$ck"
mv "$run/log.part.csv" "$run/log.csv"
