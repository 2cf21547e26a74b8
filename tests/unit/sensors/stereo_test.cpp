#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <set>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/sensors/stereo.hpp"
#include "../scratch_dir.hpp"
#include "stereo_pairs.hpp"

using namespace auvsurvey;
using namespace auvsurvey::sensors;

namespace {

using unit::small_matcher;

// A seeded random texture and the view of it from a camera `disparity`
// pixels to the right: a fronto-parallel plane at Z = f b / disparity.
void shifted_pair(double disparity, Image8& left, Image8& right, int width = 256, int height = 192) {
  const cv::Mat texture = unit::random_texture(width, height, 7);
  cv::Mat map_x(height, width, CV_32F), map_y(height, width, CV_32F), l, r;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      map_x.at<float>(y, x) = static_cast<float>(x + 32);
      map_y.at<float>(y, x) = static_cast<float>(y);
    }
  cv::remap(texture, l, map_x, map_y, cv::INTER_LINEAR);
  map_x += static_cast<float>(disparity);  // right(x) = left(x + d)
  cv::remap(texture, r, map_x, map_y, cv::INTER_LINEAR);
  left = unit::rgb_of(l);
  right = unit::rgb_of(r);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

TEST(Stereo, ShiftedTextureGivesItsDisparity) {
  for (double d : {12.0, 12.5}) {
    Image8 left, right;
    shifted_pair(d, left, right);
    const FloatImage disparity = compute_disparity(left, right, small_matcher());
    std::vector<double> found;
    for (int y = 0; y < disparity.height; ++y)
      for (int x = 40; x < disparity.width; ++x)
        if (std::isfinite(disparity.at(x, y))) found.push_back(disparity.at(x, y));
    const double share = static_cast<double>(found.size()) / ((disparity.width - 40) * disparity.height);
    EXPECT_GT(share, 0.9) << "d = " << d;
    EXPECT_NEAR(median(found), d, 0.15) << "d = " << d;
  }
}

TEST(Stereo, LeftRightCheckKeepsAConsistentPlane) {
  Image8 left, right;
  shifted_pair(10.0, left, right);
  MatcherOptions m = small_matcher();
  m.lr_check = 1.0;
  const FloatImage disparity = compute_disparity(left, right, m);
  std::size_t valid = 0, right_value = 0;
  for (float v : disparity.values)
    if (std::isfinite(v)) ++valid, right_value += std::abs(v - 10.0f) < 0.5f;
  EXPECT_GT(valid, disparity.values.size() / 2);
  EXPECT_GT(right_value, valid * 99 / 100);
}

TEST(Stereo, PlaneReprojectsToItsDepthInTheWorld) {
  const CameraModel cam = CameraModel::from_fov(256, 192, 60.0 * M_PI / 180.0, 0.12);
  const StereoCalibration calib = ideal_calibration(cam);
  const double d = 12.0, depth = cam.fx * cam.baseline / d;
  Image8 left, right;
  shifted_pair(d, left, right);
  const Pose pose = downward_camera_pose(Eigen::Vector3d(10.0, 20.0, 3.0), 0.3);
  CloudOptions options;
  options.max_range = 10.0;
  const StereoResult result = stereo_to_cloud(left, right, calib, pose, small_matcher(), options, "test");
  ASSERT_GT(result.cloud.points.size(), 30000u);
  EXPECT_TRUE(result.cloud.has_viewpoint);
  EXPECT_EQ(result.cloud.viewpoint_position, pose.position);
  EXPECT_TRUE(result.cloud.viewpoint_orientation.isApprox(pose.orientation));
  EXPECT_EQ(result.cloud.rgb.size(), result.cloud.points.size());
  std::vector<double> z, depths;
  for (const auto& p : result.cloud.points) z.push_back(p.z());
  for (float v : result.depth.values)
    if (std::isfinite(v)) depths.push_back(v);
  // A downward camera at 3 m sees the plane at z = 3 - depth.
  EXPECT_NEAR(median(z), 3.0 - depth, 0.01);
  EXPECT_NEAR(median(depths), depth, 0.01);

  // Range limits cut the plane away.
  options.max_range = depth - 0.1;
  EXPECT_EQ(stereo_to_cloud(left, right, calib, pose, small_matcher(), options, "test").cloud.points.size(), 0u);

  // VoxelGrid on the world grid: one point per 5 cm voxel.
  options.max_range = 10.0;
  options.voxel = 0.05;
  const StereoResult down = stereo_to_cloud(left, right, calib, pose, small_matcher(), options, "test");
  EXPECT_LT(down.cloud.points.size(), result.cloud.points.size() / 10);
  std::set<std::tuple<long, long, long>> voxels;
  for (const auto& p : down.cloud.points)
    voxels.emplace(std::lround(std::floor(p.x() / 0.05)), std::lround(std::floor(p.y() / 0.05)),
                   std::lround(std::floor(p.z() / 0.05)));
  EXPECT_EQ(voxels.size(), down.cloud.points.size());
}

TEST(Stereo, MismatchedOrBadInputsAreErrors) {
  Image8 left, right, small;
  shifted_pair(8.0, left, right);
  shifted_pair(8.0, small, small, 200, 192);
  const StereoCalibration calib = ideal_calibration(CameraModel::from_fov(256, 192, 1.0));
  EXPECT_THROW(stereo_to_cloud(left, small, calib, Pose(), small_matcher(), {}, "t"), Error);
  EXPECT_THROW(compute_disparity(left, small, small_matcher()), Error);
  // A calibration for another image size.
  const StereoCalibration other = ideal_calibration(CameraModel::from_fov(640, 480, 1.0));
  EXPECT_THROW(stereo_to_cloud(left, right, other, Pose(), small_matcher(), {}, "t"), Error);
  MatcherOptions m = small_matcher();
  m.num_disparities = 20;
  EXPECT_THROW(m.validate(), UsageError);
  m = small_matcher();
  m.block_size = 4;
  EXPECT_THROW(m.validate(), UsageError);
  EXPECT_THROW(parse_sgbm_mode("fast"), UsageError);
}

TEST(Stereo, DisparityScoresFollowTheirDefinitions) {
  FloatImage truth, estimate;
  truth.width = estimate.width = 4;
  truth.height = estimate.height = 1;
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  truth.values = {10, 20, inf, 40};
  estimate.values = {10, 23, 5, nan};
  RectifiedGeometry g;
  g.f = 100.0;
  g.baseline = 0.1;
  g.doffs = 0.0;
  const DisparityErrors e = compare_disparity(estimate, truth, g, 2.0);
  EXPECT_EQ(e.truth_pixels, 3u);
  EXPECT_EQ(e.matched_pixels, 2u);
  EXPECT_NEAR(e.coverage, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(e.median_abs_error_px, 1.5, 1e-12);
  EXPECT_NEAR(e.bad_share, 0.5, 1e-12);
  EXPECT_NEAR(e.bad_or_missing_share, 2.0 / 3.0, 1e-12);
  // Depths 1 m and 0.5 m against 0.5 / 0.4348 m: median of {0, 0.0652}.
  EXPECT_NEAR(e.median_abs_depth_error_m, 0.5 * (0.0 + (10.0 / 20.0 - 10.0 / 23.0)), 1e-9);
}

class StereoFiles : public test_support::ScratchDirTest {};

TEST_F(StereoFiles, Disparity16BitPngIsScaledBy256) {
  FloatImage img;
  img.width = 2;
  img.height = 1;
  img.values = {1.5f, std::numeric_limits<float>::quiet_NaN()};
  // In a folder of this test's own: a fixed /tmp name races with parallel runs.
  const std::string path = this->path("disp16.png");
  write_float_image(path, img, 256.0);
  const cv::Mat back = cv::imread(path, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(back.type(), CV_16UC1);
  EXPECT_EQ(back.at<std::uint16_t>(0, 0), 384);
  EXPECT_EQ(back.at<std::uint16_t>(0, 1), 0);
}

TEST(Stereo, MiddleburyMotorcycleAgainstGroundTruth) {
  const std::string dir = std::string(AUVSURVEY_SHARED_DATA) + "/stereo-middlebury-motorcycle/";
  if (!std::filesystem::exists(dir + "disp0GT.pfm")) GTEST_SKIP() << "needs ../shared/data";
  const StereoCalibration calib =
      read_stereo_calibration(std::string(AUVSURVEY_TEST_DATA) + "/middlebury-motorcycle-x4-calib.txt");
  MatcherOptions m;
  m.num_disparities = 64;
  CloudOptions options;
  const StereoResult r = stereo_to_cloud(read_image(dir + "motorcycle_left.png"), read_image(dir + "motorcycle_right.png"),
                                         calib, Pose(), m, options, "calib");
  const DisparityErrors e = compare_disparity(r.disparity, read_pfm(dir + "disp0GT.pfm"), rectified_geometry(calib, "c"));
  EXPECT_GT(e.coverage, 0.8);
  EXPECT_LT(e.median_abs_error_px, 0.5);
  EXPECT_LT(e.bad_share, 0.1);
  EXPECT_LT(e.median_rel_depth_error, 0.01);
}

TEST(Stereo, LeftBandIsReportedAndPaddingMatchesItWhereTheSceneAllows) {
  Image8 left, right;
  shifted_pair(10.0, left, right);
  MatcherOptions none = small_matcher();
  const int band = unmatched_left_columns(none, left.width);
  EXPECT_EQ(band, 32);
  const FloatImage plain = compute_disparity(left, right, none);
  // Nothing in the reported band is matched, and matches start right after it.
  std::size_t in_band = 0, just_after = 0;
  for (int y = 0; y < plain.height; ++y) {
    for (int x = 0; x < band; ++x) in_band += std::isfinite(plain.at(x, y));
    for (int x = band; x < band + 8; ++x) just_after += std::isfinite(plain.at(x, y));
  }
  EXPECT_EQ(in_band, 0u);
  EXPECT_GT(just_after, static_cast<std::size_t>(plain.height) * 4);

  MatcherOptions pad = none;
  pad.border = StereoBorder::pad;
  EXPECT_EQ(unmatched_left_columns(pad, left.width), 0);
  const FloatImage padded = compute_disparity(left, right, pad);
  // Columns 12 .. 31 see their match in the right image (disparity 10 <= column).
  std::vector<double> band_values;
  std::size_t band_pixels = 0;
  for (int y = 8; y < padded.height - 8; ++y)
    for (int x = 12; x < band; ++x, ++band_pixels)
      if (std::isfinite(padded.at(x, y))) band_values.push_back(padded.at(x, y));
  EXPECT_GT(band_values.size(), band_pixels * 8 / 10);
  EXPECT_NEAR(median(band_values), 10.0, 0.25);
  EXPECT_EQ(parse_stereo_border("pad"), StereoBorder::pad);
  EXPECT_THROW(parse_stereo_border("wrap"), UsageError);
}
