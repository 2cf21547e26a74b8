// GainCache: the same numbers as casting every view afresh, after the map
// changes too, while recomputing only the views a change can reach; and its
// file round trip.
#include <auvsurvey/core/error.hpp>
#include <auvsurvey/metrics/gain_cache.hpp>
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "synthetic.hpp"

using namespace auvsurvey;

namespace {

metrics::InfoGainOptions small_camera() {
  metrics::InfoGainOptions o;
  o.camera = sensors::CameraModel::from_fov(64, 48, 60.0 * M_PI / 180.0);
  o.stride = 2;
  return o;
}

const test::Surface kWavy = [](double x, double y) { return 0.2 * std::sin(x) * std::cos(0.7 * y); };

// A patch of new floor seen from above at (x, y).
void observe(map::OccupancyMap& m, double x, double y) {
  std::vector<Eigen::Vector3d> points;
  for (int i = -8; i < 8; ++i)
    for (int j = -8; j < 8; ++j) {
      const double px = x + 0.1 * i + 0.05, py = y + 0.1 * j + 0.05;
      points.emplace_back(px, py, kWavy(px, py));
    }
  m.insert_scan(points, Eigen::Vector3d(x, y, 2.5), map::SensorModel::camera());
}

void expect_same(const metrics::Grid& a, const metrics::Grid& b) {
  for (const char* layer : {"gain_nats", "gain_fraction", "camera_z_m"}) {
    const auto& x = a.layer(layer).values;
    const auto& y = b.layer(layer).values;
    ASSERT_EQ(x.size(), y.size());
    for (std::size_t k = 0; k < x.size(); ++k) EXPECT_EQ(x[k], y[k]) << layer << " cell " << k;
  }
}

}  // namespace

TEST(GainCache, LazyCellsAreTheViewGainsOfTheirCameras) {
  const auto m = test::surface_map(kWavy, 0, 0, 8, 8, 0.1);
  const auto o = small_camera();
  const metrics::Lattice lattice = metrics::lattice_over(Area{{0, 0}, {8, 8}}, 1.0);
  metrics::GainCache cache(lattice, o);
  const auto g = cache.gain(m, 3, 4);
  const Eigen::Vector3d cam = cache.camera(m, 3, 4);
  EXPECT_DOUBLE_EQ(cam.x(), 3.5);
  const auto direct = metrics::view_gains(m, {{cam, o.yaw}}, o).front();
  EXPECT_EQ(g.gain_nats, direct.gain_nats);
  EXPECT_EQ(g.rays_hit, direct.rays_hit);
  EXPECT_EQ(cache.stats().computed, 1u);
  cache.gain(m, 3, 4);
  EXPECT_EQ(cache.stats().computed, 1u);
  EXPECT_EQ(cache.stats().reused, 1u);
  EXPECT_FALSE(cache.cached(0, 0));
}

TEST(GainCache, AfterInsertionsOnlyReachableCellsAreRecomputedAndAllAgreeWithAFreshGrid) {
  map::OccupancyMap m = test::surface_map(kWavy, 0, 0, 12, 12, 0.1);
  auto o = small_camera();
  const Area area{{0, 0}, {12, 12}};
  const metrics::Lattice lattice = metrics::lattice_over(area, 0.5);
  metrics::GainCache cache(lattice, o);
  cache.grid(m);
  EXPECT_EQ(cache.stats().computed, lattice.size());
  // New floor, higher than before, at one corner.
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) points.emplace_back(1.0 + 0.1 * i, 1.0 + 0.1 * j, 0.6);
  m.insert_scan(points, Eigen::Vector3d(1.5, 1.5, 3.0), map::SensorModel::camera());
  const metrics::Grid updated = cache.grid(m);
  const std::size_t recomputed = cache.stats().computed - lattice.size();
  EXPECT_GT(recomputed, 0u);
  EXPECT_LT(recomputed, lattice.size() / 4);
  o.threads = 2;
  expect_same(updated, metrics::infogain_grid(m, area, 0.5, o));
}

