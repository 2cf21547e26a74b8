# Sourced by replay.sh: the command each reader of a format runs on input $1,
# writing outputs named old* that a failed run must leave as they were.
# Companions (t.*, truth.ply, cloud.pcd, map.ot, ...) come from companions.sh.
# Options keep each run to a second or so (few rays, few samples), so that the
# 10 s limit catches what an input does, not the default workload.
run_tool() {
    in=$1
    case "$format/$tool" in
        ot/oct-rugosity) oct-rugosity "$in" -o old.csv ;;
        ot/oct-infogain) oct-infogain "$in" --stride 32 --grid-step 1 -o old.csv ;;
        ot/mesh-eval) mesh-eval "$in" truth.ply --samples 2000 --windows 1 -o old.ply --metrics-out old.csv ;;
        ot/oct-insert) oct-insert -m "$in" cloud.pcd -o old.ot ;;
        pcd/oct-insert) oct-insert -r 0.1 "$in" -o old.ot ;;
        pcd/mesh-eval) mesh-eval "$in" truth.ply --samples 2000 --windows 1 -o old.ply --metrics-out old.csv ;;
        pcd/cam-sim) cam-sim t --score "$in" >score.csv ;;  # stdout: the shell, not the tool, truncates it
        mesh/mesh-eval) mesh-eval cloud.pcd "$in" --samples 2000 --windows 1 -o old.ply --metrics-out old.csv ;;
        mesh/terrain-make) terrain-make "$in" -r 0.1 -o old ;;
        dem/terrain-make) terrain-make "$in" -o old ;;
        dem/cam-sim) cp "$in" dt.tif && cam-sim dt --fast --path path.csv --width 64 --height 48 -o old.pcd ;;
        poses/cam-sim) cam-sim t --fast --poses "$in" --width 64 --height 48 -o oldviews ;;
        poses/oct-infogain) oct-infogain map.ot --stride 32 --poses "$in" -o old.csv ;;
        path/cam-sim) cam-sim t --fast --path "$in" --width 64 --height 48 -o oldviews ;;
        path/oct-rugosity) oct-rugosity map.ot --path "$in" -o old.png ;;
        soundings/sonar2oct) sonar2oct "$in" -r 0.5 -o old.ot ;;
        gsf/sonar2oct) sonar2oct "$in" -r 10 --max-range 0 -o old.ot ;;
        mblist/sonar2oct) sonar2oct "$in" -r 10 --max-range 0 -o old.ot ;;
        polygon/oct-rugosity) oct-rugosity map.ot --area-file "$in" -o old.csv ;;
        calibration/stereo2cloud) stereo2cloud left.png right.png -c "$in" --rectified -o old.pcd ;;
        image/stereo2cloud) stereo2cloud "$in" right.png -c calibration.yml --rectified -o old.pcd ;;
        pairs/stereo2cloud) stereo2cloud --pairs "$in" -c calibration.yml --rectified -o oldviews ;;
        imagelist/stereo-calib) stereo-calib -l "$in" --square-size 0.02 -o old.yml ;;
        *) echo "replay.sh: no command for $format/$tool" >&2; return 125 ;;
    esac
}

