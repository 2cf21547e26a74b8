// The engine behind OccupancyMap against stock OctoMap: first_occupied must
// find exactly the voxel stock OcTree::castRay finds (ignoreUnknownCells,
// max range) on random maps, origins and directions, including rays along
// axes, diagonals and from voxel corners, where the stock walk breaks ties.
// Plus the per-point sensor model and the change tracking.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cstdio>
#include <random>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/map/occupancy_map.hpp"
#include "scans.hpp"

using namespace auvsurvey;

namespace {

// A seafloor seen by stereo views, with random occupied speckle above it
// (noise hits, fish) and a multibeam pass, so rays meet holes, overhangs and
// pruned blocks.
map::OccupancyMap random_map(double res, unsigned seed) {
  map::OccupancyMap m(res);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int v = 0; v < 6; ++v) {
    auto scan = synthetic::stereo_view(0.6 * v, 0.4 * (v % 2), 3.0, 64, 48, seed + v);
    for (int k = 0; k < 60; ++k)
      scan.points.emplace_back(-1.0 + 5.0 * u(rng), -1.5 + 3.0 * u(rng), 0.2 + 2.0 * u(rng));
    m.insert_scan(scan.points, scan.origin, map::SensorModel::camera());
  }
  for (int p = 0; p < 8; ++p) {
    auto ping = synthetic::multibeam_ping(1.5, -1.0 + 0.3 * p, 10.0, 200);
    m.insert_scan(ping.points, ping.origin, map::SensorModel::sonar());
  }
  return m;
}

struct StockHit {
  bool hit = false;
  octomap::OcTreeKey key;
  double probability = 0.0;
};

StockHit stock_cast(const octomap::OcTree& tree, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double range) {
  StockHit h;
  const Eigen::Vector3d n = d.normalized();
  octomap::point3d end;
  h.hit = tree.castRay(octomap::point3d(float(o.x()), float(o.y()), float(o.z())),
                       octomap::point3d(float(n.x()), float(n.y()), float(n.z())), end, true, range);
  if (h.hit) {
    h.key = tree.coordToKey(end);
    h.probability = tree.search(h.key)->getOccupancy();
  }
  return h;
}

}  // namespace

TEST(Engine, FirstOccupiedIsStockCastRayOnRandomMapsAndRays) {
  std::size_t hits = 0, rays = 0;
  for (double res : {0.1, 0.05}) {
    for (unsigned seed : {1u, 2u}) {
      const map::OccupancyMap m = random_map(res, seed);
      const octomap::OcTree& tree = m.octree();
      std::mt19937_64 rng(seed * 7 + 1);
      std::uniform_real_distribution<double> u(0.0, 1.0);
      for (int k = 0; k < 4000; ++k) {
        Eigen::Vector3d o(-1.0 + 5.0 * u(rng), -1.5 + 3.0 * u(rng), -0.5 + 4.0 * u(rng));
        Eigen::Vector3d d(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.8);
        switch (k % 8) {
          case 1: o = (o / res).array().round().matrix() * res; break;  // a voxel corner
          case 2: d = Eigen::Vector3d(0, 0, -1); break;
          case 3: d = Eigen::Vector3d(1, 1, -1); break;                  // diagonal: ties
          case 4: d = Eigen::Vector3d(1, 0, 0); break;
          case 5: o = (o / res).array().round().matrix() * res, d = Eigen::Vector3d(-1, 1, -1); break;
          default: break;
        }
        const double range = (k % 3 == 0) ? -1.0 : 0.5 + 6.0 * u(rng);
        const StockHit stock = stock_cast(tree, o, d, range);
        const auto ours = m.first_occupied(o, d, range);
        ++rays;
        ASSERT_EQ(ours.has_value(), stock.hit) << "ray " << k << " res " << res;
        if (!stock.hit) continue;
        ++hits;
        EXPECT_EQ(tree.coordToKey(octomap::point3d(float(ours->center.x()), float(ours->center.y()),
                                                   float(ours->center.z()))),
                  stock.key);
        EXPECT_EQ(ours->probability, stock.probability);
      }
    }
  }
  EXPECT_GT(hits, rays / 3);
}

