// The informed planner's 2D maps of a map set kept across steps (issue 28
// item 4): the block key and the cache, against planning_maps without one.
#include "auvsurvey/planning/maps_cache.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>

#include "../scratch_dir.hpp"
#include "auvsurvey/planning/map_set_step.hpp"

using namespace auvsurvey;
using namespace auvsurvey::planning;
using auvsurvey::test_support::ScratchDirTest;

namespace {

// A 12 x 6 m rough surface at 0.1 m seen by the sonar, its west third by the camera.
map::OccupancyMap site() {
  map::OccupancyMap m(0.1);
  const auto f = [](double x, double y) { return 0.05 + 0.3 * std::sin(7.0 * x) * std::cos(5.0 * y); };
  for (double ty = 0.0; ty < 6.0 - 1e-9; ty += 1.0)
    for (double tx = 0.0; tx < 12.0 - 1e-9; tx += 1.0) {
      std::vector<Eigen::Vector3d> pts;
      for (double y = ty + 0.05; y < ty + 1.0; y += 0.1)
        for (double x = tx + 0.05; x < tx + 1.0; x += 0.1) pts.emplace_back(x, y, f(x, y));
      m.insert_scan(pts, Eigen::Vector3d(tx + 0.5, ty + 0.5, 2.5),
                    tx < 4.0 ? map::SensorModel::camera() : map::SensorModel::sonar());
    }
  return m;
}

AdaptiveOptions options() {
  AdaptiveOptions o;
  o.area = {{0.0, 0.0}, {12.0, 6.0}};
  o.cell = 0.1;  // planning tiles of 2.4 m: blocks of one, two set tiles of 1.6 m on a side
  o.rugosity_window_m = 1.0;
  return o;
}

map::MapSet write_set(const map::OccupancyMap& m, const std::string& dir) {
  map::MapSetIndex index;
  index.resolution = m.resolution();
  index.tile_edge = 1.6;
  index.margin = 1.6;
  index.frame = m.frame();
  const map::MapSet set = map::MapSet::create(dir, index);
  for (int ty = 0; ty * 1.6 < 6.0; ++ty)
    for (int tx = 0; tx * 1.6 < 12.0; ++tx) set.write_tile({tx, ty}, m);
  return set;
}

bool same(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

std::size_t differing_cells(const PlanningMaps& a, const PlanningMaps& b) {
  if (a.lattice.size() != b.lattice.size()) return std::max(a.lattice.size(), b.lattice.size()) + 1;
  std::size_t differ = 0;
  for (std::size_t k = 0; k < a.lattice.size(); ++k)
    differ += a.state[k] != b.state[k] || !same(a.rugosity[k], b.rugosity[k]) || !same(a.top_z[k], b.top_z[k]);
  return differ + (a.highest_top_z != b.highest_top_z) + (a.any_surface != b.any_surface);
}

// The cache files in a folder.
std::vector<std::filesystem::path> cache_files(const std::string& dir) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

class MapsCache : public ScratchDirTest {};

TEST_F(MapsCache, KeyFollowsTheTilesFilesAndTheOptions) {
  const map::OccupancyMap m = site();
  const map::MapSet set = write_set(m, path("set"));
  const AdaptiveOptions o = options();
  const MapsBlock block{1, 0, 2, 1};
  const Area box{{2.3, -0.1}, {4.9, 2.5}};
  const BlockKey a = block_key(set, o, block, box);
  // The index, then each tile the box reaches with its sidecar: x 1..3, y -1..1.
  ASSERT_EQ(a.files.size(), 1u + 2u * 9u);
  EXPECT_EQ(a.files.front(), set.dir() + "/index.mapset");
  EXPECT_TRUE(a.stamps.front().present);
  EXPECT_EQ(a.text, block_key(set, o, block, box).text) << "nothing changed";
  // Rewriting a tile with the same voxels is a new file: a new key, the same name.
  set.write_tile({2, 1}, m);
  const BlockKey b = block_key(set, o, block, box);
  EXPECT_EQ(b.name, a.name);
  EXPECT_NE(b.text, a.text);
  // A tile outside the box leaves it alone.
  set.write_tile({6, 3}, m);
  EXPECT_EQ(block_key(set, o, block, box).text, b.text);
  // A tile removed.
  std::filesystem::remove(set.tile_path({1, 0}));
  const BlockKey c = block_key(set, o, block, box);
  EXPECT_NE(c.text, b.text);
  // Another block, other options, another set: other names.
  EXPECT_NE(block_key(set, o, MapsBlock{0, 0, 1, 1}, box).name, a.name);
  AdaptiveOptions wider = o;
  wider.rugosity_window_m = 1.2;
  EXPECT_NE(block_key(set, wider, block, box).name, a.name);
  AdaptiveOptions voxel = o;
  voxel.rugosity_top = metrics::TopSurface::voxel;
  EXPECT_NE(block_key(set, voxel, block, box).name, a.name);
  std::filesystem::copy(path("set"), path("copy"));
  EXPECT_NE(block_key(map::MapSet::open(path("copy")), o, block, box).name, a.name);
}

TEST_F(MapsCache, FileStampTellsAFileFromItsRewrite) {
  const std::string f = file("a", "x");
  const FileStamp a = stamp_of(f);
  EXPECT_TRUE(a.present);
  EXPECT_EQ(a.size, 1u);
  EXPECT_EQ(stamp_of(f), a);
  // Renamed over (as tiles are written): another inode or change time.
  file("b", "y");
  std::filesystem::rename(path("b"), f);
  EXPECT_NE(stamp_of(f), a);
  EXPECT_FALSE(stamp_of(path("none")).present);
  EXPECT_TRUE(a.regular());
  const FileStamp folder = stamp_of(dir_.string());
  EXPECT_TRUE(folder.present);
  EXPECT_FALSE(folder.regular()) << "a folder is no tile";
}

TEST_F(MapsCache, CachedMapsAreTheTilesMapsAndOnlyChangedBlocksAreRead) {
  const map::OccupancyMap m = site();
  const map::MapSet set = write_set(m, path("set"));
  const AdaptiveOptions o = options();
  const PlanningMaps fresh = planning_maps(set, o);
  std::size_t reads_fresh = 0;
  planning_maps(set, o, &reads_fresh);
  {
    // Files younger than settle_s are not stored.
    SetMapsCache cache(path("cache"), 3600.0);
    std::size_t reads = 0;
    EXPECT_EQ(differing_cells(planning_maps(set, o, &reads, &cache), fresh), 0u);
    EXPECT_EQ(cache.stats().stored, 0u);
    EXPECT_EQ(cache.stats().unsettled, cache.stats().blocks);
    EXPECT_TRUE(cache_files(path("cache")).empty());
  }
  SetMapsCache first(path("cache"), 0.0);
  std::size_t reads = 0;
  EXPECT_EQ(differing_cells(planning_maps(set, o, &reads, &first), fresh), 0u);
  EXPECT_EQ(reads, reads_fresh);
  const std::size_t blocks = first.stats().blocks;
  EXPECT_EQ(blocks, 15u);  // 5 x 3 blocks of one planning tile
  EXPECT_EQ(first.stats().stored, blocks);
  EXPECT_EQ(cache_files(path("cache")).size(), blocks);
  // In memory, and from the files in a new run: no tile read.
  reads = 0;
  EXPECT_EQ(differing_cells(planning_maps(set, o, &reads, &first), fresh), 0u);
  EXPECT_EQ(reads, 0u);
  SetMapsCache second(path("cache"), 0.0);
  EXPECT_EQ(differing_cells(planning_maps(set, o, &reads, &second), fresh), 0u);
  EXPECT_EQ(reads, 0u);
  EXPECT_EQ(second.stats().reused, blocks);
  // The camera sees more in one tile: the blocks that reach it are read again.
  map::OccupancyMap seen = site();
  {
    std::vector<Eigen::Vector3d> pts;
    for (double y = 3.25; y < 4.5; y += 0.1)
      for (double x = 8.05; x < 9.5; x += 0.1) pts.emplace_back(x, y, 0.05 + 0.3 * std::sin(7.0 * x) * std::cos(5.0 * y));
    seen.insert_scan(pts, Eigen::Vector3d(8.8, 3.9, 2.5), map::SensorModel::camera());
  }
  set.write_tile({5, 2}, seen);  // x 8 to 9.6, y 3.2 to 4.8
  const PlanningMaps after = planning_maps(set, o);
  EXPECT_GT(differing_cells(after, fresh), 0u);
  SetMapsCache third(path("cache"), 0.0);
  reads = 0;
  EXPECT_EQ(differing_cells(planning_maps(set, o, &reads, &third), after), 0u);
  EXPECT_GT(third.stats().reused, 0u);
  EXPECT_LT(third.stats().reused, blocks);
  EXPECT_GT(reads, 0u);
  EXPECT_LT(reads, reads_fresh);
  EXPECT_EQ(third.stats().files_ignored, blocks - third.stats().reused) << "the stale files";
}

TEST_F(MapsCache, DamagedOrForeignCacheFilesAreMissesNeverMaps) {
  const map::OccupancyMap m = site();
  const map::MapSet set = write_set(m, path("set"));
  const AdaptiveOptions o = options();
  const PlanningMaps fresh = planning_maps(set, o);
  SetMapsCache warm(path("cache"), 0.0);
  planning_maps(set, o, nullptr, &warm);
  const std::vector<std::filesystem::path> files = cache_files(path("cache"));
  ASSERT_EQ(files.size(), 15u);
  auto bytes_of = [](const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  auto put = [](const std::filesystem::path& p, const std::string& b) {
    std::ofstream(p, std::ios::binary | std::ios::trunc) << b;
  };
  // A flipped bit in a cell, a truncated file, another block's file in its
  // place, a file of another version, and garbage.
  std::string b0 = bytes_of(files[0]);
  b0[b0.size() / 2] ^= 1;
  put(files[0], b0);
  put(files[1], bytes_of(files[1]).substr(0, 100));
  put(files[2], bytes_of(files[3]));
  std::string b4 = bytes_of(files[4]);
  b4.replace(b4.find("cache 1"), 7, "cache 9");
  put(files[4], b4);
  put(files[5], "not a cache\n");
  SetMapsCache cold(path("cache"), 0.0);
  std::size_t reads = 0;
  EXPECT_EQ(differing_cells(planning_maps(set, o, &reads, &cold), fresh), 0u);
  EXPECT_EQ(cold.stats().files_ignored, 5u);
  EXPECT_EQ(cold.stats().reused, 10u);
  EXPECT_EQ(cold.stats().stored, 5u) << "written anew";
  EXPECT_GT(reads, 0u);
  SetMapsCache again(path("cache"), 0.0);
  EXPECT_EQ(differing_cells(planning_maps(set, o, &reads, &again), fresh), 0u);
  EXPECT_EQ(again.stats().reused, 15u);
}

TEST_F(MapsCache, InformedPlanAndPriorAreTheSameWithTheCache) {
  const map::OccupancyMap m = site();
  const map::MapSet set = write_set(m, path("set"));
  InformedOptions o;
  o.base = options();
  o.base.turn_radius = 1.0;
  const VehiclePose pose{4.0, 3.0, 0.0};
  const std::vector<double> prior = prior_rugosity(set, o);
  const InformedStep a = plan_informed(set, pose, o, &prior);
  SetMapsCache cache(path("cache"), 0.0);
  for (int step = 0; step < 2; ++step) {
    const std::vector<double> cached_prior = prior_rugosity(set, o, &cache);
    ASSERT_EQ(cached_prior.size(), prior.size());
    for (std::size_t k = 0; k < prior.size(); ++k) ASSERT_TRUE(same(cached_prior[k], prior[k])) << k;
    std::size_t reads = 0;
    const InformedStep b = plan_informed(set, pose, o, &cached_prior, &reads, &cache);
    ASSERT_EQ(a.whole.size(), b.whole.size());
    for (std::size_t k = 0; k < a.whole.size(); ++k) {
      EXPECT_EQ(a.whole[k].position, b.whole[k].position) << k;
      EXPECT_EQ(a.whole[k].yaw, b.whole[k].yaw) << k;
      EXPECT_EQ(a.whole[k].s, b.whole[k].s) << k;
    }
    EXPECT_EQ(reads, 0u) << "the prior's blocks are the map's";
  }
}
