// Information gain: the empty map gives the maximum, a floor seen until its
// voxels are clamped gives the minimum, and gain falls as a region is observed.
#include <auvsurvey/core/error.hpp>
#include <auvsurvey/metrics/infogain.hpp>
#include <octomap/OcTree.h>
#include <gtest/gtest.h>

#include <cmath>

#include "synthetic.hpp"

using namespace auvsurvey;

namespace {

metrics::InfoGainOptions small_camera() {
  metrics::InfoGainOptions o;
  o.camera = sensors::CameraModel::from_fov(64, 48, 60.0 * M_PI / 180.0);
  o.stride = 2;
  return o;
}

const double kLn2 = std::log(2.0);
const auto kFloor = [](double, double) { return 0.03; };

}  // namespace

TEST(BinaryEntropy, ClosedForm) {
  EXPECT_NEAR(metrics::binary_entropy(0.5), kLn2, 1e-15);
  EXPECT_EQ(metrics::binary_entropy(0.0), 0.0);
  EXPECT_EQ(metrics::binary_entropy(1.0), 0.0);
  EXPECT_NEAR(metrics::binary_entropy(0.9), -(0.9 * std::log(0.9) + 0.1 * std::log(0.1)), 1e-15);
  EXPECT_NEAR(metrics::binary_entropy(0.2), metrics::binary_entropy(0.8), 1e-15);
}

TEST(ViewRays, StrideHalvesEachSideAndRaysAreUnitAndCentred) {
  const auto camera = sensors::CameraModel::from_fov(1024, 768, 60.0 * M_PI / 180.0);
  for (int stride : {1, 2, 4, 8}) {
    const auto rays = metrics::view_rays(camera, stride);
    ASSERT_EQ(rays.size(), static_cast<std::size_t>(1024 / stride) * (768 / stride));
    // Symmetric about the optical axis: the mean direction is +z.
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& r : rays) {
      EXPECT_NEAR(r.norm(), 1.0, 1e-12);
      mean += r;
    }
    mean /= static_cast<double>(rays.size());
    EXPECT_NEAR(mean.x(), 0.0, 1e-12);
    EXPECT_NEAR(mean.y(), 0.0, 1e-12);
  }
}

TEST(InfoGain, EmptyMapGivesTheMaximumEverywhere) {
  const map::OccupancyMap empty(0.1);
  const auto o = small_camera();
  std::vector<metrics::ViewPoint> views = {{Eigen::Vector3d(0, 0, 3), 0.0}, {Eigen::Vector3d(5, -2, 1), 1.0}};
  const auto gains = metrics::view_gains(empty, views, o);
  for (const auto& g : gains) {
    EXPECT_EQ(g.rays, 32u * 24u);
    EXPECT_EQ(g.rays_hit, 0u);
    EXPECT_NEAR(g.gain_nats, g.rays * kLn2, 1e-9);
  }
}

TEST(InfoGain, ClampedFloorGivesTheMinimumAndGainFallsAsTheFloorIsSeen) {
  const auto o = small_camera();
  const std::vector<metrics::ViewPoint> view = {{Eigen::Vector3d(4, 4, 3.05), 0.0}};
  double previous = std::numeric_limits<double>::infinity();
  // One scan: every floor voxel at p_hit = 0.7; each scan more lowers its
  // entropy until the voxels reach the clamping bound.
  for (int scans : {1, 2, 4, 8}) {
    const auto m = test::surface_map(kFloor, 0.0, 0.0, 8.0, 8.0, 0.1, scans);
    const auto g = metrics::view_gains(m, view, o).front();
    EXPECT_EQ(g.rays_hit, g.rays) << scans << " scans: the footprint lies inside the floor";
    EXPECT_LT(g.gain_nats, previous);
    previous = g.gain_nats;
    if (scans == 1) EXPECT_NEAR(g.gain_nats, g.rays * metrics::binary_entropy(0.7), 1e-4 * g.rays);
    if (scans == 8) {
      const double clamp = map::SensorModel::camera().clamp_max;
      EXPECT_NEAR(g.gain_nats, g.rays * metrics::binary_entropy(clamp), 1e-4 * g.rays);
    }
  }
}

