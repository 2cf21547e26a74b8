# Makes the valid companions the replay commands need (commands.sh), in the
# current folder: a small terrain t.* (and dt.*, whose .tif each run replaces),
# its mesh truth.ply, a path, a depth cloud of it and a map; or the stereo
# fixtures. usage: sh companions.sh FORMAT TOOL (PATH holds the tools, DATA the fixtures)
set -e
case "$1" in
    soundings|gsf|mblist|imagelist) exit 0 ;;
    calibration|image|pairs)
        cp "$DATA/stereo-small/left.png" "$DATA/stereo-small/right.png" "$DATA/stereo-small/calibration.yml" .
        exit 0 ;;
esac
terrain-make -q -k uneven --size 4,4 -r 0.05 --mesh-resolution 0.1 --texture-resolution 0.02 --seed 1 -o t
for e in ply tif png; do cp "t.$e" "dt.$e"; done
cp t.ply truth.ply
printf 'x_m,y_m,z_m,yaw_rad\n2,2,0,0\n' >path.csv
cam-sim -q t --fast --path path.csv --width 64 --height 48 -o cloud.pcd
oct-insert -q -r 0.1 cloud.pcd -o map.ot
