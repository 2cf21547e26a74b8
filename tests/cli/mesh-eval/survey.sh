# Sourced by the cases: a 4 x 4 m analytic seafloor, z = 0.3 sin(1.5 x) cos(1.2 y),
# as a ground-truth mesh (truth.off, 0.1 m grid over -0.5..4.5 m), one
# downward scan of it (cloud.pcd, a point every 0.05 m, seen from 3 m above
# the centre) and that scan inserted into a 0.1 m map (map.ot).
awk 'BEGIN {
  n = 50; c = 0.1; x0 = -0.5
  print "OFF"; print (n + 1) * (n + 1), 2 * n * n, 0
  for (j = 0; j <= n; j++) for (i = 0; i <= n; i++) {
    x = x0 + i * c; y = x0 + j * c
    printf "%.6f %.6f %.9f\n", x, y, 0.3 * sin(1.5 * x) * cos(1.2 * y)
  }
  for (j = 0; j < n; j++) for (i = 0; i < n; i++) {
    a = j * (n + 1) + i
    print 3, a, a + 1, a + n + 2; print 3, a, a + n + 2, a + n + 1
  }
}' > truth.off
awk 'BEGIN {
  n = 80; s = 0.05
  print "VERSION .7"; print "FIELDS x y z"; print "SIZE 4 4 4"; print "TYPE F F F"; print "COUNT 1 1 1"
  print "WIDTH", n * n; print "HEIGHT 1"; print "VIEWPOINT 2 2 3 1 0 0 0"; print "POINTS", n * n; print "DATA ascii"
  for (j = 0; j < n; j++) for (i = 0; i < n; i++) {
    x = (i + 0.5) * s; y = (j + 0.5) * s
    printf "%.5f %.5f %.6f\n", x, y, 0.3 * sin(1.5 * x) * cos(1.2 * y)
  }
}' > cloud.pcd
oct-insert -q -r 0.1 -o map.ot cloud.pcd
# column NAME FILE: the value of a summary column in a CSV header + row file.
column() {
  awk -F, -v name="$1" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == name) k = i } NR == 2 { print $k }' "$2"
}
