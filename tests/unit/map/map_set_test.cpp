// Map sets (issue 28): the index, the tile grid, cutting and putting maps
// together, and streaming scans into tiles, which must give the one map's
// voxels exactly.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <tuple>

#include "../scratch_dir.hpp"
#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/parallel.hpp"
#include "auvsurvey/map/insert.hpp"
#include "auvsurvey/map/map_set.hpp"
#include "scans.hpp"

using namespace auvsurvey;
using auvsurvey::test_support::ScratchDirTest;

namespace {

using LeafRow = std::tuple<double, double, double, double, float>;

std::vector<LeafRow> leaves(const map::OccupancyMap& m) {
  std::vector<LeafRow> rows;
  m.for_each_leaf([&](const map::Leaf& l) { rows.emplace_back(l.center.x(), l.center.y(), l.center.z(), l.size, l.log_odds); });
  std::sort(rows.begin(), rows.end());
  return rows;
}

bool same(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

// Leaves, column summaries (the sub-voxel heights among them) and camera
// coverage over the box.
void expect_same_map(const map::OccupancyMap& a, const map::OccupancyMap& b, const Eigen::Vector2d& lo,
                     const Eigen::Vector2d& hi) {
  const auto la = leaves(a), lb = leaves(b);
  ASSERT_EQ(la.size(), lb.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < la.size(); ++i) differ += la[i] != lb[i];
  EXPECT_EQ(differ, 0u);
  const map::ColumnGrid ca = a.columns(lo, hi), cb = b.columns(lo, hi);
  ASSERT_EQ(ca.cells.size(), cb.cells.size());
  std::size_t columns_differ = 0, coverage_differ = 0, with_heights = 0;
  for (std::size_t k = 0; k < ca.cells.size(); ++k) {
    const auto &x = ca.cells[k], &y = cb.cells[k];
    columns_differ += !(same(x.max_probability, y.max_probability) && same(x.top_occupied_z, y.top_occupied_z) &&
                        same(x.top_hit_z, y.top_hit_z) && x.known_voxels == y.known_voxels &&
                        x.occupied_voxels == y.occupied_voxels);
    with_heights += std::isfinite(x.top_hit_z);
    const double cx = ca.x0 + static_cast<double>(k % ca.nx) * ca.resolution;
    const double cy = ca.y0 + static_cast<double>(k / ca.nx) * ca.resolution;
    coverage_differ += a.camera_hits(cx, cy) != b.camera_hits(cx, cy);
  }
  EXPECT_EQ(columns_differ, 0u);
  EXPECT_EQ(coverage_differ, 0u);
  EXPECT_GT(with_heights, 0u);
}

// Sonar pings across the tiles in both directions, then camera views, some
// with the stereo model's evidence and camera supersession: every kind of
// scan the tools route.
std::vector<map::Scan> survey_scans(double resolution) {
  std::vector<map::Scan> scans;
  for (double x = 0.3; x < 6.0; x += 0.25) {
    const auto ping = synthetic::multibeam_ping(x, 2.5, 4.0, 120);
    scans.push_back({ping.origin, ping.points, {}, map::SensorModel::sonar(), 0.0});
  }
  for (double y = 0.2; y < 5.0; y += 0.3) {  // pings across x: a line along y
    map::Scan s{Eigen::Vector3d(3.0, y, synthetic::seafloor(3.0, y) + 4.0), {}, {}, map::SensorModel::sonar(), 0.0};
    for (int b = 0; b < 120; ++b) {
      const double px = 3.0 + 4.0 * std::tan((-30.0 + 60.0 * b / 119.0) * M_PI / 180.0);
      s.points.emplace_back(px, y, synthetic::seafloor(px, y));
    }
    scans.push_back(std::move(s));
  }
  unsigned seed = 1;
  for (double x = 1.0; x < 5.5; x += 1.1)
    for (double y = 1.0; y < 4.5; y += 1.3) {
      const auto view = synthetic::stereo_view(x, y, 2.0, 48, 36, seed++);
      map::Scan s{view.origin, view.points, {}, map::SensorModel::camera(), seed % 2 ? 0.05 : 0.0};
      if (seed % 3 == 0) {
        map::StereoModel stereo;
        stereo.disparity_sigma_px = 2.0;
        s.evidence = map::stereo_evidence(s.points, s.origin, Eigen::Vector3d(0, 0, -1), s.model, stereo, resolution);
      }
      scans.push_back(std::move(s));
    }
  return scans;
}

class MapSetTest : public ScratchDirTest {};

}  // namespace

TEST_F(MapSetTest, IndexRoundTripsAndBadIndexesAreRefused) {
  map::MapSetIndex index;
  index.resolution = 0.05;
  index.tile_edge = 6.4;
  index.margin = 2.0;
  index.frame.origin = Eigen::Vector3d(500100, 7000200, -30);
  index.frame.crs = "EPSG:32758";
  const std::string dir = path("set");
  map::MapSet::create(dir, index);
  const map::MapSet set = map::MapSet::open(dir);
  EXPECT_EQ(set.index().resolution, 0.05);
  EXPECT_EQ(set.index().tile_edge, 6.4);
  EXPECT_EQ(set.index().margin, 2.0);
  EXPECT_EQ(set.index().frame.origin, index.frame.origin);
  EXPECT_EQ(set.index().frame.crs, "EPSG:32758");
  EXPECT_TRUE(map::MapSet::names_map_set(dir));
  EXPECT_TRUE(map::MapSet::names_map_set(path("new") + "/"));
  EXPECT_FALSE(map::MapSet::names_map_set(path("map.ot")));
  // A second create over it would lose the tiles' index.
  EXPECT_THROW(map::MapSet::create(dir, index), Error);
  // Missing index, damaged index, a tile edge that is not a power of two.
  std::filesystem::create_directories(path("bare"));
  EXPECT_THROW(map::MapSet::open(path("bare")), Error);
  EXPECT_THROW(map::MapSet::open(path("nothing")), Error);
  std::filesystem::create_directories(path("bad"));
  file("bad/index.mapset", "auvsurvey_map_set 1\nresolution 0.1\ntile_edge 10\nmargin 1\nframe_origin 0 0 0\n");
  EXPECT_THROW(map::MapSet::open(path("bad")), Error);
  file("bad/index.mapset", "auvsurvey_map_set 1\nresolution 0.1\ntile_edge 25.6\nmargin 1\nframe_origin 0 0 0\ncolour red\n");
  EXPECT_THROW(map::MapSet::open(path("bad")), Error);
  file("bad/index.mapset", "auvsurvey_map_set 1\nresolution 0.1\ntile_edge 25.6\nmargin 1\n");
  EXPECT_THROW(map::MapSet::open(path("bad")), Error);
  map::MapSetIndex coarse = index;
  coarse.tile_edge = 5.0;
  EXPECT_THROW(map::MapSet::create(path("coarse"), coarse), UsageError);
}

TEST_F(MapSetTest, TileGridFollowsTheOctreeKeys) {
  map::MapSetIndex index;
  index.resolution = 0.1;
  index.tile_edge = 1.6;
  index.margin = 0.8;
  index.frame.origin = Eigen::Vector3d(1000, 2000, 0);
  const map::MapSet set = map::MapSet::create(path("set"), index);
  EXPECT_EQ(set.tile_of(Eigen::Vector3d(1000.05, 2000.05, 0)), (map::TileKey{0, 0}));
  EXPECT_EQ(set.tile_of(Eigen::Vector3d(1001.55, 1999.95, 0)), (map::TileKey{0, -1}));
  EXPECT_EQ(set.tile_of(Eigen::Vector3d(1001.65, 2003.3, 0)), (map::TileKey{1, 2}));
  const map::ColumnBox b = set.columns_of(map::TileKey{-1, 2});
  EXPECT_EQ(b.x0, 32768u - 16u);
  EXPECT_EQ(b.x1, 32768u);
  EXPECT_EQ(b.y0, 32768u + 32u);
  EXPECT_TRUE(set.on_grid(map::TileKey{-2048, 2047}));
  EXPECT_FALSE(set.on_grid(map::TileKey{2048, 0}));
  EXPECT_THROW(set.tile_of(Eigen::Vector3d(1e6, 0, 0)), Error);
  // A tile named outside the grid is bad data, not a silent gap.
  file("set/tile_5000_0.ot", "");
  EXPECT_THROW(set.tiles(), Error);
}

TEST_F(MapSetTest, CutAndPutTogetherIsTheSameMap) {
  map::OccupancyMap one(0.1);
  for (const auto& s : survey_scans(0.1)) map::apply_scan(one, s);
  map::MapSetIndex index;
  index.tile_edge = 1.6;
  index.margin = 0.8;
  index.frame = one.frame();
  const map::MapSet set = map::MapSet::create(path("set"), index);
  std::vector<map::OccupancyMap> pieces;
  for (int ty = -3; ty <= 4; ++ty)
    for (int tx = -3; tx <= 5; ++tx) {
      pieces.push_back(map::OccupancyMap::assemble({&one}, set.columns_of(map::TileKey{tx, ty})));
    }
  std::vector<const map::OccupancyMap*> parts;
  for (const auto& p : pieces) parts.push_back(&p);
  const map::OccupancyMap back = map::OccupancyMap::assemble(parts, map::ColumnBox{});
  expect_same_map(one, back, Eigen::Vector2d(-1, -1), Eigen::Vector2d(7, 6));
  // Two parts knowing one voxel is a fault, not a choice.
  EXPECT_THROW(map::OccupancyMap::assemble({&one, &pieces[30]}, map::ColumnBox{}), Error);
}

TEST_F(MapSetTest, StreamedTilesGiveTheOneMapsVoxels) {
  const double res = 0.1;
  const auto scans = survey_scans(res);
  map::OccupancyMap one(res);
  for (const auto& s : scans) map::apply_scan(one, s);
  one.write(path("one.ot"));

  map::MapSetIndex index;
  index.resolution = res;
  index.tile_edge = 1.6;  // 16 voxels: the 6 x 5 m site in 20 tiles
  index.margin = 0.8;
  const map::MapSet set = map::MapSet::create(path("set"), index);
  map::TiledInsertReport report;
  {
    map::TiledInserter inserter(set, false);
    // Scans fed in two halves through two runs: the second updates the tiles of the first.
    for (std::size_t i = 0; i < scans.size() / 2; ++i) inserter.add(scans[i], "scan");
    report = inserter.finish();
  }
  {
    map::TiledInserter inserter(set, true);
    for (std::size_t i = scans.size() / 2; i < scans.size(); ++i) inserter.add(scans[i], "scan");
    inserter.finish();
  }
  EXPECT_GT(report.tiles_written, 12u);
  EXPECT_FALSE(std::filesystem::exists(path("set/.spill-" + std::to_string(::getpid()))));
  const auto tiles = set.tiles();
  EXPECT_GT(tiles.size(), 12u);
  // Each tile is a plain map, inside its own columns.
  for (const auto& key : tiles) {
    const map::OccupancyMap t = set.read_tile(key);
    Eigen::Vector3d lo, hi;
    t.bounds(lo, hi);
    Eigen::Vector2d bmin, bmax;
    set.box_of(key, bmin, bmax);
    EXPECT_GE(lo.x(), bmin.x() - 1e-6);
    EXPECT_LE(hi.x(), bmax.x() + 1e-6);
  }
  const map::OccupancyMap read_back = map::OccupancyMap::read(path("one.ot"));
  expect_same_map(read_back, set.merged(), Eigen::Vector2d(-1, -1), Eigen::Vector2d(7, 6));

  // A tile and its margin: the one map's columns there.
  const map::TileKey centre{1, 1};
  const map::OccupancyMap region = set.read_with_margin(centre, 0.5);
  Eigen::Vector2d bmin, bmax;
  set.box_of(centre, bmin, bmax);
  const map::ColumnGrid ca = region.columns(bmin.array() - 0.45, bmax.array() + 0.45),
                        cb = read_back.columns(bmin.array() - 0.45, bmax.array() + 0.45);
  ASSERT_EQ(ca.cells.size(), cb.cells.size());
  std::size_t differ = 0;
  for (std::size_t k = 0; k < ca.cells.size(); ++k)
    differ += !(same(ca.cells[k].top_occupied_z, cb.cells[k].top_occupied_z) &&
                same(ca.cells[k].top_hit_z, cb.cells[k].top_hit_z) && ca.cells[k].known_voxels == cb.cells[k].known_voxels);
  EXPECT_EQ(differ, 0u);
  EXPECT_THROW(set.read_with_margin(centre, 6.0), UsageError);
}

// finish() makes the tiles on the threads and writes them in key order: one
// thread or three give the same files.
TEST_F(MapSetTest, TilesAreTheSameBytesOnAnyThreadCount) {
  const double res = 0.1;
  const auto scans = survey_scans(res);
  map::MapSetIndex index;
  index.resolution = res;
  index.tile_edge = 1.6;
  index.margin = 0.8;
  std::vector<std::vector<std::string>> runs;
  for (unsigned threads : {1u, 3u}) {
    set_default_threads(threads);
    const map::MapSet set = map::MapSet::create(path("set" + std::to_string(threads)), index);
    map::TiledInserter inserter(set, false);
    for (const auto& s : scans) inserter.add(s, "scan");
    inserter.finish();
    std::vector<std::string> files;
    for (const auto& key : set.tiles()) {
      std::ifstream in(set.tile_path(key), std::ios::binary);
      files.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    runs.push_back(std::move(files));
  }
  set_default_threads(0);
  ASSERT_GT(runs[0].size(), 12u);
  EXPECT_EQ(runs[0], runs[1]);
}

// A spill record keeps a ray's end in map-frame floats where they give the
// point back as apply_scan reads it. A point 1e-7 m past the max range rounds
// to a float right on it: the float point would be a surface height, the
// double one is not (OctoMap's float test still hits its voxel). Such a scan
// must travel in doubles, or the tile gets a height the one map has not.
TEST_F(MapSetTest, PointsTheFloatsWouldMoveAcrossTheRangeTravelWhole) {
  const double res = 0.1;
  map::SensorModel model = map::SensorModel::sonar();
  model.max_range = 10.0;
  std::vector<map::Scan> scans;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d origin(0.55 + 0.2 * i, 0.55, 0.0);  // floats 1e-6 m apart at 10 m below
    map::Scan s{origin, {}, {}, model, 0.0};
    s.points.push_back(origin + Eigen::Vector3d(0.0, 0.0, -(10.0 + 1e-7)));  // past the range by less than a float step
    s.points.push_back(origin + Eigen::Vector3d(0.3, 0.0, -9.0));
    ASSERT_GT((s.points[0] - origin).norm(), model.max_range);
    scans.push_back(std::move(s));
  }
  map::MapFrame frame;  // origin 0: map-frame and world coordinates alike
  map::OccupancyMap one(res, frame);
  for (const auto& s : scans) map::apply_scan(one, s);
  map::MapSetIndex index;
  index.resolution = res;
  index.tile_edge = 1.6;
  index.margin = 0.8;
  index.frame = frame;
  const map::MapSet set = map::MapSet::create(path("set"), index);
  {
    map::TiledInserter inserter(set, false);
    for (const auto& s : scans) inserter.add(s, "scan");
    inserter.finish();
  }
  const map::OccupancyMap merged = set.merged();
  expect_same_map(one, merged, Eigen::Vector2d(0, 0), Eigen::Vector2d(3, 1.5));
  // The voxel at the range's end is hit, its column has no height there.
  const map::ColumnGrid columns = one.columns(Eigen::Vector2d(0.55, 0.55), Eigen::Vector2d(0.55, 0.55));
  ASSERT_EQ(columns.cells.size(), 1u);
  EXPECT_GT(columns.cells[0].occupied_voxels, 0u);
  EXPECT_FALSE(std::isfinite(columns.cells[0].top_hit_z));
}

TEST_F(MapSetTest, TilesOfAnotherResolutionAreRefused) {
  map::MapSetIndex index;
  index.tile_edge = 1.6;
  index.margin = 0.8;
  const map::MapSet set = map::MapSet::create(path("set"), index);
  map::OccupancyMap other(0.05);
  const auto ping = synthetic::multibeam_ping(0.5, 0.5, 3.0, 20);
  other.insert_scan(ping.points, ping.origin, map::SensorModel::sonar());
  other.write(set.tile_path(map::TileKey{0, 0}));
  EXPECT_THROW(set.read_tile(map::TileKey{0, 0}), Error);
  EXPECT_THROW(set.merged(), Error);
}
