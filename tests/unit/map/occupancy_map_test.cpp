#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/map/occupancy_map.hpp"
#include "scans.hpp"

using namespace auvsurvey;

namespace {
// A flat floor at z = 0 seen from 3 m: a dense grid of returns.
map::OccupancyMap flat_floor(double res, double size = 2.0) {
  map::OccupancyMap m(res);
  std::vector<Eigen::Vector3d> points;
  for (double x = -size / 2; x < size / 2; x += res / 2)
    for (double y = -size / 2; y < size / 2; y += res / 2) points.emplace_back(x, y, 0.01);
  for (int i = 0; i < 3; ++i) m.insert_scan(points, Eigen::Vector3d(0, 0, 3), map::SensorModel::camera());
  return m;
}
}  // namespace

TEST(OccupancyMap, LabelsFollowProbability) {
  const auto m = flat_floor(0.1);
  EXPECT_EQ(m.label(Eigen::Vector3d(0.05, 0.05, 0.05)), map::Label::occupied);
  EXPECT_EQ(m.label(Eigen::Vector3d(0.05, 0.05, 1.5)), map::Label::free);
  EXPECT_EQ(m.label(Eigen::Vector3d(0.05, 0.05, -1.0)), map::Label::unknown);
  EXPECT_FALSE(m.probability(Eigen::Vector3d(0, 0, -1)).has_value());
  // Three hits at 0.7: log-odds 3 * 0.847 -> p = 0.927.
  EXPECT_NEAR(*m.probability(Eigen::Vector3d(0.05, 0.05, 0.05)), 0.927, 0.002);
}

TEST(OccupancyMap, ColumnsReportTheTopSurface) {
  const auto m = flat_floor(0.1);
  const auto grid = m.columns(Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(0.45, 0.45));
  EXPECT_EQ(grid.nx, 10u);
  EXPECT_EQ(grid.ny, 10u);
  EXPECT_NEAR(grid.x0, -0.45, 1e-9);
  for (const auto& cell : grid.cells) {
    EXPECT_NEAR(cell.top_occupied_z, 0.05, 1e-6);
    EXPECT_GT(cell.max_probability, 0.9);
    EXPECT_EQ(cell.occupied_voxels, 1u);
    // Rays to the floor beyond a column cross it above the floor, so every
    // column knows free water too.
    EXPECT_GT(cell.known_voxels, 10u);
  }
  // The column under the sensor is known from the floor up to the sensor (3 m).
  EXPECT_GE(grid.at(4, 4).known_voxels, 29u);
  // Outside the floor: nothing known.
  const auto far = m.columns(Eigen::Vector2d(5, 5), Eigen::Vector2d(5.2, 5.2));
  for (const auto& cell : far.cells) {
    EXPECT_EQ(cell.known_voxels, 0u);
    EXPECT_TRUE(std::isnan(cell.top_occupied_z));
  }
  EXPECT_THROW(m.columns(Eigen::Vector2d(-1e6, -1e6), Eigen::Vector2d(1e6, 1e6)), Error);
}

TEST(OccupancyMap, CastRayFindsTheFloor) {
  const auto m = flat_floor(0.1);
  auto hit = m.cast_ray(Eigen::Vector3d(0.02, 0.03, 2.0), Eigen::Vector3d(0, 0, -1), 10.0);
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->z(), 0.05, 1e-6);
  EXPECT_FALSE(m.cast_ray(Eigen::Vector3d(0.02, 0.03, 2.0), Eigen::Vector3d(0, 0, 1), 10.0).has_value());
}

TEST(OccupancyMap, PointsOutsideTheAddressableCubeAreErrors) {
  map::OccupancyMap m(0.05);
  EXPECT_NEAR(m.addressable_half_extent(), 1638.4, 1e-9);
  std::vector<Eigen::Vector3d> far = {Eigen::Vector3d(500000, 0, 0)};
  EXPECT_THROW(m.insert_scan(far, Eigen::Vector3d(0, 0, 3), map::SensorModel::camera()), Error);
  EXPECT_TRUE(m.empty());
}

