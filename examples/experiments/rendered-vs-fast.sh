#!/bin/sh
# The rendered stereo chain against the fast camera on the same paths:
# survey --camera rendered and --camera fast fly one lawnmower (16 x 16 m
# uneven and even terrains of seed 4, start 2,2, BUDGET metres, a log row
# every 10 m, heightfield scoring), without and with the sonar prior, scored
# by the sub-voxel top (the grid's) and, on the uneven terrain without the
# prior, by the voxel top too. Writes DIR/rendered-vs-fast.csv (per log row:
# site and mapped-window 1 m rugosity MSE, mesh error, observed area, failed
# frames, each chain and the ratio rendered / fast), DIR/sand-bias.csv (the
# final maps' 1 m rugosity bias, map minus truth, over the windows whose
# truth is at most 1.05, both tops) and DIR/times.csv (seconds a frame).
#   sh examples/experiments/rendered-vs-fast.sh DIR [BUDGET]
set -eu
dir=$1 budget=${2:-60}
mkdir -p "$dir/runs"
for kind in uneven even; do
    [ -e "$dir/$kind.ply" ] || terrain-make -q -k "$kind" --size 16,16 --seed 4 -o "$dir/$kind"
done
runs=""
for kind in uneven even; do
    for scenario in no-prior prior; do
        for top in subvoxel voxel; do
            [ "$top" = voxel ] && [ "$kind-$scenario" != uneven-no-prior ] && continue
            flag=""; [ "$scenario" = no-prior ] && flag=--no-prior
            for camera in fast rendered; do
                run=$kind-$scenario-$top-$camera
                survey -q "$dir/$kind" --method lawnmower $flag --start 2,2 --budget "$budget" --score-every 10 \
                    --recon heightfield --score-top "$top" --camera "$camera" --log "$dir/runs/$run.csv" \
                    -o "$dir/runs/$run.ot"
            done
            runs="$runs $kind-$scenario-$top"
        done
    done
done
# One row a log row: both chains side by side.
echo "terrain,scenario,top,path_m,site_mse_fast,site_mse_rendered,site_ratio,window_mse_fast,window_mse_rendered,window_ratio,mesh_error_fast_m,mesh_error_rendered_m,mesh_ratio,observed_fast_m2,observed_rendered_m2,failed_frames" \
    > "$dir/rendered-vs-fast.csv"
for r in $runs; do
    paste -d, "$dir/runs/$r-fast.csv" "$dir/runs/$r-rendered.csv" | awk -F, -v r="$r" '
        NR == 1 { n = NF / 2; for (i = 1; i <= n; i++) c[$i] = i; split(r, k, "-"); next }
        function ratio(a, b) { return a > 0 ? sprintf("%.3f", b / a) : "" }
        { s = c["rugosity_site_mse_1m"]; w = c["rugosity_mse_1m"]; m = c["to_truth_mean_m"]; o = c["observed_area_m2"]
          scen = k[2] == "no" ? "no-prior" : k[2]; top = k[2] == "no" ? k[4] : k[3]
          print k[1] "," scen "," top "," $1 "," $s "," $(s + n) "," ratio($s, $(s + n)) "," $w "," $(w + n) "," \
              ratio($w, $(w + n)) "," $m "," $(m + n) "," ratio($m, $(m + n)) "," $o "," $(o + n) "," $(c["failed_frames"] + n) }' \
        >> "$dir/rendered-vs-fast.csv"
done
# The final maps' bias on sand windows, by both tops.
echo "terrain,scenario,camera,top,sand_windows,sand_bias,sand_mse,reef_windows,reef_bias" > "$dir/sand-bias.csv"
for kind in uneven even; do
    for scenario in no-prior prior; do
        for camera in fast rendered; do
            for top in subvoxel voxel; do
                mesh-eval -q "$dir/runs/$kind-$scenario-subvoxel-$camera.ot" "$dir/$kind.ply" --recon heightfield \
                    --score-top "$top" --no-icp --windows 1 --windows-out "$dir/windows.csv" --metrics-out /dev/null
                awk -F, -v id="$kind,$scenario,$camera,$top" '
                    NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
                    $c["recon_coverage"] >= 0.5 && $c["truth_coverage"] >= 0.5 {
                        e = $c["recon_rugosity"] - $c["truth_rugosity"]
                        if ($c["truth_rugosity"] <= 1.05) { ns++; bs += e; ss += e * e } else { nr++; br += e } }
                    END { printf "%s,%d,%.4f,%.5f,%d,%.4f\n", id, ns, ns ? bs / ns : 0, ns ? ss / ns : 0, nr, nr ? br / nr : 0 }' \
                    "$dir/windows.csv" >> "$dir/sand-bias.csv"
            done
        done
    done
done
rm -f "$dir/windows.csv"
echo "run,frames,sense_s_per_frame,insert_s_per_frame,wall_s" > "$dir/times.csv"
for f in "$dir"/runs/*.csv; do
    awk -F, -v r="$(basename "$f" .csv)" 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
        { s += $c["sense_s"]; t += $c["insert_s"]; n = $c["frames"]; w = $c["wall_s"] }
        END { printf "%s,%d,%.3f,%.3f,%.1f\n", r, n, n ? s / n : 0, n ? t / n : 0, w }' "$f" >> "$dir/times.csv"
done
cat "$dir/rendered-vs-fast.csv" "$dir/sand-bias.csv" "$dir/times.csv"
