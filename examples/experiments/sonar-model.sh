#!/bin/sh
# The sonar model against the terrain: the prior's pass (prepare.sh's
# Zamboni at 10 m through sonar2oct, the same track and seed) flown once a
# variant of how a sounding is formed and inserted, FOOTPRINTS x DETECTIONS
# (sonar2oct --footprint, --detection), and each prior measured: its top
# surface against the true heights (sonar2oct --compare: the top occupied
# voxel's centre, and the sub-voxel top), then prior-fidelity.sh's figures.
# Writes DIR/sonar-model-KIND-heights.csv and DIR/sonar-model-KIND-fidelity.csv
# and prints both.
#   sh examples/experiments/sonar-model.sh DIR KIND   (after prepare.sh)
set -eu
. "$(dirname "$0")/params.sh"
dir=$1 kind=$2
: "${FOOTPRINTS:=cone axis}" "${DETECTIONS:=mean auto phase}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
heights=$dir/sonar-model-$kind-heights.csv fidelity=$dir/sonar-model-$kind-fidelity.csv
echo "footprint,detection,columns,voxel_compared,voxel_mean_abs_m,voxel_p95_m,voxel_bias_m,subvoxel_compared,subvoxel_mean_abs_m,subvoxel_p95_m,subvoxel_bias_m" > "$tmp/heights"
: > "$tmp/fidelity"
for f in $FOOTPRINTS; do
    for d in $DETECTIONS; do
        sonar2oct -t "$dir/terrain-$kind" -r "$RESOLUTION" --ping-rate 10 --footprint "$f" --detection "$d" \
            --compare -o "$tmp/prior.ot" "$dir/zamboni-$kind.csv" 2> "$tmp/log"
        # "... over N of M columns: mean |dz| A m, 95% B m, max C m, bias D m", voxel then sub-voxel.
        awk -v f="$f" -v d="$d" '/top surface vs terrain/ {
                sub(/.* over /, ""); gsub(/ of |columns: mean \|dz\| | m, 95% | m, max | m, bias | m$/, " ")
                split($0, v, " "); n++; c[n] = v[1]; m[n] = v[3]; p[n] = v[4]; b[n] = v[6]; cols = v[2] }
            END { printf "%s,%s,%s,%s,%s,%s,%s,%s,%s,%s,%s\n", f, d, cols, c[1], m[1], p[1], b[1], c[2], m[2], p[2], b[2] }' \
            "$tmp/log" >> "$tmp/heights"
        sh "$(dirname "$0")/prior-fidelity.sh" "$dir" "$kind" "$tmp/prior.ot" |
            awk -v f="$f" -v d="$d" 'NR == 1 { h = "footprint,detection," $0; next } { print f "," d "," $0 } END { print h > "/dev/stderr" }' \
            >> "$tmp/fidelity" 2> "$tmp/header"
    done
done
cp "$tmp/heights" "$heights"
cat "$tmp/header" "$tmp/fidelity" > "$fidelity"
cat "$heights" "$fidelity"