TEST(OccupancyMap, FrameOriginIsChosenOnlyForFarData) {
  std::vector<Eigen::Vector3d> near = {Eigen::Vector3d(10, 20, -1)};
  EXPECT_EQ(map::choose_frame_origin(near, Eigen::Vector3d(10, 20, 9), 0.05), Eigen::Vector3d::Zero());
  std::vector<Eigen::Vector3d> utm = {Eigen::Vector3d(500040, 8700151, -4020)};
  EXPECT_EQ(map::choose_frame_origin(utm, Eigen::Vector3d(500048, 8700149, -3980), 0.05),
            Eigen::Vector3d(500000, 8700200, -4000));
}

TEST(OccupancyMap, SensorModelIsValidated) {
  map::SensorModel bad;
  bad.p_hit = 0.4;
  EXPECT_THROW(bad.validate(), UsageError);
  bad = {};
  bad.clamp_min = 0.99;
  EXPECT_THROW(bad.validate(), UsageError);
  bad = {};
  bad.p_miss = std::nan("");
  EXPECT_THROW(bad.validate(), UsageError);
  EXPECT_THROW(map::OccupancyMap(0.0), UsageError);
  EXPECT_THROW(map::OccupancyMap(std::nan("")), UsageError);
}

TEST(OccupancyMap, ColumnsExpandPrunedLeaves) {
  // A map of one solid occupied 0.8 m cube collapses into one pruned leaf;
  // its columns must still each report the cube's top voxel.
  map::OccupancyMap m(0.1);
  std::vector<Eigen::Vector3d> points;
  for (double x = 0.05; x < 0.8; x += 0.1)
    for (double y = 0.05; y < 0.8; y += 0.1)
      for (double z = 0.05; z < 0.8; z += 0.1) points.emplace_back(x, y, z);
  map::SensorModel model = map::SensorModel::camera();
  for (int i = 0; i < 10; ++i) m.insert_scan(points, Eigen::Vector3d(0.45, 0.45, 0.45), model);
  const auto grid = m.columns(Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(0.79, 0.79));
  ASSERT_EQ(grid.cells.size(), 64u);
  for (const auto& cell : grid.cells) EXPECT_NEAR(cell.top_occupied_z, 0.75, 1e-6);
}

TEST(OccupancyMap, ColumnsAtTheCornerOfTheAddressableCube) {
  // One leaf in the last voxel of the cube (insertion stays a voxel inside,
  // a file need not): the map's bounds lie on the cube's face, outside the
  // keys, which crashed OctoMap's bbx iterator in columns() (issue 11).
  for (const unsigned short k : {static_cast<unsigned short>(65535), static_cast<unsigned short>(0)}) {
    octomap::OcTree tree(0.1);
    tree.updateNode(octomap::OcTreeKey(k, k, k), true);
    std::ostringstream data;
    tree.writeData(data);
    const std::string bytes = "# Octomap OcTree file\nid OcTree\nsize " + std::to_string(tree.size()) +
                              "\nres 0.1\ndata\n" + data.str();
    const map::OccupancyMap m = map::read_map_bytes(bytes, "corner.ot");
    Eigen::Vector3d lo, hi;
    m.bounds(lo, hi);
    const auto grid = m.columns(lo.head<2>(), hi.head<2>());
    // The bounds are the leaf's faces, so the box may take in a neighbour
    // column on each axis; exactly one column holds the leaf.
    const double centre = k == 0 ? -3276.75 : 3276.75;
    std::size_t occupied = 0;
    for (std::size_t j = 0; j < grid.ny; ++j)
      for (std::size_t i = 0; i < grid.nx; ++i)
        if (grid.at(i, j).occupied_voxels > 0) {
          ++occupied;
          EXPECT_NEAR(grid.x0 + static_cast<double>(i) * grid.resolution, centre, 1e-9);
          EXPECT_NEAR(grid.at(i, j).top_occupied_z, centre, 1e-3);
          EXPECT_EQ(grid.at(i, j).occupied_voxels, 1u);
        }
    EXPECT_EQ(occupied, 1u);
  }
}