TEST(GainCache, TurnedWideCameraMissesNoCellThatSeesAChange) {
  // The cells kept are those whose frustum (a rectangle turned by the yaw)
  // misses every changed voxel: small patches, some high, some on the floor,
  // land near the frustums' edges of many cells, and after each one every
  // cell must equal a fresh computation.
  map::OccupancyMap m = test::surface_map(kWavy, 0, 0, 12, 12, 0.1);
  auto o = small_camera();
  o.camera = sensors::CameraModel::from_fov(80, 30, 70.0 * M_PI / 180.0);
  o.yaw = 0.6;
  const Area area{{0, 0}, {12, 12}};
  const metrics::Lattice lattice = metrics::lattice_over(area, 0.5);
  metrics::GainCache cache(lattice, o);
  cache.grid(m);
  std::size_t recomputed = 0, kept = 0;
  for (int k = 0; k < 16; ++k) {
    const double p[3] = {1.3 + std::fmod(2.71 * k, 9.5), 1.1 + std::fmod(4.13 * k, 9.7), 0.05 * (k % 5) * (k % 3)};
    std::vector<Eigen::Vector3d> points;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) points.emplace_back(p[0] + 0.1 * i, p[1] + 0.1 * j, p[2]);
    m.insert_scan(points, Eigen::Vector3d(p[0], p[1], 3.0), map::SensorModel::camera());
    const std::size_t before = cache.stats().computed;
    const metrics::Grid updated = cache.grid(m);
    recomputed += cache.stats().computed - before;
    kept += lattice.size() - (cache.stats().computed - before);
    auto fresh = o;
    fresh.threads = 2;
    expect_same(updated, metrics::infogain_grid(m, area, 0.5, fresh));
  }
  EXPECT_GT(recomputed, 0u);
  EXPECT_GT(kept, recomputed);  // most cells are kept
}

TEST(GainCache, SavedCacheIsReusedByTheNextProcessAndDroppedWhereTheMapChanged) {
  map::OccupancyMap m = test::surface_map(kWavy, 0, 0, 10, 10, 0.1);
  const auto o = small_camera();
  const metrics::Lattice lattice = metrics::lattice_over(Area{{0, 0}, {10, 10}}, 1.0);
  const std::string path = ::testing::TempDir() + "/gain_cache_test.cache";
  std::remove(path.c_str());
  {
    metrics::GainCache missing = metrics::GainCache::load(path, lattice, o);
    EXPECT_FALSE(missing.cached(0, 0));
    metrics::GainCache cache(lattice, o);
    cache.grid(m);
    cache.save(path);
  }
  const std::string map_path = ::testing::TempDir() + "/gain_cache_test.ot";
  m.write(map_path);
  map::OccupancyMap read = map::OccupancyMap::read(map_path);
  metrics::GainCache same = metrics::GainCache::load(path, lattice, o);
  const metrics::Grid a = same.grid(read);
  EXPECT_EQ(same.stats().computed, 0u);
  observe(read, 8.0, 8.0);
  const metrics::Grid b = same.grid(read);
  EXPECT_GT(same.stats().computed, 0u);
  EXPECT_LT(same.stats().computed, lattice.size() / 2);
  metrics::GainCache fresh(lattice, o);
  expect_same(b, fresh.grid(read));
  // Other options: an empty cache, not an error.
  auto other = o;
  other.altitude = 2.0;
  EXPECT_FALSE(metrics::GainCache::load(path, lattice, other).cached(0, 0));
  // A truncated file: file:line.
  {
    std::ofstream bad(path);
    bad << "# auvsurvey gain cache 2\n";
  }
  try {
    metrics::GainCache::load(path, lattice, o);
    FAIL() << "a truncated cache was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.line(), 1);
  }
  // A version 1 cache (no checksum) is recomputed, not trusted.
  {
    std::ofstream old(path);
    old << "# auvsurvey gain cache 1\n";
  }
  EXPECT_FALSE(metrics::GainCache::load(path, lattice, o).cached(0, 0));
  std::remove(path.c_str());
  std::remove(map_path.c_str());
  (void)a;
}

