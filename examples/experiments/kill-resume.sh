#!/bin/sh
# Kill-and-resume: a survey killed with SIGKILL at random moments and each
# time resumed from its checkpoint (survey --resume) ends with the log, map
# and path of the same run left alone, byte for byte.
#   sh examples/experiments/kill-resume.sh DIR [KILLS [SEED]]
# Flies one reference run, then the same run with --checkpoint-every, killed
# KILLS times (default 20) after a random 0.5-2.5 s of each attempt (a kill
# may land in a frame, a score, a map write or a checkpoint write), resumed
# after each kill, and left to finish after the last. Prints one line a kill
# and the summary "kills K (M of them mid-run), resumes R, fresh starts F,
# identical: yes" (a kill that finds the run finished checks its outputs and
# starts it again); exits
# 1 when an output differs or a resumed run fails. SEED (default: the clock)
# draws the moments; the line "seed S" repeats a run's.
set -eu
# The maps' content: their header comments record the command line that made
# each (a resumed run's is survey --resume), not part of what is compared.
same_map() {
    for f in "$1" "$2"; do sed '/^data$/,$!{/^# auvsurvey \(version\|command\) /d}' "$f" > "$f.content"; done
    cmp -s "$1.content" "$2.content"
}
dir=$1
kills=${2:-20}
seed=${3:-$(date +%s)}
mkdir -p "$dir"
cd "$dir"
# Everything made afresh: a reference from another build would not compare.
rm -rf ck a.csv a.ot a.path ref.csv ref.ot ref.path
echo "seed $seed"
terrain-make -q -k uneven --size 12,12 --seed 3 -o t
# Small and quick, but every kind of state: the adaptive planner's caches,
# several frames, scores and checkpoints a step.
S="t --method proposed --no-prior --start 3,3 --budget 120 --score-every 5 --tile 4 --samples 5000
   --recon heightfield --stride 16 --update-period 5 --no-times"
# shellcheck disable=SC2086
survey -q $S --log ref.csv -o ref.ot --path-out ref.path

delay() { awk -v s="$seed" -v k="$1" 'BEGIN { srand((s % 1000003) * 31 + k); printf "%.2f", 0.5 + 2.0 * rand() }'; }

k=0 resumes=0 fresh=0 late=0
while :; do
    if [ -f ck/checkpoint ]; then
        survey -q --resume ck &
        resumes=$((resumes + 1))
    else
        # Killed before its first checkpoint: the run starts again.
        # shellcheck disable=SC2086
        survey -q $S --log a.csv -o a.ot --path-out a.path --checkpoint-every 5 --checkpoint-dir ck &
        fresh=$((fresh + 1))
    fi
    pid=$!
    if [ "$k" -ge "$kills" ]; then
        wait "$pid" || { echo "kill-resume: the last run failed (exit $?)" >&2; exit 1; }
        break
    fi
    k=$((k + 1))
    d=$(delay "$k")
    sleep "$d"
    if kill -9 "$pid" 2> /dev/null; then
        wait "$pid" 2> /dev/null || true
        # A run killed before its first row has no log yet.
        lines=1
        [ -f a.csv ] && lines=$(wc -l < a.csv)
        echo "kill $k after ${d} s: $(ls ck 2> /dev/null | grep -c '^map-' || true) checkpoint map(s), log rows $((lines - 1))"
    else
        # It finished first: the outputs must already be right; fly again from the start.
        wait "$pid" || { echo "kill-resume: a run failed (exit $?)" >&2; exit 1; }
        echo "kill $k after ${d} s: the run had finished"
        late=$((late + 1))
        cmp -s ref.csv a.csv && same_map ref.ot a.ot && cmp -s ref.path a.path || { echo "kill-resume: outputs differ" >&2; exit 1; }
        rm -rf ck a.csv a.ot a.path
    fi
done
same=yes
for f in csv path; do cmp "ref.$f" "a.$f" || same=no; done
same_map ref.ot a.ot || same=no
echo "kills $k ($((k - late)) of them mid-run), resumes $resumes, fresh starts $fresh, identical: $same"
test "$same" = yes
