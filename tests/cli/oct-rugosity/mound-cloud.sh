#!/bin/sh
# Writes an ASCII PCD of the rings case of oct-rugosity(1): a smooth mound
# (0.15 m high, 1.5 m wide, true rugosity 1.000 to 1.004) on a 5 % slope over
# 10 x 10 m, seen from 4 m above its centre, one point every STEP metres.
# With NOISE (metres, the depth error's standard deviation) each point is
# jittered inside its STEP square and given depth noise, from a seeded
# Park-Miller generator (the same numbers in every awk).
# usage: mound-cloud.sh STEP [NOISE]
awk -v step="$1" -v noise="${2:-0}" 'BEGIN {
    n = int(10 / step + 0.5); s = 3
    printf "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
    printf "WIDTH %d\nHEIGHT 1\nVIEWPOINT 5 5 4 1 0 0 0\nPOINTS %d\nDATA ascii\n", n * n, n * n
    for (j = 0; j < n; j++) for (i = 0; i < n; i++) {
        u[0] = u[1] = 0.5; e = 0
        if (noise > 0) {
            for (k = 0; k < 5; k++) { s = (16807 * s) % 2147483647; u[k] = s / 2147483647 }
            e = (u[2] + u[3] + u[4] - 1.5) * 2 * noise  # sum of 3 uniforms: sd 0.5
        }
        x = (i + u[0]) * step; y = (j + u[1]) * step
        printf "%.4f %.4f %.4f\n", x, y, 0.013 + 0.05 * x + 0.15 * exp(-((x - 5) ^ 2 + (y - 5) ^ 2) / 4.5) + e
    }
}'
