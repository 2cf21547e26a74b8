// The camera-coverage record: which columns a camera saw, kept apart from the
// fused probabilities, carried in the map file where stock readers stop.
#include <gtest/gtest.h>
#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <sstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/map/occupancy_map.hpp"
#include "../scratch_dir.hpp"
#include "scans.hpp"

using namespace auvsurvey;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  return test_support::process_scratch_dir("auvsurvey-coverage-test-") / name;
}

// A sonar pass (many pings over the same ground) and one camera view.
map::OccupancyMap sonar_then_camera(bool camera, double res = 0.1, Eigen::Vector3d offset = Eigen::Vector3d::Zero()) {
  map::MapFrame frame;
  frame.origin = offset;
  map::OccupancyMap m(res, frame);
  for (int i = 0; i < 40; ++i) {
    auto ping = synthetic::multibeam_ping(-1.0 + 0.05 * i, 0.0, 10.0);
    for (auto& p : ping.points) p += offset;
    m.insert_scan(ping.points, ping.origin + offset, map::SensorModel::sonar());
  }
  if (camera) {
    auto view = synthetic::stereo_view(0.0, 0.0, 3.0, 64, 48);
    for (auto& p : view.points) p += offset;
    m.insert_scan(view.points, view.origin + offset, map::SensorModel::camera());
  }
  return m;
}

void expect_same_coverage(const map::OccupancyMap& a, const map::OccupancyMap& b) {
  EXPECT_EQ(a.camera_coverage().size(), b.camera_coverage().size());
  for (double x = -2.0; x <= 2.0; x += 0.1)
    for (double y = -1.5; y <= 1.5; y += 0.1) EXPECT_EQ(a.camera_hits(x, y), b.camera_hits(x, y)) << x << "," << y;
}

}  // namespace

TEST(CameraCoverage, OnlyCameraHitsCountOncePerScan) {
  const auto sonar = sonar_then_camera(false);
  EXPECT_TRUE(sonar.camera_coverage().empty());
  EXPECT_EQ(sonar.camera_hits(0.0, 0.0), 0u);

  auto m = sonar_then_camera(true);
  // The view's footprint is 3.46 x 2.6 m around the origin: its centre is
  // hit, a point 5 m away is not. 64 x 48 points over 0.1 m columns put
  // several points in each column, which still count once.
  EXPECT_EQ(m.camera_hits(0.05, 0.05), 1u);
  EXPECT_EQ(m.camera_hits(1.5, 1.0), 1u);
  EXPECT_EQ(m.camera_hits(5.0, 0.0), 0u);
  EXPECT_GT(m.camera_coverage().size(), 30u * 20u);
  const auto view = synthetic::stereo_view(0.0, 0.0, 3.0, 64, 48);
  m.insert_scan(view.points, view.origin, map::SensorModel::camera());
  EXPECT_EQ(m.camera_hits(0.05, 0.05), 2u);

  // Points beyond the camera's range are no hits (OctoMap only clears toward them).
  map::OccupancyMap far(0.1);
  map::SensorModel short_range = map::SensorModel::camera();
  short_range.max_range = 1.0;
  far.insert_scan(view.points, view.origin, short_range);
  EXPECT_TRUE(far.camera_coverage().empty());
}