TEST(Engine, MaxRangeEndsTheWalkInTheSameVoxelAsStock) {
  // The engine checks the range only near its end: ranges set just around the
  // distance (as stock computes it, in floats) of each ray's first occupied
  // voxel and of the voxels before it must end both walks alike.
  const map::OccupancyMap m = random_map(0.1, 4);
  const octomap::OcTree& tree = m.octree();
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::size_t compared = 0, cut = 0;
  for (int k = 0; k < 1500; ++k) {
    const Eigen::Vector3d o(-0.5 + 4.0 * u(rng), -1.0 + 2.0 * u(rng), 0.5 + 3.0 * u(rng));
    const Eigen::Vector3d d(u(rng) - 0.5, u(rng) - 0.5, -0.3 - u(rng));
    const StockHit far = stock_cast(tree, o, d, -1.0);
    if (!far.hit) continue;
    const octomap::point3d c = tree.keyToCoord(far.key);
    const octomap::point3d of(float(o.x()), float(o.y()), float(o.z()));
    double d2 = 0.0;
    for (unsigned j = 0; j < 3; ++j) d2 += (c(j) - of(j)) * (c(j) - of(j));
    const double r = std::sqrt(d2);
    for (double range : {r * (1 - 1e-7), r * (1 + 1e-7), r - 0.05, r - 0.1, r - 0.17, r + 0.05}) {
      if (!(range > 0.0)) continue;
      const StockHit stock = stock_cast(tree, o, d, range);
      const auto ours = m.first_occupied(o, d, range);
      ++compared;
      cut += !stock.hit;
      ASSERT_EQ(ours.has_value(), stock.hit) << "ray " << k << " range " << range;
      if (stock.hit) EXPECT_EQ(ours->probability, stock.probability);
    }
  }
  EXPECT_GT(compared, 3000u);
  EXPECT_GT(cut, compared / 4);  // the ranges do cut walks short
}

TEST(Engine, ViewBatchesAreStockCastRayToo) {
  // Many rays from one origin take the view's ceiling shortcut.
  for (double res : {0.1, 0.05}) {
    const map::OccupancyMap m = random_map(res, 5);
    const octomap::OcTree& tree = m.octree();
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::size_t hits = 0;
    for (int view = 0; view < 30; ++view) {
      Eigen::Vector3d o(-0.5 + 4.0 * u(rng), -1.0 + 2.0 * u(rng), 0.5 + 3.0 * u(rng));
      if (view % 3 == 0) o = (o / res).array().round().matrix() * res;
      std::vector<Eigen::Vector3d> dirs;
      for (int k = 0; k < 400; ++k) dirs.emplace_back(1.2 * (u(rng) - 0.5), 1.2 * (u(rng) - 0.5), -1.0);
      const double range = view % 2 ? 10.0 : 1.0 + 3.0 * u(rng);
      std::vector<double> p;
      m.first_occupied_probabilities(o, dirs, range, p);
      for (std::size_t k = 0; k < dirs.size(); ++k) {
        const StockHit stock = stock_cast(tree, o, dirs[k], range);
        ASSERT_EQ(!std::isnan(p[k]), stock.hit) << "view " << view << " ray " << k;
        if (!stock.hit) continue;
        EXPECT_EQ(p[k], stock.probability);
        ++hits;
      }
    }
    EXPECT_GT(hits, 3000u);
  }
}

TEST(Engine, BatchedRaysAgreeWithSingleRaysAndSeeInsertionsAtOnce) {
  map::OccupancyMap m = random_map(0.1, 3);
  const Eigen::Vector3d o(1.0, 0.0, 2.5);
  std::vector<Eigen::Vector3d> dirs;
  for (int i = 0; i < 200; ++i) dirs.emplace_back(std::sin(i * 0.1) * 0.6, std::cos(i * 0.13) * 0.4, -1.0);
  std::vector<double> p;
  m.first_occupied_probabilities(o, dirs, 10.0, p);
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    const auto one = m.first_occupied(o, dirs[i], 10.0);
    EXPECT_EQ(one.has_value(), !std::isnan(p[i]));
    if (one) EXPECT_EQ(one->probability, p[i]);
  }
  // A new floor above the old one: the index follows the map's version.
  const std::uint64_t before = m.version();
  std::vector<Eigen::Vector3d> lid;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) lid.emplace_back(0.0 + 0.05 * i, -1.0 + 0.05 * j, 1.5);
  m.insert_scan(lid, Eigen::Vector3d(1.0, 0.0, 2.9), map::SensorModel::camera());
  EXPECT_EQ(m.version(), before + 1);
  const auto hit = m.first_occupied(o, Eigen::Vector3d(0, 0, -1), 10.0);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->center.z(), 1.55, 1e-6);
  const StockHit stock = stock_cast(m.octree(), o, Eigen::Vector3d(0, 0, -1), 10.0);
  EXPECT_EQ(hit->probability, stock.probability);
}

