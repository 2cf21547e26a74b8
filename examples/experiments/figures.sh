#!/bin/sh
# gnuplot figures of the grid, like the paper's figures 8 to 12, into OUT:
#   paths-TERRAIN-SCENARIO.png       start 0's camera pass per method, over the terrain
#   error-TERRAIN-SCENARIO.png       mean mesh error against path length, sd bars over starts
#   rugosity-TERRAIN-SCENARIO.png    rugosity MSE against path length, sd bars over starts
#   sh examples/experiments/figures.sh DIR CURVES.csv OUT
set -eu
here=$(cd "$(dirname "$0")" && pwd)
. "$here/params.sh"
dir=$1 curves=$2 out=$3
case $SUMMARY_METRIC in
    rugosity_site_mse) scope="every window, one not mapped counting as flat" ;;
    *) scope="the windows the map covers" ;;
esac
for kind in $KINDS; do
    # The terrain's height at 0.5 m as x y z rows for the path figures.
    [ -f "$out/dem-$kind.xyz" ] || gdal_translate -q -of XYZ -tr 0.5 0.5 -r average "$dir/terrain-$kind.tif" "$out/dem-$kind.xyz"
    for scenario in $SCENARIOS; do
        label="$kind terrain, $( [ "$scenario" = prior ] && echo 'with the sonar prior' || echo 'no prior')"
        plots_err="" plots_rug="" plots_path=""
        for method in $METHODS; do
            awk -F, -v t="$kind" -v s="$scenario" -v m="$method" 'NR > 1 && $1 == t && $2 == s && $3 == m { print $4, $6, $7, $10, $11 }' \
                "$curves" > "$out/curve-$kind-$scenario-$method.dat"
            if [ -s "$out/curve-$kind-$scenario-$method.dat" ]; then
                plots_err="$plots_err '$out/curve-$kind-$scenario-$method.dat' using 1:2:3 with yerrorlines title '$method',"
                plots_rug="$plots_rug '$out/curve-$kind-$scenario-$method.dat' using 1:4:5 with yerrorlines title '$method',"
            fi
            path=$dir/runs/$kind-$scenario-$method-0/path.csv
            if [ -f "$path" ]; then
                tail -n +2 "$path" | tr ',' ' ' > "$out/path-$kind-$scenario-$method.dat"
                plots_path="$plots_path '$out/path-$kind-$scenario-$method.dat' using 1:2 with lines lw 2 title '$method',"
            fi
        done
        [ -n "$plots_err" ] || continue
        gnuplot <<GP
set terminal pngcairo size 900,600 noenhanced
set datafile missing ''
set grid
set key top right
set xlabel 'camera-pass path length (m)'
set output '$out/error-$kind-$scenario.png'
set title "Mean mesh error (reconstruction to truth) against path length\n$label;\n$(scoring_words); mean and sd over $STARTS starts"
set ylabel 'mean distance to the true mesh (m)'
plot ${plots_err%,}
set output '$out/rugosity-$kind-$scenario.png'
set title "Rugosity error ($SUMMARY_METRIC, ${SUMMARY_WINDOW} m windows) against path length\n$label; $scope;\n$(scoring_words); mean and sd over $STARTS starts"
set ylabel 'rugosity MSE (dimensionless ratio, squared)'
plot ${plots_rug%,}
GP
        [ -n "$plots_path" ] || continue
        w=${SIZE%,*} l=${SIZE#*,}
        gnuplot <<GP
set terminal pngcairo size 700,900 noenhanced
set output '$out/paths-$kind-$scenario.png'
set title "Camera-pass paths from start 0 per method\nover the true seafloor height; $label"
set xlabel 'x (m)'
set ylabel 'y (m)'
set cblabel 'seafloor height (m)'
set size ratio -1
set xrange [0:$w]
set yrange [0:$l]
set palette grey
set key outside bottom horizontal
plot '$out/dem-$kind.xyz' using 1:2:3 with image notitle, ${plots_path%,}
GP
    done
done
