// PCL's own warnings reach the user as ours (core/stderr_warnings.hpp). A real
// case: VoxelGrid counts its voxels in float, so a cloud whose extent our
// double check finds just under 2^31 voxels overflows in PCL, which prints
// "Leaf size is too small" and returns the cloud unfiltered.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "auvsurvey/core/warning.hpp"
#include "auvsurvey/sensors/stereo.hpp"

using namespace auvsurvey;

TEST(PclWarnings, VoxelGridOverflowIsAWarningNamedAfterTheCloud) {
  std::vector<std::string> got;
  const WarningFn previous = set_warning_handler([&](const std::string& m) { got.push_back(m); });
  io::PointCloud cloud;
  // 2147.48364 m of 1 um voxels: 2147483641 by our count, 2^31 + 1 in PCL's float.
  cloud.points = {{0.0, 0.0, 0.0}, {1e-7, 0.0, 0.0}, {2147.48364, 0.0, 0.0}};
  const io::PointCloud out = sensors::voxel_downsample(cloud, 1e-6, "view 7");
  set_warning_handler(previous);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].rfind("view 7: [pcl::VoxelGrid::applyFilter] Leaf size is too small", 0), 0u) << got[0];
  // What the warning says: the first two points share a voxel, yet PCL kept all three.
  EXPECT_EQ(out.points.size(), 3u);
}