TEST(Engine, ChangedSinceReportsTheBricksAScanTouched) {
  map::OccupancyMap m(0.1);
  EXPECT_EQ(m.version(), 0u);
  EXPECT_TRUE(m.changed_since(0).empty());
  auto a = synthetic::stereo_view(0.0, 0.0, 3.0, 32, 24, 1);
  m.insert_scan(a.points, a.origin, map::SensorModel::camera());
  const std::size_t first = m.changed_since(0).size();
  EXPECT_GT(first, 10u);
  EXPECT_TRUE(m.changed_since(1).empty());
  // A scan 20 m away touches only its own bricks.
  auto b = synthetic::stereo_view(20.0, 0.0, 3.0, 32, 24, 2);
  m.insert_scan(b.points, b.origin, map::SensorModel::camera());
  const auto changed = m.changed_since(1);
  ASSERT_FALSE(changed.empty());
  for (const auto& brick : changed) {
    EXPECT_GT(brick.max.x(), 15.0);
    EXPECT_NEAR(brick.max.x() - brick.min.x(), 0.8, 1e-9);
  }
  // Every voxel the scan changed lies in a reported brick.
  for (const auto& p : b.points) {
    const auto id = m.brick_at(p).id;
    EXPECT_TRUE(std::any_of(changed.begin(), changed.end(), [&](const map::Brick& c) { return c.id == id; }));
  }
  // Fingerprints: the far scan leaves the first scan's occupied bricks as they were.
  map::OccupancyMap only_a(0.1);
  only_a.insert_scan(a.points, a.origin, map::SensorModel::camera());
  const auto fa = only_a.occupied_bricks(), fb = m.occupied_bricks();
  std::size_t same = 0;
  for (const auto& x : fa)
    for (const auto& y : fb)
      if (x.id == y.id) {
        EXPECT_EQ(x.hash, y.hash);
        ++same;
      }
  EXPECT_EQ(same, fa.size());
  EXPECT_GT(fb.size(), fa.size());
}

// A consumer's cursor: everything on its first look and for another map, then
// exactly the bricks changed since its last look, whatever object holds the map.
TEST(Engine, ChangeCursorFollowsOneMap) {
  map::OccupancyMap m(0.1);
  map::ChangeCursor cursor;
  EXPECT_FALSE(cursor.changes(m));  // first look: take everything as changed
  const auto none = cursor.changes(m);
  ASSERT_TRUE(none);
  EXPECT_TRUE(none->empty());
  auto a = synthetic::stereo_view(0.0, 0.0, 3.0, 32, 24, 1);
  m.insert_scan(a.points, a.origin, map::SensorModel::camera());
  const auto first = cursor.changes(m);
  ASSERT_TRUE(first);
  EXPECT_EQ(first->size(), m.changed_since(0).size());
  EXPECT_TRUE(cursor.changes(m)->empty());  // moved to now
  // A map moved into another object goes on where it was.
  map::OccupancyMap moved = std::move(m);
  auto b = synthetic::stereo_view(20.0, 0.0, 3.0, 32, 24, 2);
  moved.insert_scan(b.points, b.origin, map::SensorModel::camera());
  const auto second = cursor.changes(moved);
  ASSERT_TRUE(second);
  ASSERT_FALSE(second->empty());
  for (const auto& brick : *second) EXPECT_GT(brick.max.x(), 15.0);
  EXPECT_EQ(second->size(), moved.changed_since(1).size());
  // Another map, even at the same version: everything again; reset() forgets.
  map::OccupancyMap other(0.1);
  other.insert_scan(a.points, a.origin, map::SensorModel::camera());
  other.insert_scan(b.points, b.origin, map::SensorModel::camera());
  ASSERT_EQ(other.version(), moved.version());
  EXPECT_FALSE(cursor.changes(other));
  EXPECT_TRUE(cursor.changes(other)->empty());
  cursor.reset();
  EXPECT_FALSE(cursor.changes(other));
  // forget() is a change too.
  other.forget({b.points.front()});
  const auto forgotten = cursor.changes(other);
  ASSERT_TRUE(forgotten);
  ASSERT_EQ(forgotten->size(), 1u);
  EXPECT_EQ(forgotten->front().id, other.brick_at(b.points.front()).id);
}