TEST(CameraCoverage, RecordTravelsInOtAndBtFilesStockToolsStillRead) {
  const Eigen::Vector3d offset(500100.0, 8700200.0, -40.0);
  const auto m = sonar_then_camera(true, 0.1, offset);
  const fs::path ot = scratch("c.ot"), bt = scratch("c.bt");
  m.write(ot.string());
  m.write(bt.string());
  for (const auto& path : {ot, bt}) {
    const auto back = map::OccupancyMap::read(path.string());
    EXPECT_TRUE(back.camera_coverage().has_record());
    EXPECT_EQ(back.camera_coverage().size(), m.camera_coverage().size());
    EXPECT_EQ(back.camera_hits(offset.x(), offset.y()), 1u);
    EXPECT_EQ(back.camera_hits(offset.x() + 5.0, offset.y()), 0u);
  }
  // Same map, same bytes.
  const fs::path again = scratch("again.ot");
  map::OccupancyMap::read(ot.string()).write(again.string());
  EXPECT_EQ(io::read_file(again.string()), io::read_file(ot.string()));

  // Stock OctoMap reads the tree and stops before the record.
  std::unique_ptr<octomap::AbstractOcTree> tree(octomap::AbstractOcTree::read(ot.string()));
  ASSERT_NE(tree, nullptr);
  auto* octree = dynamic_cast<octomap::OcTree*>(tree.get());
  ASSERT_NE(octree, nullptr);
  ASSERT_EQ(octree->size(), m.octree().size());
  for (auto it = m.octree().begin_leafs(); it != m.octree().end_leafs(); ++it) {
    const auto* node = octree->search(it.getKey(), it.getDepth());
    ASSERT_NE(node, nullptr);
    EXPECT_EQ(node->getLogOdds(), it->getLogOdds());
  }
  octomap::OcTree from_bt(0.1);
  ASSERT_TRUE(from_bt.readBinary(bt.string()));
  octomap::OcTree ml(m.octree());
  ml.toMaxLikelihood();
  ml.prune();
  EXPECT_EQ(from_bt.size(), ml.size());
}

TEST(CameraCoverage, MapsOfAllSensorsCarryTheRecordAnEmptyOneToo) {
  // A sonar-only map says "no camera saw anything", not "unknown".
  const fs::path path = scratch("sonar.ot");
  sonar_then_camera(false).write(path.string());
  const auto back = map::OccupancyMap::read(path.string());
  EXPECT_TRUE(back.camera_coverage().has_record());
  EXPECT_TRUE(back.camera_coverage().empty());
  const fs::path empty = scratch("empty.bt");
  map::OccupancyMap(0.1).write(empty.string());
  EXPECT_TRUE(map::OccupancyMap::read(empty.string()).camera_coverage().has_record());
}

TEST(CameraCoverage, AStockRewriteLosesTheRecordAndTheLossStaysVisible) {
  const auto m = sonar_then_camera(true);
  octomap::OcTree stock(m.octree());
  const fs::path ot = scratch("stock.ot");
  ASSERT_TRUE(stock.write(ot.string()));
  const auto back = map::OccupancyMap::read(ot.string());
  EXPECT_FALSE(back.camera_coverage().has_record());
  EXPECT_EQ(back.camera_hits(0.05, 0.05), 0u);
  // Rewritten by our tools without new camera data: still no record.
  const fs::path ours = scratch("ours.ot");
  back.write(ours.string());
  EXPECT_FALSE(map::OccupancyMap::read(ours.string()).camera_coverage().has_record());
}

TEST(CameraCoverage, DamagedRecordsAreErrors) {
  const fs::path ot = scratch("good.ot");
  sonar_then_camera(true).write(ot.string());
  const std::string bytes = io::read_file(ot.string());
  const std::size_t at = bytes.rfind("auvsurvey camera_coverage 1 ");
  ASSERT_NE(at, std::string::npos);
  const std::size_t data = bytes.find('\n', at) + 1;
  std::string out_of_order = bytes;
  std::swap_ranges(out_of_order.begin() + static_cast<long>(data), out_of_order.begin() + static_cast<long>(data) + 8,
                   out_of_order.begin() + static_cast<long>(data) + 8);
  std::string zero = bytes;
  for (int i = 4; i < 8; ++i) zero[data + i] = '\0';
  const std::pair<const char*, std::string> cases[] = {
      {"truncated", bytes.substr(0, bytes.size() - 3)},
      {"trailing bytes", bytes + "x"},
      {"no count", bytes.substr(0, at) + "auvsurvey camera_coverage 1 \n"},
      {"bad count", bytes.substr(0, at) + "auvsurvey camera_coverage 1 -3\n"},
      {"out of order", out_of_order},
      {"zero hits", zero},
  };
  for (const auto& [what, b] : cases) EXPECT_THROW(map::read_map_bytes(b, "bad.ot"), Error) << what;
  EXPECT_NO_THROW(map::read_map_bytes(bytes, "good.ot"));
}