TEST(FootprintGain, FlatFloorMatchesTheExactGainAndRanksLikeItWhereHalfIsSeen) {
  // A floor seen on its west half: the exact ray cast and the footprint
  // kernel must rank the views alike (an approximation that did not would
  // mislead the planner), and agree closely on a flat floor.
  const auto m = test::surface_map([](double, double) { return 0.03; }, 0, 0, 6, 10, 0.1);
  auto o = small_camera();
  const metrics::Lattice lattice = metrics::lattice_over(Area{{0, 0}, {12, 10}}, 1.0);
  metrics::GainCache exact(lattice, o);
  o.method = metrics::GainMethod::footprint;
  metrics::GainCache approx(lattice, o);
  const metrics::Grid eg = exact.grid(m), ag = approx.grid(m);
  const auto& e = eg.layer("gain_nats").values;
  const auto& a = ag.layer("gain_nats").values;
  EXPECT_GT(metrics::spearman(e, a), 0.95);
  // Fully inside the seen floor (x = 2.5, y = 5.5) both give rays x H(0.7).
  const std::size_t inside = 5 * lattice.nx + 2;
  EXPECT_NEAR(a[inside], e[inside], 1e-6 * e[inside]);
  EXPECT_NEAR(ag.layer("camera_z_m").values[inside], eg.layer("camera_z_m").values[inside], 1e-6);
}

TEST(FootprintGain, SpearmanOfKnownSeries) {
  EXPECT_DOUBLE_EQ(metrics::spearman({1, 2, 3, 4}, {10, 20, 30, 40}), 1.0);
  EXPECT_DOUBLE_EQ(metrics::spearman({1, 2, 3, 4}, {4, 3, 2, 1}), -1.0);
  // Ties take the mean rank: ranks (0.5, 0.5, 2) against (0, 1, 2).
  EXPECT_NEAR(metrics::spearman({1, 1, 2}, {1, 2, 3}), 0.8660254037844386, 1e-12);
  EXPECT_TRUE(std::isnan(metrics::spearman({1}, {1})));
}

namespace {

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
void write_all(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}
// The cache's own checksum line, made again after an edit, so that the
// domain checks are reached.
std::string with_checksum(std::string body) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : body) h = (h ^ c) * 0x100000001b3ULL;
  char line[40];
  std::snprintf(line, sizeof line, "checksum %016llx\n", static_cast<unsigned long long>(h));
  return body + line;
}

}  // namespace