TEST(InfoGain, GridGainFallsWhereTheFloorIsObserved) {
  // Floor known on the west half only: views over the east half see more of
  // the unexplored floor (rays meeting nothing count ln 2).
  const auto m = test::surface_map(kFloor, 0.0, 0.0, 6.0, 8.0, 0.1);
  auto o = small_camera();
  const metrics::Grid g = metrics::infogain_grid(m, Area{{0.0, 0.0}, {12.0, 8.0}}, 2.0, o);
  ASSERT_EQ(g.lattice.nx, 6u);
  const auto& fraction = g.layer("gain_fraction").values;
  const auto& z = g.layer("camera_z_m").values;
  const std::size_t row = 2 * g.lattice.nx;  // y = 5
  // x = 3: the whole footprint (3.5 x 2.6 m at 3 m) on floor seen once.
  EXPECT_NEAR(fraction[row + 1], metrics::binary_entropy(0.7) / kLn2, 1e-4);
  EXPECT_NEAR(fraction[row + 5], 1.0, 1e-12);  // x = 11: nothing under it
  // Eastward the footprint leaves the mapped floor: the gain rises to the maximum.
  for (std::size_t i = 2; i < g.lattice.nx; ++i) EXPECT_LE(fraction[row + i - 1], fraction[row + i] + 1e-12);
  EXPECT_GT(fraction[row + 0], fraction[row + 1]);  // x = 1: part of it west of the map
  // Altitude above the floor voxel's centre (0.05); unmapped cells take the
  // highest local surface of the others.
  for (double v : z) EXPECT_NEAR(v, 0.05 + o.altitude, 1e-9);
}

TEST(InfoGain, SameGainsWhateverTheThreadCount) {
  const auto m = test::surface_map([](double x, double y) { return 0.2 * std::sin(x) * std::cos(y); }, 0, 0, 6, 6, 0.1);
  auto o = small_camera();
  std::vector<metrics::ViewPoint> views;
  for (int k = 0; k < 9; ++k) views.push_back({Eigen::Vector3d(1 + 0.5 * k, 3, 2.5), 0.3 * k});
  const auto one = metrics::view_gains(m, views, o);
  o.threads = 3;
  const auto three = metrics::view_gains(m, views, o);
  for (std::size_t k = 0; k < views.size(); ++k) EXPECT_EQ(one[k].gain_nats, three[k].gain_nats);
}

TEST(InfoGain, RefusesCamerasUnderTheSeafloorAndBadOptions) {
  const auto m = test::surface_map(kFloor, 0.0, 0.0, 4.0, 4.0, 0.1);
  auto table = io::CsvTable::parse("x_m,y_m,z_m,yaw_rad\n2,2,3,0\n2,2,0.01,0\n", "poses.csv");
  try {
    metrics::views_from_table(m, table, small_camera(), false);
    FAIL() << "a camera under the seafloor was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.line(), 3);
  }
  // With an altitude the rows' z_m is replaced: no error.
  const auto views = metrics::views_from_table(m, table, small_camera(), true);
  EXPECT_NEAR(views[1].position.z(), 0.05 + 3.0, 1e-9);
  auto o = small_camera();
  o.altitude = 0.0;
  EXPECT_THROW(o.validate(), UsageError);
  o = small_camera();
  o.stride = 0;
  EXPECT_THROW(o.validate(), UsageError);
  map::OccupancyMap empty(0.1);
  EXPECT_THROW(metrics::infogain_grid(empty, Area{{0, 0}, {1, 1}}, 0.5, small_camera()), Error);
}