// The surface-heights record: the mean height of the hits in each column's
// top occupied voxel, against the mean computed here from the points.
TEST(SurfaceHeights, TopHitIsTheMeanOfTheHitsInTheTopVoxel) {
  const double res = 0.1;
  map::OccupancyMap m(res);
  // Four points in voxel (0, 0, 0) at heights 0.01..0.04 from two scans, and
  // one point in the column beside it; a lone point lower in that column.
  m.insert_scan({{0.05, 0.05, 0.01}, {0.02, 0.08, 0.02}, {0.15, 0.05, 0.07}}, {0.1, 0.05, 3.0},
                map::SensorModel::camera());
  m.insert_scan({{0.03, 0.03, 0.03}, {0.07, 0.01, 0.04}, {0.15, 0.05, -0.25}}, {0.1, 0.05, 3.0},
                map::SensorModel::sonar());
  const map::ColumnGrid g = m.columns({0.0, 0.0}, {0.19, 0.09});
  ASSERT_EQ(g.nx, 2u);
  EXPECT_NEAR(g.at(0, 0).top_occupied_z, 0.05, 1e-6);
  // Points are handed to the map in float, as OctoMap takes them.
  EXPECT_NEAR(g.at(0, 0).top_hit_z, 0.025, 1e-7);
  EXPECT_NEAR(g.at(1, 0).top_hit_z, 0.07, 1e-7);
  EXPECT_EQ(m.surface_heights().size(), 3u);
  // A column whose top voxel holds no recorded hit (an empty map here) has none.
  EXPECT_TRUE(std::isnan(map::OccupancyMap(res).columns({0.0, 0.0}, {0.1, 0.1}).at(0, 0).top_hit_z));
}

// A flat surface 2 mm under a voxel face, seen with +-10 mm of depth noise:
// the hits fall on both sides of the face. The top voxel alone holds the
// upper tail (its mean 10 mm too high); with the voxels beside it the mean
// is the surface's height.
TEST(SurfaceHeights, TopHitPoolsTheVoxelsAboveAndBelowTheTopOne) {
  const double res = 0.1, surface = 0.098;
  map::OccupancyMap m(res);
  std::vector<Eigen::Vector3d> hits;
  for (int k = 0; k < 8; ++k) hits.emplace_back(0.02 + 0.01 * k, 0.05, surface + (k % 2 ? 0.01 : -0.01));
  m.insert_scan(hits, {0.05, 0.05, 3.0}, map::SensorModel::camera());
  const map::ColumnGrid g = m.columns({0.0, 0.0}, {0.09, 0.09});
  ASSERT_EQ(g.nx, 1u);
  EXPECT_NEAR(g.at(0, 0).top_occupied_z, 0.15, 1e-6);  // the voxel above the face holds hits: it is the top
  EXPECT_NEAR(g.at(0, 0).top_hit_z, surface, 1e-7);
}

// The voxel "above" the addressable cube's top voxel is not its bottom one:
// keys do not wrap round. Only a map file can put a voxel on the cube's face
// (insert_scan keeps a voxel inside): the kept corpus map whose one leaf is
// the corner voxel (keys 65535), with hits recorded in it and in the bottom
// voxel of its column (key z 0, 4 cm above that voxel's centre).
TEST(SurfaceHeights, PoolingStopsAtTheCubesFaces) {
  std::string bytes = io::read_file(std::string(AUVSURVEY_TEST_DATA) + "/malformed/ot/valid-corner-leaf.ot");
  bytes += "auvsurvey surface_heights 1 2\n";
  auto little_endian = [&](std::uint64_t v, int size) {
    for (int i = 0; i < size; ++i) bytes += static_cast<char>((v >> (8 * i)) & 0xff);
  };
  auto entry = [&](std::uint16_t kz, double sum) {
    little_endian(65535, 2), little_endian(65535, 2), little_endian(kz, 2);
    little_endian(1, 4);  // one hit
    std::uint64_t bits;
    std::memcpy(&bits, &sum, sizeof bits);
    little_endian(bits, 8);
  };
  entry(0, 0.04);
  entry(65535, 0.0);
  const map::OccupancyMap m = map::read_map_bytes(bytes, "corner.ot");
  const double corner = (32767 + 0.5) * 0.1;
  const map::ColumnGrid g = m.columns({corner - 0.01, corner - 0.01}, {corner + 0.01, corner + 0.01});
  ASSERT_EQ(g.nx, 1u);
  EXPECT_NEAR(g.at(0, 0).top_occupied_z, corner, 1e-3);
  EXPECT_NEAR(g.at(0, 0).top_hit_z, corner, 1e-3);
}

