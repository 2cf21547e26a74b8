#!/bin/sh
# Writes an ASCII PCD of an analytic seafloor, one point every STEP metres over
# [X0, X1) x [Y0, Y1), seen from 3 m above its centre (VIEWPOINT):
#   flat   z = 0.013
#   tilt   z = 0.013 + 0.3 x
#   bumps  z = 0.1 (x/X1) sin(2 pi x / 0.8) sin(2 pi y / 0.6): rough to the east
# usage: surface-cloud.sh KIND X0 Y0 X1 Y1 STEP
awk -v kind="$1" -v x0="$2" -v y0="$3" -v x1="$4" -v y1="$5" -v step="$6" 'BEGIN {
    pi = 3.141592653589793
    nx = int((x1 - x0) / step + 0.5); ny = int((y1 - y0) / step + 0.5)
    printf "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
    printf "WIDTH %d\nHEIGHT 1\nVIEWPOINT %.3f %.3f 3 1 0 0 0\nPOINTS %d\nDATA ascii\n", nx * ny, (x0 + x1) / 2, (y0 + y1) / 2, nx * ny
    for (j = 0; j < ny; j++) for (i = 0; i < nx; i++) {
        x = x0 + (i + 0.5) * step; y = y0 + (j + 0.5) * step
        if (kind == "flat") z = 0.013
        else if (kind == "tilt") z = 0.013 + 0.3 * x
        else z = 0.1 * (x / x1) * sin(2 * pi * x / 0.8) * sin(2 * pi * y / 0.6)
        printf "%.4f %.4f %.4f\n", x, y, z
    }
}'
