// The stereo cloud's filters beyond SGBM's own: the range gate around the
// expected seafloor depth and PCL's statistical outlier removal.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <random>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/sensors/stereo.hpp"

#include "stereo_pairs.hpp"

using namespace auvsurvey;
using namespace auvsurvey::sensors;

namespace {

// A seeded texture seen by a rectified pair: rows above `split` at disparity
// d_top (a near plane), the rest at d_bottom.
void two_plane_pair(double d_top, double d_bottom, int split, Image8& left, Image8& right) {
  const int width = 256, height = 192;
  const cv::Mat texture = unit::random_texture(width, height, 11);
  cv::Mat lx(height, width, CV_32F), rx(height, width, CV_32F), my(height, width, CV_32F), l, r;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      lx.at<float>(y, x) = static_cast<float>(x + 32);
      rx.at<float>(y, x) = static_cast<float>(x + 32 + (y < split ? d_top : d_bottom));  // right(x) = left(x + d)
      my.at<float>(y, x) = static_cast<float>(y);
    }
  cv::remap(texture, l, lx, my, cv::INTER_LINEAR);
  cv::remap(texture, r, rx, my, cv::INTER_LINEAR);
  left = unit::rgb_of(l);
  right = unit::rgb_of(r);
}

using unit::small_matcher;

// A 40 x 40 grid of 5 cm on the plane z = 0 around `origin`, and `spikes`
// points 1 m above it.
io::PointCloud grid_with_spikes(const Eigen::Vector3d& origin, int spikes) {
  io::PointCloud cloud;
  cloud.has_viewpoint = true;
  cloud.viewpoint_position = origin + Eigen::Vector3d(1.0, 1.0, 3.0);
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) {
      cloud.points.push_back(origin + Eigen::Vector3d(0.05 * i, 0.05 * j, 0.0));
      cloud.rgb.push_back(static_cast<std::uint32_t>(i * 40 + j));
    }
  for (int k = 0; k < spikes; ++k) {
    cloud.points.push_back(origin + Eigen::Vector3d(0.3 + 0.35 * k, 0.2 + 0.3 * k, 1.0));
    cloud.rgb.push_back(0xFFFFFFu);
  }
  return cloud;
}

}  // namespace

// A disparity of 2 px lies 13 m away: without a gate the far plane spans more
// voxels of 2 mm than VoxelGrid can index (the failure survey --camera
// rendered met at frame 18), with a gate of 0.2 m around the near plane's
// depth it is dropped and the near plane kept.
TEST(StereoFilters, RangeGateKeepsTheExpectedDepthAndDropsTheRest) {
  const CameraModel cam = CameraModel::from_fov(256, 192, 60.0 * M_PI / 180.0, 0.12);
  const StereoCalibration calib = ideal_calibration(cam);
  const double d_near = 12.0, near_depth = cam.fx * cam.baseline / d_near;  // 2.22 m
  Image8 left, right;
  two_plane_pair(d_near, 2.0, 96, left, right);
  const Pose pose = downward_camera_pose(Eigen::Vector3d(0.0, 0.0, 3.0), 0.0);
  CloudOptions options;
  options.voxel = 0.002;
  EXPECT_THROW(stereo_to_cloud(left, right, calib, pose, small_matcher(), options, "test"), Error);

  options.voxel = 0.0;
  const StereoResult all = stereo_to_cloud(left, right, calib, pose, small_matcher(), options, "test");
  options.expected_depth = near_depth;
  options.gate_width = 0.2;
  const StereoResult gated = stereo_to_cloud(left, right, calib, pose, small_matcher(), options, "test");
  std::size_t near_points = 0;
  for (const auto& p : all.cloud.points) near_points += std::abs(3.0 - p.z() - near_depth) <= 0.2;
  EXPECT_GT(near_points, all.cloud.points.size() / 4);
  EXPECT_LT(near_points, all.cloud.points.size() * 3 / 4);  // both planes were matched
  EXPECT_EQ(gated.cloud.points.size(), near_points);
  EXPECT_EQ(gated.gated_points, all.cloud.points.size() - near_points);
  for (const auto& p : gated.cloud.points) EXPECT_NEAR(3.0 - p.z(), near_depth, 0.2 + 1e-9);
  // The depth image shows what was kept.
  std::size_t depth_pixels = 0;
  for (float v : gated.depth.values) depth_pixels += std::isfinite(v);
  EXPECT_EQ(depth_pixels, near_points);
  options.voxel = 0.002;
  EXPECT_NO_THROW(stereo_to_cloud(left, right, calib, pose, small_matcher(), options, "test"));
}

