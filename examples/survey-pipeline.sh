#!/bin/sh
# The survey loop of survey(1) as a shell pipeline of the tools, through
# files: plan-path plans, and for every update period of path cam-sim
# simulates the frames, oct-insert inserts them, and every SCORE_EVERY metres
# mesh-eval scores the map (the whole area at once: survey --tile 0).
#
#   sh examples/survey-pipeline.sh TERRAIN METHOD AREA BUDGET OUT [PRIOR.ot]
#
# METHOD is a static pattern (lawnmower or zamboni), flown from its first
# waypoint (survey --start X,Y,HEADING from path.csv's first row, its yaw_rad
# in degrees, gives the same run). AREA is XMIN,YMIN,XMAX,YMAX inside the terrain, with room for the
# turns (frames over the turns must lie over the terrain). Writes OUT/path.csv
# (the camera pass as flown), OUT/map.ot and OUT/log.csv: path_m, then
# mesh-eval's summary columns. The same settings as survey's defaults:
# SEED (1), FRAME_SPACING (1 m), UPDATE_PERIOD (10 m), SCORE_EVERY (10 m),
# ALTITUDE (3 m), PIXEL_STEP (4), VOXEL (0.05 m), SAMPLES (200000), R (0.1 m),
# SUPERSEDE (0.5 m: oct-insert --supersede, survey's default).
set -eu
terrain=$1 method=$2 area=$3 budget=$4 out=$5 prior=${6:-}
seed=${SEED:-1} spacing=${FRAME_SPACING:-1} period=${UPDATE_PERIOD:-10} every=${SCORE_EVERY:-10}
altitude=${ALTITUDE:-3} step=${PIXEL_STEP:-4} voxel=${VOXEL:-0.05} samples=${SAMPLES:-200000} r=${R:-0.1}
supersede=${SUPERSEDE:-0.5}
stem=${terrain%.ply}
mkdir -p "$out"

# Plan: the static pattern at the camera's lane spacing (its 60 degree
# footprint at the altitude, less 20 % overlap), as survey plans it.
plan-path -q --pattern "$method" --area "$area" --altitude "$altitude" --swath 60 --overlap 0.2 -R 1.5 \
    --step 0.5 --z 0 -o "$out/pattern.csv"

# The path as flown (the pattern cut at the budget, with a point where each
# update period ends, as survey joins its pieces) and the frame poses on it,
# one every FRAME_SPACING metres, interpolated between waypoints.
awk -F, -v budget="$budget" -v d="$spacing" -v period="$period" -v path="$out/path.csv" -v frames="$out/frames.csv" '
    NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; print > path; print "x_m,y_m,z_m,yaw_rad,s_m" > frames; next }
    { n++; x[n] = $c["x_m"]; y[n] = $c["y_m"]; z[n] = $c["z_m"]; yaw[n] = $c["yaw_rad"]; s[n] = $c["s_m"] }
    END { end = s[n] < budget ? s[n] : budget; b = period
          for (i = 1; i <= n && s[i] < end; i++) {
              for (; b < end && b <= s[i]; b += period) if (b < s[i]) point(b)
              if (i == 1 || s[i] != b - period) printf "%.17g,%.17g,%.17g,%.17g,%.17g\n", x[i], y[i], z[i], yaw[i], s[i] > path }
          for (; b < end; b += period) point(b)
          point(end)
          for (f = 0; f * d <= end + 1e-9; f++) { at(f * d); printf "%.17g,%.17g,0,%.17g,%.17g\n", px, py, pyaw, f * d > frames } }
    function point(t) { at(t); printf "%.17g,%.17g,%.17g,%.17g,%.17g\n", px, py, 0, pyaw, t > path }
    function at(t,   k, u) { for (k = 1; k < n && s[k + 1] <= t + 1e-9; k++) ;
          if (k >= n) { px = x[n]; py = y[n]; pyaw = yaw[n]; return }
          u = (t - s[k]) / (s[k + 1] - s[k]); px = x[k] + u * (x[k + 1] - x[k]); py = y[k] + u * (y[k + 1] - y[k]); pyaw = yaw[k] }
' "$out/pattern.csv"
length=$(tail -n 1 "$out/path.csv" | awk -F, '{ print $5 }')

map=$out/map.ot
if [ -n "$prior" ]; then cp "$prior" "$map"; fi
first=0 flown=0 next_score=$every
# One row a score: path_m, then mesh-eval's summary (empty while the map has
# no surface to reconstruct); the header comes from the first that has one.
: > "$out/rows.csv"
score() {
    : > "$out/row.csv"
    if [ -f "$map" ]; then
        mesh-eval -q "$map" "$stem.ply" --area "$area" --no-icp --samples "$samples" --seed "$seed" \
            --metrics-out "$out/row.csv" 2> /dev/null || : > "$out/row.csv"
    fi
    [ -s "$out/header.csv" ] || head -n 1 "$out/row.csv" > "$out/header.csv"
    printf '%s,%s\n' "$(awk -v f="$1" 'BEGIN { printf "%.15g", f }')" "$(sed -n 2p "$out/row.csv")" >> "$out/rows.csv"
}
: > "$out/header.csv"
score 0
while awk -v f="$flown" -v e="$length" 'BEGIN { exit !(f < e - 1e-9) }'; do
    fly=$(awk -v f="$flown" -v p="$period" -v e="$length" 'BEGIN { t = f + p; if (t > e) t = e; printf "%.17g", t }')
    # This step's frames: s in (flown, fly], and the first frame at 0.
    awk -F, -v a="$flown" -v b="$fly" 'NR == 1 || ($5 + 0 <= b + 1e-9 && ($5 + 0 > a + 1e-9 || $5 + 0 == 0 && a == 0))' \
        "$out/frames.csv" > "$out/step.csv"
    n=$(($(wc -l < "$out/step.csv") - 1))
    if [ "$n" -gt 0 ]; then
        rm -rf "$out/views"
        cam-sim -q "$stem" --path "$out/step.csv" --altitude "$altitude" --fast --pixel-step "$step" --voxel "$voxel" \
            --seed "$seed" --first-view "$first" -o "$out/views"
        if [ -f "$map" ]; then
            oct-insert -q --supersede "$supersede" -m "$map" -o "$map" "$out"/views/*.pcd
        else
            oct-insert -q --supersede "$supersede" -r "$r" -o "$map" "$out"/views/*.pcd
        fi
        first=$((first + n))
    fi
    flown=$fly
    if awk -v f="$flown" -v s="$next_score" 'BEGIN { exit !(f >= s - 1e-9) }'; then
        score "$flown"
        while awk -v f="$flown" -v s="$next_score" 'BEGIN { exit !(s <= f + 1e-9) }'; do next_score=$((next_score + every)); done
    fi
done
tail -n 1 "$out/rows.csv" | awk -F, -v f="$flown" '$1 + 0 != f + 0 { exit 1 }' || score "$flown"
{ sed 's/^/path_m,/' "$out/header.csv"; cat "$out/rows.csv"; } > "$out/log.csv"
rm -rf "$out/views" "$out/step.csv" "$out/row.csv" "$out/rows.csv" "$out/header.csv"
