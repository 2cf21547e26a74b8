// GainCache: the same numbers as casting every view afresh, after the map
// changes too, while recomputing only the views a change can reach; and its
// file round trip.
#include <auvsurvey/core/error.hpp>
#include <auvsurvey/metrics/gain_cache.hpp>
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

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
  const metrics::Lattice lattice = metrics::lattice_over(metrics::Area{{0, 0}, {8, 8}}, 1.0);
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
  const metrics::Area area{{0, 0}, {12, 12}};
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
  const metrics::Area area{{0, 0}, {12, 12}};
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
  const metrics::Lattice lattice = metrics::lattice_over(metrics::Area{{0, 0}, {10, 10}}, 1.0);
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
  // A damaged file: file:line.
  {
    std::ofstream bad(path);
    bad << "# auvsurvey gain cache 1\n";
  }
  try {
    metrics::GainCache::load(path, lattice, o);
    FAIL() << "a truncated cache was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.line(), 2);
  }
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
  const metrics::Lattice lattice = metrics::lattice_over(metrics::Area{{0, 0}, {12, 10}}, 1.0);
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