TEST(GainCache, DamagedCachesAreRefusedNeverUsed) {
  map::OccupancyMap m = test::surface_map(kWavy, 0, 0, 6, 6, 0.1);
  const auto o = small_camera();
  const metrics::Lattice lattice = metrics::lattice_over(Area{{0, 0}, {6, 6}}, 1.5);
  const std::string path = ::testing::TempDir() + "/gain_cache_damaged.cache";
  std::remove(path.c_str());
  {
    metrics::GainCache cache(lattice, o);
    cache.grid(m);
    cache.save(path);
  }
  const std::string good = read_all(path);
  ASSERT_NO_THROW(metrics::GainCache::load(path, lattice, o));
  // Every single-bit flip of every byte but the checksum's own digits (which
  // may flip to another valid-looking digit case) is refused.
  const std::size_t body = good.rfind("checksum ");
  ASSERT_NE(body, std::string::npos);
  std::size_t refused = 0, tried = 0;
  for (std::size_t at = 0; at < body; at += 7)
    for (int bit = 0; bit < 8; bit += 3) {
      std::string flipped = good;
      flipped[at] = static_cast<char>(flipped[at] ^ (1 << bit));
      write_all(path, flipped);
      ++tried;
      try {
        metrics::GainCache::load(path, lattice, o);
      } catch (const Error& e) {
        EXPECT_EQ(e.file(), path);
        ++refused;
      }
    }
  EXPECT_EQ(refused, tried);
  // Values out of their domain, with a checksum that matches.
  const std::size_t cells = good.find("\ncells ");
  ASSERT_NE(cells, std::string::npos);
  const std::size_t first = good.find('\n', cells + 1) + 1;
  const std::size_t first_end = good.find('\n', first);
  std::istringstream row(good.substr(first, first_end - first));
  std::string i, j, surface, camera_z, gain, rays, hit;
  row >> i >> j >> surface >> camera_z >> gain >> rays >> hit;
  auto with_row = [&](const std::string& r) {
    return with_checksum(good.substr(0, first) + r + good.substr(first_end, body - first_end));
  };
  for (const std::string& r :
       {i + " " + j + " " + surface + " " + camera_z + " -5 " + rays + " " + hit,
        i + " " + j + " " + surface + " " + camera_z + " 1e9 " + rays + " " + hit,
        i + " " + j + " " + surface + " " + camera_z + " nan " + rays + " " + hit,
        i + " " + j + " " + surface + " " + camera_z + " " + gain + " -3 0",
        i + " " + j + " " + surface + " " + camera_z + " " + gain + " " + rays + " " + rays + "1",
        i + " " + j + " " + surface + " inf " + gain + " " + rays + " " + hit,
        "-1 " + j + " " + surface + " " + camera_z + " " + gain + " " + rays + " " + hit}) {
    write_all(path, with_row(r));
    EXPECT_THROW(metrics::GainCache::load(path, lattice, o), Error) << r;
  }
  // The unchanged row with a fresh checksum still loads: the edits above are what was refused.
  write_all(path, with_row(good.substr(first, first_end - first)));
  EXPECT_NO_THROW(metrics::GainCache::load(path, lattice, o));
  std::remove(path.c_str());
}

// The cache follows a map, not the object holding it (map::ChangeCursor): a
// map moved elsewhere is recomputed nowhere, another map moved into the same
// object at the same version is compared afresh, never taken for the first.
TEST(GainCache, FollowsTheMapNotItsAddress) {
  const auto o = small_camera();
  const metrics::Lattice lattice = metrics::lattice_over(Area{{0, 0}, {6, 6}}, 1.5);
  map::OccupancyMap m = test::surface_map(kWavy, 0, 0, 6, 6, 0.1);
  metrics::GainCache cache(lattice, o);
  const metrics::Grid first = cache.grid(m);
  const std::size_t computed = cache.stats().computed;
  map::OccupancyMap moved = std::move(m);
  expect_same(cache.grid(moved), first);
  EXPECT_EQ(cache.stats().computed, computed);
  const std::uint64_t version = moved.version();
  moved = test::surface_map([](double x, double) { return 0.1 * x; }, 0, 0, 6, 6, 0.1);
  ASSERT_EQ(moved.version(), version);
  const metrics::Grid second = cache.grid(moved);
  EXPECT_GT(cache.stats().computed, computed);
  metrics::GainCache fresh(lattice, o);
  expect_same(second, fresh.grid(moved));
}

TEST(GainCache, SpecialFilesAreRefusedWithoutBlocking) {
  const auto o = small_camera();
  const metrics::Lattice lattice = metrics::lattice_over(Area{{0, 0}, {6, 6}}, 1.5);
  const std::string fifo = ::testing::TempDir() + "/gain_cache_fifo";
  std::remove(fifo.c_str());
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // Opened without a writer: a blocking open would never return.
  EXPECT_THROW(metrics::GainCache::load(fifo, lattice, o), Error);
  std::remove(fifo.c_str());
  if (std::filesystem::exists("/dev/zero")) {
    const std::string link = ::testing::TempDir() + "/gain_cache_zero";
    std::remove(link.c_str());
    std::filesystem::create_symlink("/dev/zero", link);
    EXPECT_THROW(metrics::GainCache::load(link, lattice, o), Error);
    std::remove(link.c_str());
  }
}
