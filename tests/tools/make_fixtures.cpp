// Writes the small PCD fixtures in tests/data with PCL itself, so that the
// command-line cases read files made by the reference implementation.
// Rebuild and run: cmake --build build --target make_fixtures && build/tests/make_fixtures tests/data
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <iostream>
#include <string>

namespace {

// A rippled 2 x 2 m patch of seafloor around (cx, cy), seen from 3 m above.
pcl::PointCloud<pcl::PointXYZ> patch(float cx, float cy, int n) {
  pcl::PointCloud<pcl::PointXYZ> cloud;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const float x = cx - 1.0f + 2.0f * (i + 0.5f) / n, y = cy - 1.0f + 2.0f * (j + 0.5f) / n;
      cloud.push_back(pcl::PointXYZ(x, y, 0.1f * std::sin(3.0f * x) * std::cos(2.0f * y)));
    }
  cloud.sensor_origin_ = Eigen::Vector4f(cx, cy, 3.0f, 0.0f);
  // Looking down: 180 degrees about x, so camera +z points at the seafloor.
  cloud.sensor_orientation_ = Eigen::Quaternionf(0.0f, 1.0f, 0.0f, 0.0f);
  return cloud;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: make_fixtures OUTPUT_DIR\n";
    return 2;
  }
  const std::string dir = argv[1];
  pcl::PCDWriter writer;
  bool ok = writer.writeBinary(dir + "/patch-a.pcd", patch(0.0f, 0.0f, 40)) == 0;
  ok = ok && writer.writeBinaryCompressed(dir + "/patch-b.pcd", patch(0.8f, 0.3f, 40)) == 0;
  ok = ok && writer.writeASCII(dir + "/patch-c.pcd", patch(-0.5f, 0.6f, 20), 8) == 0;
  return ok ? 0 : 1;
}
