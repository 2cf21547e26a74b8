// Issue 28: mesh-eval on a map set takes the points the one map of its tiles
// gives, in the same order, read a tile at a time: on both top surfaces,
// over the whole set and over an area that cuts tiles, with tiles of 16 and
// 32 columns.
#include <gtest/gtest.h>

#include <optional>

#include "../map/scans.hpp"
#include "../scratch_dir.hpp"
#include "auvsurvey/eval/geometry.hpp"
#include "auvsurvey/map/insert.hpp"
#include "auvsurvey/map/map_set.hpp"

using namespace auvsurvey;
using auvsurvey::test_support::ScratchDirTest;

namespace {

// Sonar lines both ways, then camera views (sub-voxel heights) over a 6 x 5 m
// site whose seafloor crosses z = 0 (the top bit of the octree's z key).
std::vector<map::Scan> site_scans() {
  std::vector<map::Scan> scans;
  for (double x = 0.3; x < 6.0; x += 0.2) {
    const auto ping = synthetic::multibeam_ping(x, 2.5, 4.0, 160);
    scans.push_back({ping.origin, ping.points, {}, map::SensorModel::sonar(), 0.0});
  }
  unsigned seed = 1;
  for (double x = 0.8; x < 5.8; x += 0.9)
    for (double y = 0.8; y < 4.6; y += 0.9) {
      const auto view = synthetic::stereo_view(x, y, 2.0, 64, 48, seed++);
      scans.push_back({view.origin, view.points, {}, map::SensorModel::camera(), 0.0});
    }
  return scans;
}

class MapSetPoints : public ScratchDirTest {};

}  // namespace

TEST_F(MapSetPoints, AreTheOneMapsInItsOrder) {
  const auto scans = site_scans();
  map::OccupancyMap one(0.1);
  for (const auto& s : scans) map::apply_scan(one, s);
  for (const double edge : {1.6, 3.2}) {
    map::MapSetIndex index;
    index.resolution = 0.1;
    index.tile_edge = edge;
    index.margin = edge;
    const std::string dir = path("set-" + std::to_string(static_cast<int>(edge * 10)));
    const map::MapSet set = map::MapSet::create(dir, index);
    map::TiledInserter inserter(set, false);
    for (const auto& s : scans) inserter.add(s, "scan");
    inserter.finish();
    ASSERT_GE(set.tiles().size(), 4u);
    for (const auto top : {metrics::TopSurface::voxel, metrics::TopSurface::subvoxel})
      for (const std::optional<Area>& area :
           {std::optional<Area>{}, std::optional<Area>{Area{{0.73, 1.02}, {4.37, 3.55}}}}) {
        const auto expected = eval::surface_points(one, area, top);
        const auto got = eval::surface_points(set, area, top);
        EXPECT_GT(expected.size(), 500u);
        EXPECT_TRUE(got == expected) << "edge " << edge << ", top " << (top == metrics::TopSurface::voxel ? "voxel" : "subvoxel") << ", "
                                     << (area ? "area" : "whole") << ": " << got.size() << " points, "
                                     << expected.size() << " expected";
      }
    // The order is the one map's, not the tiles' one after another.
    std::vector<Eigen::Vector3d> tile_by_tile;
    for (const auto key : set.tiles()) {
      const auto own = eval::surface_points(set.read_tile(key), std::nullopt, metrics::TopSurface::voxel);
      tile_by_tile.insert(tile_by_tile.end(), own.begin(), own.end());
    }
    const auto expected = eval::surface_points(one, std::nullopt, metrics::TopSurface::voxel);
    EXPECT_EQ(tile_by_tile.size(), expected.size());
    EXPECT_FALSE(tile_by_tile == expected);
  }
}
