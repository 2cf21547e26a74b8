#!/bin/sh
# How well the sonar prior tells rough ground from smooth, which is what the
# proposed planner ranks frontiers by. For each rugosity window W (1, 2, 4 m)
# over the survey area: the prior's fast rugosity (oct-rugosity, W cells and
# W windows) and the rugosity error of its reconstruction (mesh-eval, as the
# survey scores it) per window, against the true rugosity. Prints per W:
#   spearman_fast_truth   rank correlation of the prior's fast rugosity with the truth's
#   spearman_recon_truth  the same for the prior's reconstructed mesh
#   share_top_truth       share of the prior's squared rugosity error in the roughest
#                         quarter of the windows (by true rugosity): what a planner
#                         that knew the truth could go for
#   share_top_fast        the same quarter chosen by the prior's fast rugosity: what
#                         the proposed planner can go for (0.25: no better than chance)
#   sh examples/experiments/prior-fidelity.sh DIR KIND [TOP]   (after prepare.sh; TOP voxel or subvoxel)
set -eu
. "$(dirname "$0")/params.sh"
dir=$1 kind=$2 top=${3:-voxel}
width=${SIZE%,*} length=${SIZE#*,}
area=0,0,$width,$length
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mesh-eval -q --no-icp --area "$area" --windows 1,2,4 --windows-out "$tmp/windows.csv" \
    --metrics-out "$tmp/metrics.csv" "$dir/prior-$kind.ot" "$dir/terrain-$kind.ply"
echo "window_m,windows,prior_mse,spearman_fast_truth,spearman_recon_truth,share_top_truth,share_top_fast"
for w in 1 2 4; do
    oct-rugosity -q --top "$top" -r "$w" -w "$w" --area "$area" -o "$tmp/fast.csv" "$dir/prior-$kind.ot"
    # One row a window both know: fast, recon, truth, squared error.
    awk -F, -v w="$w" 'NR == FNR { if (FNR > 1 && $6 != "" && $6 != "nan") fast[int($1 / w) SUBSEP int($2 / w)] = $6; next }
        FNR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
        $1 + 0 == w + 0 && $c["recon_rugosity"] != "" && $c["truth_rugosity"] != "" {
            k = $c["column"] SUBSEP $c["row"]; if (!(k in fast)) next
            r = $c["recon_rugosity"]; t = $c["truth_rugosity"]
            printf "%.9g %.9g %.9g %.9g\n", fast[k], r, t, (r - t) * (r - t) }' "$tmp/fast.csv" "$tmp/windows.csv" > "$tmp/rows"
    # Ranks (ties by order: the values are real numbers) of columns 1 to 3.
    for col in 1 2 3; do nl -ba "$tmp/rows" | sort -k$((col + 1)),$((col + 1))g | awk '{ print $1, NR }' | sort -n | cut -d' ' -f2 > "$tmp/rank$col"; done
    paste -d' ' "$tmp/rank1" "$tmp/rank2" "$tmp/rank3" "$tmp/rows" | awk -v w="$w" '
        function pearson(sxy, sx, sy, sxx, syy, n) { return (n * sxy - sx * sy) / sqrt((n * sxx - sx * sx) * (n * syy - sy * sy)) }
        { n++; a = $1; b = $2; t = $3; e[n] = $7; err += $7; rt[n] = t; rf[n] = a
          s1 += a; s2 += b; s3 += t; s11 += a * a; s22 += b * b; s33 += t * t; s13 += a * t; s23 += b * t }
        END { q = int(n / 4)
              for (i = 1; i <= n; i++) { if (rt[i] > n - q) top_t += e[i]; if (rf[i] > n - q) top_f += e[i] }
              printf "%s,%d,%.6f,%.3f,%.3f,%.2f,%.2f\n", w, n, err / n, pearson(s13, s1, s3, s11, s33, n),
                     pearson(s23, s2, s3, s22, s33, n), top_t / err, top_f / err }'
done