TEST(SurfaceHeights, RecordTravelsInOtAndBtFilesStockToolsStillRead) {
  const map::OccupancyMap m = sonar_then_camera(true);
  for (const char* name : {"heights.ot", "heights.bt"}) {
    const fs::path path = scratch(name);
    m.write(path.string());
    const auto back = map::OccupancyMap::read(path.string());
    EXPECT_EQ(back.surface_heights().size(), m.surface_heights().size());
    expect_same_coverage(m, back);
    const map::ColumnGrid a = m.columns({-1.0, -1.0}, {1.0, 1.0}), b = back.columns({-1.0, -1.0}, {1.0, 1.0});
    std::size_t with_height = 0;
    for (std::size_t k = 0; k < a.cells.size(); ++k) {
      if (std::isnan(a.cells[k].top_hit_z)) continue;
      EXPECT_EQ(a.cells[k].top_hit_z, b.cells[k].top_hit_z);
      ++with_height;
    }
    EXPECT_GT(with_height, 100u);
    std::unique_ptr<octomap::AbstractOcTree> tree(octomap::AbstractOcTree::read(path.string()));
    if (std::string(name).find(".ot") != std::string::npos) {
      ASSERT_NE(tree, nullptr);
      EXPECT_EQ(tree->size(), m.octree().size());
    }
  }
  // A stock rewrite drops it: no heights, and reading is no error.
  octomap::OcTree stock(m.octree());
  const fs::path ot = scratch("stock-heights.ot");
  ASSERT_TRUE(stock.write(ot.string()));
  EXPECT_TRUE(map::OccupancyMap::read(ot.string()).surface_heights().empty());
}

TEST(SurfaceHeights, DamagedRecordsAreErrors) {
  const fs::path ot = scratch("heights-good.ot");
  sonar_then_camera(true).write(ot.string());
  const std::string bytes = io::read_file(ot.string());
  const std::size_t at = bytes.rfind("auvsurvey surface_heights 1 ");
  ASSERT_NE(at, std::string::npos);
  const std::size_t data = bytes.find('\n', at) + 1;
  std::string out_of_order = bytes;
  std::swap_ranges(out_of_order.begin() + static_cast<long>(data), out_of_order.begin() + static_cast<long>(data) + 18,
                   out_of_order.begin() + static_cast<long>(data) + 18);
  std::string zero = bytes;
  for (int i = 6; i < 10; ++i) zero[data + i] = '\0';
  std::string not_finite = bytes;
  for (int i = 10; i < 18; ++i) not_finite[data + i] = '\xff';
  const std::pair<const char*, std::string> cases[] = {
      {"truncated", bytes.substr(0, bytes.size() - 5)},
      {"trailing bytes", bytes + "x"},
      {"no count", bytes.substr(0, at) + "auvsurvey surface_heights 1 \n"},
      {"bad count", bytes.substr(0, at) + "auvsurvey surface_heights 1 x\n"},
      {"out of order", out_of_order},
      {"zero hits", zero},
      {"NaN sum", not_finite},
  };
  for (const auto& [what, b] : cases) EXPECT_THROW(map::read_map_bytes(b, "bad.ot"), Error) << what;
  EXPECT_NO_THROW(map::read_map_bytes(bytes, "good.ot"));
}
