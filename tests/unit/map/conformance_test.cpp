// OccupancyMap's insertion against stock octomap::OcTree::insertPointCloud on
// the same scans: every leaf must carry the same log-odds. This guards any
// faster insertion engine that replaces the octree's own.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include "auvsurvey/map/occupancy_map.hpp"
#include "scans.hpp"

#include <random>

using namespace auvsurvey;

namespace {

void expect_same_leaves(const octomap::OcTree& ours, const octomap::OcTree& stock) {
  ASSERT_EQ(ours.size(), stock.size());
  ASSERT_EQ(ours.getNumLeafNodes(), stock.getNumLeafNodes());
  std::size_t compared = 0;
  for (auto it = stock.begin_leafs(), end = stock.end_leafs(); it != end; ++it) {
    const octomap::OcTreeNode* node = ours.search(it.getKey(), it.getDepth());
    ASSERT_NE(node, nullptr);
    ASSERT_EQ(node->getLogOdds(), it->getLogOdds());
    ++compared;
  }
  EXPECT_GT(compared, 1000u);
}

octomap::Pointcloud to_octomap(const std::vector<Eigen::Vector3d>& points) {
  octomap::Pointcloud cloud;
  for (const auto& p : points) cloud.push_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
  return cloud;
}

}  // namespace

class Conformance : public ::testing::TestWithParam<double> {};

TEST_P(Conformance, MultibeamPingsMatchStockOctoMap) {
  const double res = GetParam();
  const map::SensorModel model = map::SensorModel::sonar();
  map::OccupancyMap ours(res);
  octomap::OcTree stock(res);
  stock.setProbHit(model.p_hit);
  stock.setProbMiss(model.p_miss);
  stock.setClampingThresMin(model.clamp_min);
  stock.setClampingThresMax(model.clamp_max);
  for (int ping = 0; ping < 20; ++ping) {
    auto scan = synthetic::multibeam_ping(0.0, 0.5 * ping, 10.0, 300);
    ours.insert_scan(scan.points, scan.origin, model);
    const Eigen::Vector3d& o = scan.origin;
    stock.insertPointCloud(to_octomap(scan.points), octomap::point3d(o.x(), o.y(), o.z()), model.max_range);
  }
  expect_same_leaves(ours.octree(), stock);
}

TEST_P(Conformance, StereoViewsMatchStockOctoMap) {
  const double res = GetParam();
  const map::SensorModel model = map::SensorModel::camera();
  map::OccupancyMap ours(res);
  octomap::OcTree stock(res);
  for (int view = 0; view < 4; ++view) {
    auto scan = synthetic::stereo_view(0.8 * view, 0.0, 3.0, 96, 72, view + 1);
    ours.insert_scan(scan.points, scan.origin, model);
    const Eigen::Vector3d& o = scan.origin;
    stock.insertPointCloud(to_octomap(scan.points), octomap::point3d(o.x(), o.y(), o.z()), model.max_range);
  }
  expect_same_leaves(ours.octree(), stock);
}

INSTANTIATE_TEST_SUITE_P(Resolutions, Conformance, ::testing::Values(0.1, 0.05));

TEST(Conformance, ShiftedFrameGivesTheSameTreeAsALocalOne) {
  // Georeferenced data in a local frame: the octree holds exactly what a map
  // of the same data around zero holds.
  const Eigen::Vector3d offset(500000.0, 8700000.0, -4000.0);
  map::MapFrame frame;
  frame.origin = offset;
  map::OccupancyMap local(0.1), geo(0.1, frame);
  for (int ping = 0; ping < 5; ++ping) {
    auto scan = synthetic::multibeam_ping(0.0, 0.5 * ping, 10.0, 200);
    local.insert_scan(scan.points, scan.origin, map::SensorModel::sonar());
    for (auto& p : scan.points) p += offset;
    geo.insert_scan(scan.points, scan.origin + offset, map::SensorModel::sonar());
  }
  expect_same_leaves(geo.octree(), local.octree());
}

// The engine walks rays in its own loop (a copy of computeRayKeys' arithmetic
// over a byte box). Rays that stress it: ends on voxel faces, edges and
// corners, rays along an axis or a diagonal, rays up and sideways, points in
// the sensor's own voxel, ends cut at max range, and a wide random scatter.
TEST_P(Conformance, AwkwardRaysMatchStockOctoMap) {
  const double res = GetParam();
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> cell(-12, 12);
  map::SensorModel model = map::SensorModel::sonar();
  model.max_range = 3.0;
  map::OccupancyMap ours(res);
  octomap::OcTree stock(res);
  stock.setProbHit(model.p_hit);
  stock.setProbMiss(model.p_miss);
  stock.setClampingThresMin(model.clamp_min);
  stock.setClampingThresMax(model.clamp_max);
  for (int scan = 0; scan < 12; ++scan) {
    // Origins on a face, an edge, a corner, and anywhere.
    Eigen::Vector3d origin(res * (scan % 4 == 0 ? 3 : 3.37), res * (scan % 4 <= 1 ? -2 : 1.61),
                           res * (scan % 4 <= 2 ? 6 : 5.5) + 0.01 * scan);
    std::vector<Eigen::Vector3d> points;
    // The last scans spread too wide for the engine's byte box: the walk of
    // rays it falls back on must agree too.
    const double spread = scan >= 10 ? 5.0 : 1.5;
    for (int i = 0; i < 3000; ++i) {
      const int kind = i % 5;
      Eigen::Vector3d p;
      if (kind == 0) p = Eigen::Vector3d(cell(rng), cell(rng), cell(rng) / 4) * res;  // corners of voxels
      else if (kind == 1) p = Eigen::Vector3d(cell(rng) * res, u(rng), u(rng));  // on x faces
      else if (kind == 2) p = origin + Eigen::Vector3d(i % 3 == 0, i % 3 == 1, i % 3 == 2) * (u(rng) * spread);  // axes
      else if (kind == 3) p = origin + Eigen::Vector3d(1, i % 2 ? 1 : -1, -1) * (u(rng) * spread);  // diagonals
      else p = origin + Eigen::Vector3d(u(rng), u(rng), u(rng)) * (i % 10 == 4 ? 0.3 * res : spread);
      points.push_back(p);
    }
    ours.insert_scan(points, origin, model);
    stock.insertPointCloud(to_octomap(points), octomap::point3d(origin.x(), origin.y(), origin.z()), model.max_range);
  }
  expect_same_leaves(ours.octree(), stock);
}