TEST(Engine, ConstantPerPointEvidenceIsTheModel) {
  const map::SensorModel model = map::SensorModel::camera();
  map::OccupancyMap plain(0.05), per_point(0.05);
  for (int v = 0; v < 3; ++v) {
    auto scan = synthetic::stereo_view(0.5 * v, 0.0, 3.0, 48, 36, v + 1);
    plain.insert_scan(scan.points, scan.origin, model);
    per_point.insert_scan(scan.points, scan.origin, model,
                          std::vector<map::PointEvidence>(scan.points.size(), {model.p_hit, model.p_miss}));
  }
  const octomap::OcTree& a = plain.octree();
  const octomap::OcTree& b = per_point.octree();
  ASSERT_EQ(a.getNumLeafNodes(), b.getNumLeafNodes());
  for (auto it = a.begin_leafs(), end = a.end_leafs(); it != end; ++it) {
    const auto* node = b.search(it.getKey(), it.getDepth());
    ASSERT_NE(node, nullptr);
    EXPECT_EQ(node->getLogOdds(), it->getLogOdds());
  }
}

TEST(Engine, PerPointEvidenceTakesTheStrongestAndIsChecked) {
  map::OccupancyMap m(0.1);
  const Eigen::Vector3d origin(0.05, 0.05, 2.05);
  // Two points in one voxel: the stronger hit wins; the voxel under the
  // sensor is passed by both rays: the stronger pass-through wins.
  const std::vector<Eigen::Vector3d> points = {{0.05, 0.05, 0.02}, {0.06, 0.04, 0.04}};
  m.insert_scan(points, origin, map::SensorModel::camera(), {{0.6, 0.45}, {0.8, 0.3}});
  EXPECT_FLOAT_EQ(*m.probability(Eigen::Vector3d(0.05, 0.05, 0.05)), 0.8);
  EXPECT_FLOAT_EQ(*m.probability(Eigen::Vector3d(0.05, 0.05, 1.05)), 0.3);
  EXPECT_THROW(m.insert_scan(points, origin, map::SensorModel::camera(), {{0.6, 0.45}}), UsageError);
  EXPECT_THROW(m.insert_scan(points, origin, map::SensorModel::camera(), {{0.4, 0.45}, {0.6, 0.4}}), UsageError);
  EXPECT_THROW(m.insert_scan(points, origin, map::SensorModel::camera(), {{0.6, 0.5}, {0.6, 0.4}}), UsageError);
}

TEST(Engine, UpdatesAnExistingMapReadBackFromItsFile) {
  // Insert, write, read, insert more: the same leaves as inserting all at once.
  const map::SensorModel model = map::SensorModel::camera();
  map::OccupancyMap all(0.1), first(0.1);
  auto a = synthetic::stereo_view(0.0, 0.0, 3.0, 48, 36, 1), b = synthetic::stereo_view(0.7, 0.2, 3.0, 48, 36, 2);
  all.insert_scan(a.points, a.origin, model);
  all.insert_scan(b.points, b.origin, model);
  first.insert_scan(a.points, a.origin, model);
  const std::string path = ::testing::TempDir() + "/engine_first.ot";
  first.write(path);
  map::OccupancyMap second = map::OccupancyMap::read(path);
  std::remove(path.c_str());
  second.insert_scan(b.points, b.origin, model);
  const octomap::OcTree& x = all.octree();
  const octomap::OcTree& y = second.octree();
  ASSERT_EQ(x.getNumLeafNodes(), y.getNumLeafNodes());
  for (auto it = x.begin_leafs(), end = x.end_leafs(); it != end; ++it) {
    const auto* node = y.search(it.getKey(), it.getDepth());
    ASSERT_NE(node, nullptr);
    EXPECT_EQ(node->getLogOdds(), it->getLogOdds());
  }
}
