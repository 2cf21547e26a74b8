#!/bin/sh
# What the camera pass does to the rugosity error where it looks, and so the
# lowest error any path could reach: a static pattern (default zamboni) flies
# the same path with and without the prior, so its two maps hold the same
# camera data. Over the 1 m windows the camera-only map covers, for the
# prior, the camera-only map and the fused one (prior + camera): windows,
# mean true rugosity, bias (mean map - truth) and MSE, for smooth windows
# (true rugosity <= ROUGH), rough ones and all; then the fused map's MSE over
# the prior's there ("fused_vs_prior": what full coverage at this quality
# would reach) and over the windows the camera did not cover.
#   sh examples/experiments/fusion-fidelity.sh DIR KIND [METHOD [START [ROUGH]]]
# (after the grid's runs of METHOD from START in both scenarios)
set -eu
. "$(dirname "$0")/params.sh"
dir=$1 kind=$2 method=${3:-zamboni} start=${4:-0} rough=${5:-1.05}
width=${SIZE%,*} length=${SIZE#*,}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for m in prior:$dir/prior-$kind.ot camera:$dir/runs/$kind-no-prior-$method-$start/map.ot \
         fused:$dir/runs/$kind-prior-$method-$start/map.ot; do
    [ -f "${m#*:}" ] || { echo "fusion-fidelity: no ${m#*:} (run the grid first)" >&2; exit 1; }
    mesh-eval -q --no-icp --recon "$RECON" --score-top "$SCORE_TOP" --area "0,0,$width,$length" --windows 1 --samples "$SAMPLES" --seed "$SCORE_SEED" \
        --windows-out "$tmp/${m%%:*}.csv" "${m#*:}" "$dir/terrain-$kind.ply" > /dev/null
done
echo "windows,class,count,truth_mean,prior_bias,prior_mse,camera_bias,camera_mse,fused_bias,fused_mse,fused_vs_prior"
# A window counts where both surfaces cover mesh-eval's --min-coverage of it,
# to within 1e-9, as mesh-eval counts it.
awk -F, -v rough="$rough" -v min_coverage=0.95 '
    function covered(x) { return x >= min_coverage - 1e-9 }
    FNR == 1 { f++; for (i = 1; i <= NF; i++) c[f, $i] = i; next }
    { k = $c[f, "column"] "," $c[f, "row"]; t[k] = $c[f, "truth_rugosity"]; tc[k] = $c[f, "truth_coverage"]
      if (covered($c[f, "recon_coverage"]) && $c[f, "recon_rugosity"] != "") e[f, k] = $c[f, "recon_rugosity"] }
    function add(g, k, j) { d = e[j, k] - t[k]; s[g, j] += d; q[g, j] += d * d }
    function row(w, g, j) { if (!n[g]) return
        printf "%s,%s,%d,%.4f", w, substr(g, 2), n[g], tr[g] / n[g]
        for (j = 1; j <= 3; j++) printf (j == 2 && w != "seen" ? ",," : ",%+.4f,%.6f"), s[g, j] / n[g], q[g, j] / n[g]
        printf ",%.3f\n", q[g, 3] / q[g, 1] }
    END { for (k in t) { if (!covered(tc[k]) || !((1, k) in e) || !((3, k) in e)) continue
            w = (2, k) in e ? "s" : "u"; cls = t[k] > rough ? "rough" : "smooth"
            for (gi = 1; gi <= 2; gi++) { g = w (gi == 1 ? cls : "all"); n[g]++; tr[g] += t[k]
                add(g, k, 1); add(g, k, 3); if (w == "s") add(g, k, 2) } }
          row("seen", "ssmooth"); row("seen", "srough"); row("seen", "sall")
          row("unseen", "usmooth"); row("unseen", "urough"); row("unseen", "uall") }' \
    "$tmp/prior.csv" "$tmp/camera.csv" "$tmp/fused.csv"
