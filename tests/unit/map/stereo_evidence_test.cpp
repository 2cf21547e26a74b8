// The stereo sensor model (map/insert.hpp) against its references: with no
// disparity error it is the constant model, whose leaves are stock OctoMap's;
// on single returns at known depths each voxel carries the log-odds the model
// prescribes, computed here from the closed form.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cmath>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/map/insert.hpp"
#include "scans.hpp"

using namespace auvsurvey;

namespace {

io::PointCloud downward_view(const synthetic::Scan& scan) {
  io::PointCloud cloud;
  cloud.points = scan.points;
  cloud.viewpoint_position = scan.origin;
  // The camera's +z points down at the seafloor: a half turn about x.
  cloud.viewpoint_orientation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
  cloud.has_viewpoint = true;
  return cloud;
}

// The model's prescription, written out from the formula, not from the library.
double prescribed_log_odds(double p, double z, double sigma_d, double f, double b, double res) {
  const double sigma_z = z * z * sigma_d / (f * b);
  const double c = std::erf(res / (2.0 * std::sqrt(2.0) * sigma_z));
  return c * std::log(p / (1.0 - p));
}

}  // namespace

TEST(StereoEvidence, NoDisparityErrorGivesStockLeaves) {
  for (double res : {0.1, 0.05}) {
    map::InsertOptions stereo;
    stereo.evidence = map::EvidenceModel::stereo;
    stereo.disparity_sigma_px = 0.0;
    map::OccupancyMap ours(res);
    octomap::OcTree stock(res);
    map::InsertReport report;
    for (int view = 0; view < 4; ++view) {
      const auto scan = synthetic::stereo_view(0.8 * view, 0.0, 3.0, 96, 72, view + 1);
      map::insert_cloud(ours, downward_view(scan), "view", stereo, report);
      octomap::Pointcloud points;
      for (const auto& p : scan.points) points.push_back(float(p.x()), float(p.y()), float(p.z()));
      stock.insertPointCloud(points, octomap::point3d(scan.origin.x(), scan.origin.y(), scan.origin.z()), 10.0);
    }
    const octomap::OcTree& tree = ours.octree();
    ASSERT_EQ(tree.getNumLeafNodes(), stock.getNumLeafNodes());
    std::size_t compared = 0;
    for (auto it = stock.begin_leafs(), end = stock.end_leafs(); it != end; ++it, ++compared) {
      const octomap::OcTreeNode* node = tree.search(it.getKey(), it.getDepth());
      ASSERT_NE(node, nullptr);
      ASSERT_EQ(node->getLogOdds(), it->getLogOdds());
    }
    EXPECT_GT(compared, 1000u);
  }
}

TEST(StereoEvidence, TinyDisparityErrorIsTheConstantModel) {
  const auto scan = synthetic::stereo_view(0.0, 0.0, 3.0, 64, 48);
  map::InsertOptions constant, stereo;
  stereo.evidence = map::EvidenceModel::stereo;
  stereo.disparity_sigma_px = 1e-6;
  map::OccupancyMap a(0.05), b(0.05);
  map::InsertReport report;
  map::insert_cloud(a, downward_view(scan), "view", constant, report);
  map::insert_cloud(b, downward_view(scan), "view", stereo, report);
  std::vector<float> la, lb;
  a.for_each_leaf([&](const map::Leaf& l) { la.push_back(l.log_odds); });
  b.for_each_leaf([&](const map::Leaf& l) { lb.push_back(l.log_odds); });
  EXPECT_EQ(la, lb);
}

TEST(StereoEvidence, EachReturnCarriesThePrescribedLogOdds) {
  // One return a scan, straight below the camera at depths 1 to 8 m, each in
  // its own column: the hit voxel holds c logit(p_hit), the voxels the ray
  // passed c logit(p_miss), c from the closed form at that depth.
  const double res = 0.1, f = 500.0, b = 0.1, sigma_d = 0.5;
  map::InsertOptions options;
  options.evidence = map::EvidenceModel::stereo;
  options.focal_px = f;
  options.baseline_m = b;
  options.disparity_sigma_px = sigma_d;
  options.model.max_range = -1.0;
  map::OccupancyMap map(res);
  map::InsertReport report;
  const double p_hit = options.model.p_hit, p_miss = options.model.p_miss;
  double previous = 1e9;
  for (int i = 0; i < 8; ++i) {
    const double depth = 1.0 + i;
    const double x = 1.05 + i, y = 0.55;
    io::PointCloud cloud = downward_view(synthetic::Scan{Eigen::Vector3d(x, y, 0.05 + depth), {}});
    cloud.points = {Eigen::Vector3d(x, y, 0.05)};
    map::insert_cloud(map, cloud, "return", options, report);
    const double hit = prescribed_log_odds(p_hit, depth, sigma_d, f, b, res);
    const double miss = prescribed_log_odds(p_miss, depth, sigma_d, f, b, res);
    // A voxel halfway up the ray, and the return's own voxel.
    octomap::OcTreeKey key;
    const octomap::OcTree& tree = map.octree();
    ASSERT_TRUE(tree.coordToKeyChecked(octomap::point3d(x, y, 0.05), key));
    const octomap::OcTreeNode* node = tree.search(key);
    ASSERT_NE(node, nullptr);
    EXPECT_NEAR(node->getLogOdds(), hit, 2e-6) << "depth " << depth;
    ASSERT_TRUE(tree.coordToKeyChecked(octomap::point3d(x, y, 0.05 + 0.5 * depth), key));
    node = tree.search(key);
    ASSERT_NE(node, nullptr);
    EXPECT_NEAR(node->getLogOdds(), miss, 2e-6) << "depth " << depth;
    // Farther returns are weaker evidence, and at 8 m this camera's error
    // (0.64 m) leaves far less than a full measurement.
    EXPECT_LT(hit, previous);
    previous = hit;
  }
  EXPECT_LT(previous, 0.2 * std::log(p_hit / (1.0 - p_hit)));
}

