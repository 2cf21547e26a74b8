#pragma once
// Dense stereo: rectification, OpenCV semi-global matching, and the
// reprojection of disparities to a point cloud in the world frame.

#include <cstddef>
#include <string>
#include <vector>

#include "auvsurvey/core/pose.hpp"
#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/io/pcd.hpp"
#include "auvsurvey/sensors/image.hpp"
#include "auvsurvey/sensors/stereo_calibration.hpp"

namespace auvsurvey::sensors {

// OpenCV StereoSGBM's modes: MODE_SGBM (5 directions), MODE_HH (8, full
// memory), MODE_SGBM_3WAY (faster), MODE_HH4.
enum class SgbmMode { sgbm, hh, sgbm3way, hh4 };
SgbmMode parse_sgbm_mode(const std::string& text);

// What to do about the left image's first min_disparity + num_disparities
// columns, whose search would reach past the right image's left edge, so SGBM
// never matches them (96 of 320 columns of a StereoPi pair at the defaults).
//   none: leave them without disparity (StereoResult says how many);
//   pad:  pad both images on the left by that width (edge pixels repeated),
//         so a pixel there is matched wherever its disparity is at most its
//         column, as the scene allows; nearer points stay unmatched.
enum class StereoBorder { none, pad };
StereoBorder parse_stereo_border(const std::string& text);

// Defaults suit 1024 x 768 underwater imagery at about 3 m with a 0.12 m
// baseline (disparity about 35 px at 3 m, 96 px reach down to about 1.1 m).
struct MatcherOptions {
  SgbmMode mode = SgbmMode::sgbm;
  int min_disparity = 0;
  int num_disparities = 96;  // a positive multiple of 16
  int block_size = 5;        // odd, 1 to 31
  int p1 = 0;                // 0: 8 x block_size^2 (grey images)
  int p2 = 0;                // 0: 32 x block_size^2
  int uniqueness = 10;       // percent
  int speckle_window = 100;  // pixels; 0 turns speckle filtering off
  int speckle_range = 2;     // pixels of disparity
  int disp12_max_diff = 1;   // OpenCV's internal left-right check; -1 off
  int pre_filter_cap = 63;
  // An explicit left-right consistency check: the right view is matched too
  // and a left disparity is kept only where the right one agrees within this
  // many pixels. Negative: off.
  double lr_check = -1.0;
  StereoBorder border = StereoBorder::none;
  void validate() const;  // throws UsageError
};

// Columns at the left of an image `width` pixels wide that the matcher
// cannot match at all: min_disparity + num_disparities with border none
// (at most the width), 0 with pad.
int unmatched_left_columns(const MatcherOptions& options, int width);

// Disparity of the left image of a rectified pair (equal sizes), in pixels,
// NaN where no match survived.
FloatImage compute_disparity(const Image8& left, const Image8& right, const MatcherOptions& options);

// Remaps both images into the rectified frame (identity when not needed).
void rectify_pair(const Image8& left, const Image8& right, const StereoCalibration& calibration, Image8& left_out,
                  Image8& right_out);

struct CloudOptions {
  double min_range = 0.0;  // metres from the camera
  double max_range = 0.0;  // 0 or less: no limit
  // Range gate: a point is kept only where its depth (along the camera's +z,
  // which for a downward camera over flat ground is its altitude) lies within
  // gate_width of expected_depth. SGBM extrapolates the seafloor's disparity
  // into blank water and mismatches in blobs larger than its speckle window;
  // those land far from the seafloor, and one such point makes a column's top
  // surface a spike. expected_depth 0: no gate.
  double expected_depth = 0.0;
  double gate_width = 0.0;  // metres either side of expected_depth
  double voxel = 0.0;       // VoxelGrid leaf, metres, on the world grid; 0: no downsampling
  // Statistical outlier removal (PCL StatisticalOutlierRemoval) after the
  // downsampling: a point whose mean distance to its outlier_neighbours
  // nearest points exceeds the cloud's mean of that distance by more than
  // outlier_std standard deviations is dropped. 0 neighbours: off.
  int outlier_neighbours = 0;
  double outlier_std = 2.0;
  bool color = true;
  void validate() const;  // throws UsageError
};

struct StereoResult {
  io::PointCloud cloud;   // world frame, VIEWPOINT = the camera pose
  FloatImage disparity;   // rectified left image, pixels, NaN = none
  FloatImage depth;       // rectified left image, metres along +z, NaN = none
  std::size_t matched_pixels = 0;
  std::size_t gated_points = 0;        // matched, in the range limits, dropped by the range gate
  std::size_t points_before_voxel = 0;
  std::size_t outlier_points = 0;      // dropped by the statistical outlier filter
  int unmatched_left_columns = 0;  // see unmatched_left_columns()
  int width = 0;                   // of the rectified images
};

// The whole pair: rectify when needed, match, reproject (OpenCV
// reprojectImageTo3D with the rectification's Q), cut to the range and the
// range gate, rotate the rectified frame back to the left camera's, place it
// by `camera_pose` (the left camera in the world, +z looking at the
// seafloor), downsample, remove statistical outliers.
StereoResult stereo_to_cloud(const Image8& left, const Image8& right, const StereoCalibration& calibration,
                             const Pose& camera_pose, const MatcherOptions& matcher, const CloudOptions& options,
                             const std::string& name);

// PCL VoxelGrid on the world grid of edge `voxel` (one centroid, with the
// mean colour, per occupied voxel); VIEWPOINT kept. Coordinates are recentred
// on a grid corner near the viewpoint first, since VoxelGrid works in float.
io::PointCloud voxel_downsample(const io::PointCloud& cloud, double voxel, const std::string& name);

// PCL StatisticalOutlierRemoval with `neighbours` nearest points and a
// threshold of mean + std_mul x standard deviation of their mean distance;
// VIEWPOINT, colours and the order of the points kept. Coordinates are
// recentred on the viewpoint first (PCL works in float). `removed`, when
// given, receives how many points were dropped.
io::PointCloud remove_statistical_outliers(const io::PointCloud& cloud, int neighbours, double std_mul,
                                           std::size_t* removed = nullptr);

// One row of a stereo pair table (auvsurvey-formats(5)): left_image,
// right_image and the pose columns. Relative image names are taken relative
// to the table's folder.
struct StereoPairRow {
  std::string left, right;
  Pose pose;
  long line = 0;
};
std::vector<StereoPairRow> read_stereo_pairs(const std::string& path);

// Matches every pair of a pair table into `folder`, one <left image stem>.pcd
// a pair (VIEWPOINT = its pose). A pair whose images differ in size is an
// Error naming the table's line.
struct PairsReport {
  std::size_t clouds = 0, points = 0;
  std::size_t gated_points = 0, outlier_points = 0;  // summed over the pairs (StereoResult)
  int unmatched_left_columns = 0, width = 0;  // of the pair with the widest unmatched band
};
PairsReport match_pair_table(const std::string& pairs_path, const StereoCalibration& calibration,
                             const MatcherOptions& matcher, const CloudOptions& cloud, const std::string& folder,
                             io::PcdEncoding encoding, const std::string& calibration_name,
                             const ProgressFn& progress = {});

// Disparity against ground truth (pixels where the truth is finite).
struct DisparityErrors {
  std::size_t truth_pixels = 0;        // ground truth present
  std::size_t matched_pixels = 0;      // ... and a disparity estimated
  double coverage = 0.0;               // matched / truth
  double median_abs_error_px = 0.0;    // over matched pixels
  double mean_abs_error_px = 0.0;
  double bad_share = 0.0;              // matched pixels off by more than the threshold
  double bad_or_missing_share = 0.0;   // ... or unmatched, over truth pixels
  double median_abs_depth_error_m = 0.0;
  double median_rel_depth_error = 0.0;  // |Z - Z_true| / Z_true
  double bad_threshold_px = 2.0;
};
DisparityErrors compare_disparity(const FloatImage& estimate, const FloatImage& truth,
                                  const RectifiedGeometry& geometry, double bad_threshold_px = 2.0);
// The figures as a CSV header and one row (auvsurvey-formats(5)).
std::string disparity_errors_csv(const DisparityErrors& errors);

}  // namespace auvsurvey::sensors
