// OccupancyMap's insertion against stock octomap::OcTree::insertPointCloud on
// the same scans: every leaf must carry the same log-odds. This guards any
// faster insertion engine that replaces the octree's own.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include "auvsurvey/map/occupancy_map.hpp"
#include "scans.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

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

// --- the edges: of the data, of the map's cube, and beyond -----------------

namespace {

// Stock castRay from a float origin, and the key and probability it meets.
struct StockRay {
  bool hit = false;
  octomap::OcTreeKey key;
  double probability = 0.0;
};
StockRay stock_ray(const octomap::OcTree& tree, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double range) {
  StockRay r;
  const Eigen::Vector3d n = d.normalized();
  octomap::point3d end;
  r.hit = tree.castRay(octomap::point3d(float(o.x()), float(o.y()), float(o.z())),
                       octomap::point3d(float(n.x()), float(n.y()), float(n.z())), end, true, range);
  if (r.hit) {
    r.key = tree.coordToKey(end);
    r.probability = tree.search(r.key)->getOccupancy();
  }
  return r;
}

// Origins along and beyond every face, edge and corner of the box [lo, hi]:
// the 27 cells of a 3 x 3 x 3 split of space about it, each at several
// distances out (0: on the face), plus points inside.
std::vector<Eigen::Vector3d> around_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                                        const std::vector<double>& distances) {
  std::vector<Eigen::Vector3d> origins;
  const Eigen::Vector3d mid = 0.5 * (lo + hi);
  for (double out : distances)
    for (int sx = -1; sx <= 1; ++sx)
      for (int sy = -1; sy <= 1; ++sy)
        for (int sz = -1; sz <= 1; ++sz) {
          const int s[3] = {sx, sy, sz};
          Eigen::Vector3d o;
          for (int i = 0; i < 3; ++i)
            o[i] = s[i] < 0 ? lo[i] - out : s[i] > 0 ? hi[i] + out : mid[i] + 0.37 * out;
          origins.push_back(o);
        }
  return origins;
}

// Directions that stress a walk: the axes, face and space diagonals, and a
// fixed scatter.
std::vector<Eigen::Vector3d> awkward_directions(std::mt19937_64& rng, int scatter) {
  std::vector<Eigen::Vector3d> dirs;
  for (int x = -1; x <= 1; ++x)
    for (int y = -1; y <= 1; ++y)
      for (int z = -1; z <= 1; ++z)
        if (x || y || z) dirs.emplace_back(x, y, z);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < scatter; ++k) dirs.emplace_back(u(rng), u(rng), u(rng));
  return dirs;
}

// Our ray queries against stock castRay for each origin, direction and range:
// the single ray (the voxel it meets and its probability) and the batch.
void expect_stock_rays(const map::OccupancyMap& m, const std::vector<Eigen::Vector3d>& origins,
                       const std::vector<Eigen::Vector3d>& dirs, const std::vector<double>& ranges,
                       std::size_t& rays, std::size_t& hits) {
  const octomap::OcTree& tree = m.octree();
  for (std::size_t oi = 0; oi < origins.size(); ++oi) {
    const Eigen::Vector3d& o = origins[oi];
    for (double range : ranges) {
      std::vector<double> batch;
      m.first_occupied_probabilities(o, dirs, range, batch);
      ASSERT_EQ(batch.size(), dirs.size());
      for (std::size_t k = 0; k < dirs.size(); ++k) {
        const StockRay stock = stock_ray(tree, o, dirs[k], range);
        const auto ours = m.first_occupied(o, dirs[k], range);
        ++rays;
        ASSERT_EQ(ours.has_value(), stock.hit) << "origin " << o.transpose() << " direction " << dirs[k].transpose()
                                               << " range " << range;
        ASSERT_EQ(!std::isnan(batch[k]), stock.hit) << "batch: origin " << o.transpose() << " direction "
                                                    << dirs[k].transpose() << " range " << range;
        if (!stock.hit) continue;
        ++hits;
        const Eigen::Vector3d c = ours->center;
        EXPECT_EQ(tree.coordToKey(octomap::point3d(float(c.x()), float(c.y()), float(c.z()))), stock.key);
        EXPECT_EQ(ours->probability, stock.probability);
        EXPECT_EQ(batch[k], stock.probability);
      }
    }
  }
}

}  // namespace

TEST(Conformance, RaysAlongAndBeyondTheDataEdgesMatchStockCastRay) {
  // A stereo-seen floor with speckle above it: rays from above, below, on and
  // past every face, edge and corner of the data, at ranges that cut them
  // short, end inside, or let them run out of the data.
  for (double res : {0.1, 0.05}) {
    map::OccupancyMap m(res);
    for (int view = 0; view < 4; ++view) {
      auto scan = synthetic::stereo_view(0.8 * view, 0.3 * (view % 2), 3.0, 64, 48, view + 1);
      for (int k = 0; k < 30; ++k) scan.points.emplace_back(-1.6 + 0.13 * k, -1.2 + 0.09 * k, 0.4 + 0.05 * k);
      m.insert_scan(scan.points, scan.origin, map::SensorModel::camera());
    }
    Eigen::Vector3d lo, hi;
    m.bounds(lo, hi);
    std::mt19937_64 rng(5);
    std::size_t rays = 0, hits = 0;
    // (Unlimited rays run to the cube's faces; the next test has them.)
    expect_stock_rays(m, around_box(lo, hi, {0.0, 0.5 * res, 0.3, 2.5}), awkward_directions(rng, 12),
                      {0.4, 3.0, 10.0}, rays, hits);
    EXPECT_GT(hits, rays / 25) << "res " << res;
  }
}