TEST(StereoEvidence, DepthIsMeasuredAlongTheOpticalAxis) {
  // A return 45 degrees off the axis at depth 3 m (range 4.24 m) weighs as
  // one on the axis at 3 m; without an axis its range is the depth.
  map::StereoModel stereo{500.0, 0.1, 1.0};
  const map::SensorModel model;
  const Eigen::Vector3d origin(0, 0, 3), axis(0, 0, -1);
  const std::vector<Eigen::Vector3d> points = {{0, 0, 0}, {3, 0, 0}};
  const auto along = map::stereo_evidence(points, origin, axis, model, stereo, 0.1);
  EXPECT_DOUBLE_EQ(along[0].p_hit, along[1].p_hit);
  const auto ranged = map::stereo_evidence(points, origin, std::nullopt, model, stereo, 0.1);
  EXPECT_DOUBLE_EQ(ranged[0].p_hit, along[0].p_hit);
  EXPECT_LT(ranged[1].p_hit, along[1].p_hit);
  EXPECT_GT(ranged[1].p_hit, 0.5);
  EXPECT_LT(ranged[1].p_miss, 0.5);
}

TEST(StereoEvidence, BadParametersAreRefused) {
  const std::vector<Eigen::Vector3d> points = {{0, 0, 0}};
  for (const map::StereoModel bad : {map::StereoModel{0.0, 0.1, 1.0}, map::StereoModel{500.0, -0.1, 1.0},
                                     map::StereoModel{500.0, 0.1, -1.0}, map::StereoModel{500.0, 0.1, NAN}})
    EXPECT_THROW(map::stereo_evidence(points, Eigen::Vector3d(0, 0, 3), std::nullopt, map::SensorModel{}, bad, 0.1),
                 UsageError);
  EXPECT_THROW(map::parse_evidence_model("gaussian"), UsageError);
}

TEST(StereoEvidence, ParametersComeFromTheOptionsElseTheCloud) {
  io::PointCloud cloud;
  EXPECT_EQ(map::stereo_model_for(cloud, {}).focal_px, map::StereoModel{}.focal_px);
  cloud.stereo = io::StereoSource{700.0, 0.1, -1.0};  // a matcher's cloud: no disparity error known
  map::InsertOptions options;
  map::StereoModel m = map::stereo_model_for(cloud, options);
  EXPECT_EQ(m.focal_px, 700.0);
  EXPECT_EQ(m.baseline_m, 0.1);
  EXPECT_EQ(m.disparity_sigma_px, map::StereoModel{}.disparity_sigma_px);
  cloud.stereo->disparity_sigma_px = 0.7;
  options.baseline_m = 0.3;
  m = map::stereo_model_for(cloud, options);
  EXPECT_EQ(m.focal_px, 700.0);
  EXPECT_EQ(m.baseline_m, 0.3);
  EXPECT_EQ(m.disparity_sigma_px, 0.7);
}

TEST(StereoEvidence, OptionsAreCheckedWithoutACloud) {
  map::InsertOptions options;
  EXPECT_NO_THROW(options.validate());
  options.evidence = map::EvidenceModel::stereo;
  EXPECT_NO_THROW(options.validate());  // the defaults, the paper's camera
  options.baseline_m = 0.0;
  EXPECT_THROW(options.validate(), UsageError);
  options.evidence = map::EvidenceModel::constant;  // the stereo parameters are not used then
  EXPECT_NO_THROW(options.validate());
  options.supersede_m = 10.5;
  EXPECT_THROW(options.validate(), UsageError);
  options.supersede_m = NAN;
  EXPECT_THROW(options.validate(), UsageError);
  options.supersede_m = 0.5;
  options.model.p_hit = 1.5;
  EXPECT_THROW(options.validate(), UsageError);
}