TEST(InfoGain, ViewSumsEqualStockCastRayOnTheSameTreeAndRays) {
  // The reference: stock OcTree::castRay (ignoring unknown cells) and a tree
  // search for the probability, ray by ray, summed in the same order.
  const auto m = test::surface_map([](double x, double y) { return 0.4 * std::sin(1.3 * x) * std::cos(0.9 * y); }, 0, 0,
                                   8, 8, 0.1);
  const octomap::OcTree& tree = m.octree();
  auto o = small_camera();
  o.camera = sensors::CameraModel::from_fov(160, 120, 60.0 * M_PI / 180.0);
  const auto rays = metrics::view_rays(o.camera, 1);
  for (int k = 0; k < 12; ++k) {
    const Eigen::Vector3d position(0.5 + 0.61 * k, 1.0 + 0.5 * k, 1.0 + 0.17 * k);
    const Pose pose = downward_camera_pose(position, 0.4 * k);
    const auto ours = metrics::view_gain(m, pose, rays, o.max_range);
    double stock = 0.0;
    std::size_t hit = 0;
    const Eigen::Matrix3d r = pose.orientation.toRotationMatrix();
    for (const auto& ray : rays) {
      const Eigen::Vector3d d = (r * ray).normalized();
      octomap::point3d end;
      if (tree.castRay(octomap::point3d(position.x(), position.y(), position.z()), octomap::point3d(d.x(), d.y(), d.z()),
                       end, true, o.max_range)) {
        stock += metrics::binary_entropy(tree.search(end)->getOccupancy());
        ++hit;
      } else {
        stock += kLn2;
      }
    }
    EXPECT_EQ(ours.rays_hit, hit) << "view " << k;
    EXPECT_LE(std::abs(ours.gain_nats - stock), 1e-9 * stock) << "view " << k;
  }
}

TEST(InfoGain, ViewSumsEqualStockCastRayAlongAndBeyondEveryEdgeAndCorner) {
  // Views whose footprints run off the map: along and past each of its four
  // edges and four corners, over it, high above it (past the max range),
  // under its floor, and turned, so that rays leave the data, the view's
  // ceiling is found at the edge and walks are cut at the range.
  const auto m = test::surface_map([](double x, double y) { return 0.3 * std::sin(1.1 * x) * std::cos(0.7 * y); }, 0, 0,
                                   6, 6, 0.1);
  const octomap::OcTree& tree = m.octree();
  auto o = small_camera();
  o.camera = sensors::CameraModel::from_fov(64, 48, 60.0 * M_PI / 180.0);
  o.max_range = 4.0;
  const auto rays = metrics::view_rays(o.camera, 1);
  std::size_t views = 0, cut = 0;
  for (double x : {-2.0, -0.5, 0.05, 3.0, 5.95, 6.5, 8.0})
    for (double y : {-2.0, 0.0, 3.0, 6.0, 7.5})
      for (double z : {-1.0, 0.9, 3.05, 5.5}) {
        const Eigen::Vector3d position(x, y, z);
        const Pose pose = downward_camera_pose(position, 0.3 * views);
        const auto ours = metrics::view_gain(m, pose, rays, o.max_range);
        double stock = 0.0;
        std::size_t hit = 0;
        const Eigen::Matrix3d r = pose.orientation.toRotationMatrix();
        for (const auto& ray : rays) {
          const Eigen::Vector3d d = (r * ray).normalized();
          octomap::point3d end;
          if (tree.castRay(octomap::point3d(x, y, z), octomap::point3d(d.x(), d.y(), d.z()), end, true, o.max_range)) {
            stock += metrics::binary_entropy(tree.search(end)->getOccupancy());
            ++hit;
          } else {
            stock += kLn2;
          }
        }
        ++views;
        cut += z == 5.5;
        ASSERT_EQ(ours.rays_hit, hit) << "view at " << x << "," << y << "," << z;
        // Summed in the same order from the same probabilities: the same bits.
        EXPECT_EQ(ours.gain_nats, stock) << "view at " << x << "," << y << "," << z;
      }
  EXPECT_EQ(views, 7u * 5u * 4u);
  EXPECT_GT(cut, 0u);
}
