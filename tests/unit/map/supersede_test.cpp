// Camera evidence superseding a coarser prior (InsertOptions::supersede_m):
// in a column the camera sees for the first time, what the map knew near the
// surface is forgotten before the camera's scan goes in.
#include <gtest/gtest.h>

#include <cmath>

#include "auvsurvey/io/pcd.hpp"
#include "auvsurvey/map/insert.hpp"
#include "auvsurvey/map/occupancy_map.hpp"

using namespace auvsurvey;

namespace {

// Returns on the plane z = 0 (a grid of points 2 cm apart) from a camera 3 m above.
io::PointCloud flat_view(double cx, double cy, double half) {
  io::PointCloud cloud;
  for (double x = cx - half; x <= cx + half + 1e-9; x += 0.02)
    for (double y = cy - half; y <= cy + half + 1e-9; y += 0.02) cloud.points.emplace_back(x, y, 0.01);
  cloud.has_viewpoint = true;
  cloud.viewpoint_position = Eigen::Vector3d(cx, cy, 3.0);
  return cloud;
}

// A prior that puts the surface a voxel too low: hits at z = -0.09 (the voxel
// under the true one), many times, from far above, as a sonar would.
map::OccupancyMap low_prior() {
  map::OccupancyMap m(0.1);
  std::vector<Eigen::Vector3d> points;
  for (double x = -1.0; x <= 1.0 + 1e-9; x += 0.05)
    for (double y = -1.0; y <= 1.0 + 1e-9; y += 0.05) points.emplace_back(x, y, -0.09);
  for (int i = 0; i < 30; ++i) m.insert_scan(points, Eigen::Vector3d(0.0, 0.0, 10.0), map::SensorModel::sonar());
  return m;
}

bool occupied(const map::OccupancyMap& m, double x, double y, double z) {
  const auto p = m.probability(Eigen::Vector3d(x, y, z));
  return p && *p > 0.5;
}

}  // namespace

TEST(Forget, KnownVoxelsGoToEvenOddsUnknownStayUnknown) {
  map::OccupancyMap m = low_prior();
  const std::uint64_t before = m.version();
  ASSERT_TRUE(occupied(m, 0.05, 0.05, -0.05));
  m.forget({Eigen::Vector3d(0.05, 0.05, -0.05), Eigen::Vector3d(0.05, 0.05, -5.0)});
  EXPECT_GT(m.version(), before);
  EXPECT_EQ(m.probability(Eigen::Vector3d(0.05, 0.05, -0.05)).value_or(-1.0), 0.5);
  EXPECT_FALSE(m.probability(Eigen::Vector3d(0.05, 0.05, -5.0)).has_value());
  EXPECT_TRUE(occupied(m, 0.15, 0.05, -0.05));  // only the voxels named
  EXPECT_FALSE(m.changed_since(before).empty());
}

TEST(Supersede, TheCameraReplacesTheLowPriorWhereItLooks) {
  const io::PointCloud view = flat_view(0.0, 0.0, 0.5);
  map::InsertReport report;

  map::OccupancyMap stock = low_prior();
  map::InsertOptions plain;
  map::insert_cloud(stock, view, "view", plain, report);
  // The prior's voxel under the surface stays occupied: no camera ray reaches it.
  EXPECT_TRUE(occupied(stock, 0.05, 0.05, -0.05));

  map::OccupancyMap fused = low_prior();
  map::InsertOptions supersede;
  supersede.supersede_m = 0.3;
  map::insert_cloud(fused, view, "view", supersede, report);
  EXPECT_FALSE(occupied(fused, 0.05, 0.05, -0.05));
  EXPECT_TRUE(occupied(fused, 0.05, 0.05, 0.05));
  // Where the camera did not look, the prior stands.
  EXPECT_TRUE(occupied(fused, 0.85, 0.85, -0.05));

  // The camera alone gives the same column where it looked.
  map::OccupancyMap camera(0.1);
  map::insert_cloud(camera, view, "view", plain, report);
  for (double z = -0.45; z < 0.5; z += 0.1)
    EXPECT_EQ(occupied(fused, 0.05, 0.05, z), occupied(camera, 0.05, 0.05, z)) << z;

  // A second view over the same columns forgets nothing: the camera's own
  // evidence there accumulates as stock OctoMap's update does.
  map::insert_cloud(fused, view, "view", supersede, report);
  map::OccupancyMap then_plain = low_prior();
  map::insert_cloud(then_plain, view, "view", supersede, report);
  map::insert_cloud(then_plain, view, "view", plain, report);
  for (double z = -0.45; z < 0.5; z += 0.1)
    EXPECT_EQ(fused.probability(Eigen::Vector3d(0.05, 0.05, z)), then_plain.probability(Eigen::Vector3d(0.05, 0.05, z)))
        << z;
}

// Where in its voxels the prior's hits fell goes with the prior's evidence:
// the sonar put the surface near the top of voxel (0, 0, 0), the camera near
// its bottom, and after superseding the sub-voxel surface is the camera's
// alone, as a camera-only map has it (not a mean of both sensors' hits).
TEST(Supersede, TheCamerasSubvoxelHeightsReplaceThePriors) {
  map::OccupancyMap fused(0.1);
  std::vector<Eigen::Vector3d> sonar;
  for (double x = -1.0; x <= 1.0 + 1e-9; x += 0.05)
    for (double y = -1.0; y <= 1.0 + 1e-9; y += 0.05) sonar.emplace_back(x, y, 0.09);
  for (int i = 0; i < 30; ++i) fused.insert_scan(sonar, Eigen::Vector3d(0.0, 0.0, 10.0), map::SensorModel::sonar());
  const std::size_t prior_heights = fused.surface_heights().size();

  const io::PointCloud view = flat_view(0.0, 0.0, 0.5);  // hits at z = 0.01
  map::InsertReport report;
  map::InsertOptions supersede;
  supersede.supersede_m = 0.3;
  map::insert_cloud(fused, view, "view", supersede, report);
  map::OccupancyMap camera(0.1);
  map::insert_cloud(camera, view, "view", map::InsertOptions{}, report);

  const map::ColumnGrid f = fused.columns({0.0, 0.0}, {0.09, 0.09});
  const map::ColumnGrid c = camera.columns({0.0, 0.0}, {0.09, 0.09});
  EXPECT_NEAR(f.at(0, 0).top_hit_z, 0.01, 1e-6);
  EXPECT_EQ(f.at(0, 0).top_hit_z, c.at(0, 0).top_hit_z);
  // Where the camera did not look, the sonar's heights stay.
  EXPECT_NEAR(fused.columns({0.9, 0.9}, {0.99, 0.99}).at(0, 0).top_hit_z, 0.09, 1e-6);
  EXPECT_LT(fused.surface_heights().size(), prior_heights + camera.surface_heights().size());
}

TEST(Forget, ForgetsWhereTheHitsFellInsideTheVoxel) {
  map::OccupancyMap m(0.1);
  m.insert_scan({{0.05, 0.05, 0.02}, {0.15, 0.05, 0.03}}, Eigen::Vector3d(0.1, 0.05, 3.0), map::SensorModel::sonar());
  ASSERT_EQ(m.surface_heights().size(), 2u);
  m.forget({Eigen::Vector3d(0.05, 0.05, 0.05)});
  EXPECT_EQ(m.surface_heights().size(), 1u);
  double offsets = 0.0;
  EXPECT_EQ(m.surface_heights().hits(map::SurfaceHeights::voxel(32768, 32768, 32768), offsets), 0u);
}
