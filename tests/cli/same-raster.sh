#!/bin/sh
# Exits 0 when two rasters hold the same cells (bit for bit, every band),
# size, georeferencing, CRS, band names, units and nodata: everything but
# the file's metadata, where each GeoTIFF records the command that made it
# (auvsurvey-formats(5)), so a DEM re-imported by another command, or a
# file written under another name beside another output, is the same raster
# in other bytes. usage: sh same-raster.sh A B
set -eu
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for side in 1 2; do
    eval "in=\${$side}"
    gdal_translate -q -of ENVI "$in" "$work/$side.bin"
    # The listing without its metadata and file names.
    gdalinfo -nomd "$in" | sed '/^Files:/d; /^       /d' > "$work/$side.info"
done
cmp -s "$work/1.bin" "$work/2.bin" || { echo "same-raster.sh: $1 and $2 hold other cells" >&2; exit 1; }
cmp -s "$work/1.info" "$work/2.info" || { echo "same-raster.sh: $1 and $2 differ:" >&2; diff "$work/1.info" "$work/2.info" >&2; exit 1; }