TEST(Conformance, RaysAtTheMapCubesFacesMatchStockCastRay) {
  // Occupied voxels at the three corners of the map's addressable cube, on
  // its faces (keys 0 and 65535) and at the centre, read back as a stock
  // file would give them. The rays start on and next to the cube's faces,
  // inside its outermost voxel layer too, and run out of the tree's key
  // range, where stock castRay gives up. The data span the whole cube, so
  // no dense index over their box could be held.
  const double res = 0.1;
  octomap::OcTree stock(res);
  std::mt19937_64 rng(3);
  auto key_near = [&](int corner) {
    // 0: the low corner, 1: the high corner, 2: the centre.
    const int base = corner == 0 ? 0 : corner == 1 ? 65535 - 40 : 32768 - 20;
    return static_cast<octomap::key_type>(base + static_cast<int>(rng() % 41));
  };
  for (int corner = 0; corner < 3; ++corner)
    for (int i = 0; i < 4000; ++i) {
      octomap::OcTreeKey k(key_near(corner), key_near(corner), key_near(corner));
      if (i % 4 == 0) k[i % 3] = corner == 0 ? 0 : corner == 1 ? 65535 : k[i % 3];  // on a face
      stock.updateNode(k, i % 5 == 0 ? -1.0f : 2.0f, /*lazy_eval=*/true);
    }
  stock.updateInnerOccupancy();
  std::stringstream bytes;
  ASSERT_TRUE(stock.write(bytes));
  const map::OccupancyMap m = map::read_map_bytes(bytes.str(), "corners.ot");
  const double edge = res * 32768.0;  // the cube's faces lie at +-edge
  std::vector<Eigen::Vector3d> origins;
  for (double out : {0.02, 0.5 * res, 0.07, 0.55, 2.0})
    for (int sx = -1; sx <= 1; sx += 2)
      for (int sy = -1; sy <= 1; sy += 2)
        for (int sz = -1; sz <= 1; sz += 2) {
          // Just inside each corner of the cube, and then only one axis near its face.
          origins.emplace_back(sx * (edge - out), sy * (edge - out), sz * (edge - out));
          origins.emplace_back(sx * (edge - out), sy * (edge - 1.3), sz * (edge - 2.1));
        }
  for (const auto& o : around_box(Eigen::Vector3d::Constant(-2.0), Eigen::Vector3d::Constant(2.2), {0.0, 0.3}))
    origins.push_back(o);
  std::size_t rays = 0, hits = 0;
  std::vector<Eigen::Vector3d> dirs = awkward_directions(rng, 6);
  // Ranges past the cube's face: the walks leave the key range.
  expect_stock_rays(m, origins, dirs, {0.3, 2.5, 8.0}, rays, hits);
  EXPECT_GT(hits, rays / 20);
  // A ray outside the cube meets nothing, as stock refuses its origin.
  EXPECT_FALSE(m.first_occupied(Eigen::Vector3d(edge + 0.5, 0, 0), Eigen::Vector3d(-1, 0, 0), -1.0).has_value());
}

TEST(Conformance, ScansAtTheEdgesOfTheCubeMatchStockInsertPointCloud) {
  // Scans whose sensor and points lie just inside the faces, edges and
  // corners of the addressable cube (within one voxel of its outermost
  // layer), with ranges that cut rays there, give stock's leaves.
  const double res = 0.1;
  const double inner = res * 32768.0 - res;  // the addressable cube's faces
  map::SensorModel model = map::SensorModel::sonar();
  model.max_range = 1.5;
  map::OccupancyMap ours(res);
  octomap::OcTree stock(res);
  stock.setProbHit(model.p_hit);
  stock.setProbMiss(model.p_miss);
  stock.setClampingThresMin(model.clamp_min);
  stock.setClampingThresMax(model.clamp_max);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int scans = 0;
  for (int sx = -1; sx <= 1; ++sx)
    for (int sy = -1; sy <= 1; ++sy)
      for (int sz = -1; sz <= 1; sz += 2) {
        const int s[3] = {sx, sy, sz};
        // Each point and the origin at most 1 m inside the faces it is near.
        auto near = [&](double depth) {
          Eigen::Vector3d p;
          for (int i = 0; i < 3; ++i) p[i] = s[i] ? s[i] * (inner - 1e-3 - depth) : (u(rng) - 0.5) * 4.0;
          return p;
        };
        const Eigen::Vector3d origin = near(0.5 + 0.01 * scans);
        std::vector<Eigen::Vector3d> points;
        for (int k = 0; k < 1500; ++k) {
          Eigen::Vector3d p = near(u(rng));
          if (k % 3 == 0) p = origin + Eigen::Vector3d(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * 3.0;  // some past range
          for (int i = 0; i < 3; ++i) p[i] = std::clamp(p[i], -inner + 1e-3, inner - 1e-3);
          if (k % 7 == 0) p = (p / res).array().round().matrix() * res;  // voxel corners
          for (int i = 0; i < 3; ++i) p[i] = std::clamp(p[i], -inner + 1e-3, inner - 1e-3);
          points.push_back(p);
        }
        ours.insert_scan(points, origin, model);
        stock.insertPointCloud(to_octomap(points), octomap::point3d(origin.x(), origin.y(), origin.z()), model.max_range);
        ++scans;
      }
  expect_same_leaves(ours.octree(), stock);
}