TEST(StereoFilters, StatisticalOutliersAreDroppedAndTheSurfaceKept) {
  // Far from the origin as well, where float coordinates would lose the grid.
  for (const Eigen::Vector3d origin : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(512345.0, 4123456.0, -35.0)}) {
    const io::PointCloud cloud = grid_with_spikes(origin, 4);
    std::size_t removed = 0;
    const io::PointCloud kept = remove_statistical_outliers(cloud, 8, 2.0, &removed);
    EXPECT_EQ(kept.points.size() + removed, cloud.points.size());
    for (const auto& p : kept.points) EXPECT_LT(p.z() - origin.z(), 0.5);  // every spike gone
    EXPECT_GE(kept.points.size(), 1600u * 95 / 100);                        // the grid kept
    // The kept points in their order, with their colours and the viewpoint.
    ASSERT_EQ(kept.rgb.size(), kept.points.size());
    for (std::size_t i = 0; i < kept.points.size(); ++i) {
      const std::uint32_t c = kept.rgb[i];
      EXPECT_EQ(kept.points[i], cloud.points[c]);
      if (i) EXPECT_GT(c, kept.rgb[i - 1]);
    }
    EXPECT_TRUE(kept.has_viewpoint);
    EXPECT_EQ(kept.viewpoint_position, cloud.viewpoint_position);
  }
  // A cloud no larger than the neighbourhood is kept whole.
  io::PointCloud tiny = grid_with_spikes(Eigen::Vector3d::Zero(), 1);
  tiny.points.resize(5);
  tiny.rgb.resize(5);
  EXPECT_EQ(remove_statistical_outliers(tiny, 8, 2.0).points.size(), 5u);
  EXPECT_THROW(remove_statistical_outliers(tiny, 0, 2.0), UsageError);
  EXPECT_THROW(remove_statistical_outliers(tiny, 8, 0.0), UsageError);
}

TEST(StereoFilters, OutlierFilterRunsInStereoToCloudAndCounts) {
  const CameraModel cam = CameraModel::from_fov(256, 192, 60.0 * M_PI / 180.0, 0.12);
  Image8 left, right;
  two_plane_pair(12.0, 12.0, 0, left, right);
  const Pose pose = downward_camera_pose(Eigen::Vector3d(0.0, 0.0, 3.0), 0.0);
  CloudOptions options;
  options.voxel = 0.01;
  const StereoResult plain = stereo_to_cloud(left, right, ideal_calibration(cam), pose, small_matcher(), options, "t");
  options.outlier_neighbours = 8;
  const StereoResult filtered = stereo_to_cloud(left, right, ideal_calibration(cam), pose, small_matcher(), options, "t");
  EXPECT_EQ(plain.outlier_points, 0u);
  EXPECT_EQ(filtered.cloud.points.size() + filtered.outlier_points, plain.cloud.points.size());
  EXPECT_GT(filtered.cloud.points.size(), plain.cloud.points.size() * 9 / 10);
}

TEST(StereoFilters, BadFilterOptionsAreUsageErrors) {
  CloudOptions o;
  EXPECT_NO_THROW(o.validate());
  o.expected_depth = 3.0;
  EXPECT_THROW(o.validate(), UsageError);  // a gate needs its width
  o.gate_width = 1.5;
  EXPECT_NO_THROW(o.validate());
  o.expected_depth = -1.0;
  EXPECT_THROW(o.validate(), UsageError);
  o = CloudOptions{};
  o.outlier_neighbours = -1;
  EXPECT_THROW(o.validate(), UsageError);
  o.outlier_neighbours = 8;
  o.outlier_std = 0.0;
  EXPECT_THROW(o.validate(), UsageError);
  o.outlier_std = std::nan("");
  EXPECT_THROW(o.validate(), UsageError);
}
