#include "auvsurvey/sensors/stereo.hpp"

#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/quantity_error.hpp"
#include "auvsurvey/core/stderr_warnings.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/io/poses.hpp"

namespace auvsurvey::sensors {
namespace {

cv::Mat grey_of(const Image8& image) {
  cv::Mat m(image.height, image.width, image.channels == 3 ? CV_8UC3 : CV_8UC1,
            const_cast<std::uint8_t*>(image.pixels.data()));
  if (image.channels == 1) return m.clone();
  cv::Mat grey;
  cv::cvtColor(m, grey, cv::COLOR_RGB2GRAY);
  return grey;
}

cv::Mat mat_of(const Image8& image) {
  return cv::Mat(image.height, image.width, image.channels == 3 ? CV_8UC3 : CV_8UC1,
                 const_cast<std::uint8_t*>(image.pixels.data()));
}

Image8 image_of(const cv::Mat& m) {
  Image8 image;
  image.width = m.cols;
  image.height = m.rows;
  image.channels = m.channels();
  cv::Mat c = m.isContinuous() ? m : m.clone();
  image.pixels.assign(c.data, c.data + c.total() * c.channels());
  return image;
}

void check_image(const Image8& image, const char* which) {
  if (image.width <= 0 || image.height <= 0 || (image.channels != 1 && image.channels != 3) ||
      image.pixels.size() != image.size() * image.channels)
    throw Error(std::string(which) + " image is empty or malformed");
}

int cv_mode(SgbmMode mode) {
  switch (mode) {
    case SgbmMode::hh: return cv::StereoSGBM::MODE_HH;
    case SgbmMode::sgbm3way: return cv::StereoSGBM::MODE_SGBM_3WAY;
    case SgbmMode::hh4: return cv::StereoSGBM::MODE_HH4;
    default: return cv::StereoSGBM::MODE_SGBM;
  }
}

cv::Mat match(const cv::Mat& left, const cv::Mat& right, const MatcherOptions& o) {
  const int area = o.block_size * o.block_size;
  auto sgbm = cv::StereoSGBM::create(o.min_disparity, o.num_disparities, o.block_size, o.p1 > 0 ? o.p1 : 8 * area,
                                     o.p2 > 0 ? o.p2 : 32 * area, o.disp12_max_diff, o.pre_filter_cap, o.uniqueness,
                                     o.speckle_window, o.speckle_range, cv_mode(o.mode));
  cv::Mat disparity;
  const int pad = o.border == StereoBorder::pad ? std::max(0, o.min_disparity + o.num_disparities) : 0;
  if (pad == 0) {
    sgbm->compute(left, right, disparity);
    return disparity;  // CV_16S, 16 x pixels; below min_disparity: no match
  }
  cv::Mat left_padded, right_padded;
  cv::copyMakeBorder(left, left_padded, 0, 0, pad, 0, cv::BORDER_REPLICATE);
  cv::copyMakeBorder(right, right_padded, 0, 0, pad, 0, cv::BORDER_REPLICATE);
  sgbm->compute(left_padded, right_padded, disparity);
  return disparity(cv::Rect(pad, 0, left.cols, left.rows)).clone();
}

double median_of(std::vector<double>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  double m = v[mid];
  if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + mid));
  return m;
}

// A cloud with `cloud`'s viewpoint and stereo record and no points, for a
// filter to fill.
io::PointCloud without_points(const io::PointCloud& cloud) {
  io::PointCloud result;
  result.viewpoint_position = cloud.viewpoint_position;
  result.viewpoint_orientation = cloud.viewpoint_orientation;
  result.has_viewpoint = cloud.has_viewpoint;
  result.stereo = cloud.stereo;
  return result;
}

}  // namespace

SgbmMode parse_sgbm_mode(const std::string& text) {
  if (text == "sgbm") return SgbmMode::sgbm;
  if (text == "hh") return SgbmMode::hh;
  if (text == "sgbm3way") return SgbmMode::sgbm3way;
  if (text == "hh4") return SgbmMode::hh4;
  throw UsageError("unknown SGBM mode '" + text + "' (sgbm, hh, sgbm3way or hh4)");
}

StereoBorder parse_stereo_border(const std::string& text) {
  if (text == "none") return StereoBorder::none;
  if (text == "pad") return StereoBorder::pad;
  throw UsageError("unknown border policy '" + text + "' (none or pad)");
}

int unmatched_left_columns(const MatcherOptions& options, int width) {
  if (options.border == StereoBorder::pad) return 0;
  return std::clamp(options.min_disparity + options.num_disparities, 0, std::max(0, width));
}

void MatcherOptions::validate() const {
  if (num_disparities <= 0 || num_disparities % 16 != 0 || num_disparities > 1024)
    throw QuantityError("num disparities", " must be a positive multiple of 16, at most 1024");
  if (block_size < 1 || block_size > 31 || block_size % 2 == 0)
    throw QuantityError("block size", " must be odd, 1 to 31");
  if (std::abs(min_disparity) > 1024) throw QuantityError("min disparity", " must be within +-1024");
  if (p1 < 0) throw QuantityError("p1", " must not be negative (SGBM's smoothness penalty; 0: 8 x block size^2)");
  if (p2 < 0) throw QuantityError("p2", " must not be negative (SGBM's smoothness penalty; 0: 32 x block size^2)");
  const int area = block_size * block_size;
  if ((p2 > 0 ? p2 : 32 * area) <= (p1 > 0 ? p1 : 8 * area))
    throw QuantityError("p2", " must be larger than P1 (SGBM's penalties for large and small disparity steps)");
  if (uniqueness < 0 || uniqueness > 100) throw QuantityError("uniqueness", " must be 0 to 100 percent");
  if (speckle_window < 0 || speckle_range < 0) throw UsageError("speckle window and range must not be negative");
  if (pre_filter_cap < 1 || pre_filter_cap > 63) throw UsageError("pre-filter cap must be 1 to 63");
  if (!std::isfinite(lr_check)) throw QuantityError("lr check", " must be a number");
}

FloatImage compute_disparity(const Image8& left, const Image8& right, const MatcherOptions& options) {
  options.validate();
  check_image(left, "left");
  check_image(right, "right");
  if (left.width != right.width || left.height != right.height)
    throw Error("left image is " + std::to_string(left.width) + " x " + std::to_string(left.height) +
                ", right image is " + std::to_string(right.width) + " x " + std::to_string(right.height));
  if (left.width <= options.num_disparities + options.block_size)
    throw Error("image of " + std::to_string(left.width) + " pixels is too narrow for " +
                std::to_string(options.num_disparities) + " disparities");
  const cv::Mat l = grey_of(left), r = grey_of(right);
  cv::Mat disparity;
  cv::Mat right_disparity;
  try {
    disparity = match(l, r, options);
    if (options.lr_check >= 0.0) {
      // The right view's disparity: match the mirrored pair, mirror back.
      cv::Mat lf, rf;
      cv::flip(l, lf, 1);
      cv::flip(r, rf, 1);
      cv::flip(match(rf, lf, options), right_disparity, 1);
    }
  } catch (const cv::Exception& e) {
    throw Error("stereo matching failed: " + e.err);
  }
  FloatImage out;
  out.width = left.width;
  out.height = left.height;
  out.values.assign(left.size(), std::numeric_limits<float>::quiet_NaN());
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      const int raw = disparity.at<std::int16_t>(y, x);
      if (raw < options.min_disparity * 16) continue;
      const float d = raw / 16.0f;
      if (options.lr_check >= 0.0) {
        const int xr = static_cast<int>(std::lround(x - d));
        if (xr < 0 || xr >= out.width) continue;
        const int raw_r = right_disparity.at<std::int16_t>(y, xr);
        if (raw_r < options.min_disparity * 16 || std::abs(raw_r / 16.0 - d) > options.lr_check) continue;
      }
      out.at(x, y) = d;
    }
  return out;
}

void rectify_pair(const Image8& left, const Image8& right, const StereoCalibration& calib, Image8& left_out,
                  Image8& right_out) {
  if (!needs_rectification(calib)) {
    left_out = left;
    right_out = right;
    return;
  }
  if (!calib.has_rectification) throw Error("calibration has no rectification");
  auto to_cv = [](const auto& e) {
    cv::Mat m(static_cast<int>(e.rows()), static_cast<int>(e.cols()), CV_64F);
    for (int r = 0; r < m.rows; ++r)
      for (int c = 0; c < m.cols; ++c) m.at<double>(r, c) = e(r, c);
    return m;
  };
  auto vec = [](const std::vector<double>& d) { return cv::Mat(d, true).reshape(1, 1); };
  const cv::Size size(left.width, left.height);
  try {
    auto remap_one = [&](const Image8& in, const Eigen::Matrix3d& M, const std::vector<double>& D,
                         const Eigen::Matrix3d& R, const Eigen::Matrix<double, 3, 4>& P) {
      cv::Mat map_x, map_y, out;
      cv::initUndistortRectifyMap(to_cv(M), vec(D), to_cv(R), to_cv(P), size, CV_32FC1, map_x, map_y);
      cv::remap(mat_of(in), out, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
      return image_of(out);
    };
    left_out = remap_one(left, calib.M1, calib.D1, calib.R1, calib.P1);
    right_out = remap_one(right, calib.M2, calib.D2, calib.R2, calib.P2);
  } catch (const cv::Exception& e) {
    throw Error("rectification failed: " + e.err);
  }
}

StereoResult stereo_to_cloud(const Image8& left, const Image8& right, const StereoCalibration& calibration,
                             const Pose& camera_pose, const MatcherOptions& matcher, const CloudOptions& options,
                             const std::string& name) {
  check_image(left, "left");
  check_image(right, "right");
  if (left.width != right.width || left.height != right.height)
    throw Error(name, "left image is " + std::to_string(left.width) + " x " + std::to_string(left.height) +
                          ", right image is " + std::to_string(right.width) + " x " + std::to_string(right.height));
  options.validate();
  StereoCalibration calib = calibration;
  complete_rectification(calib, left.width, left.height, name);
  const RectifiedGeometry g = rectified_geometry(calib, name);

  Image8 rl, rr;
  rectify_pair(left, right, calib, rl, rr);
  StereoResult result;
  result.disparity = compute_disparity(rl, rr, matcher);
  result.width = rl.width;
  result.unmatched_left_columns = unmatched_left_columns(matcher, rl.width);

  cv::Mat disparity(rl.height, rl.width, CV_32F, result.disparity.values.data());
  cv::Mat Q = cv::Mat::zeros(4, 4, CV_64F);
  Q.at<double>(0, 0) = Q.at<double>(1, 1) = 1.0;
  Q.at<double>(0, 3) = -g.cx;
  Q.at<double>(1, 3) = -g.cy;
  Q.at<double>(2, 3) = g.f;
  Q.at<double>(3, 2) = 1.0 / g.baseline;
  Q.at<double>(3, 3) = g.doffs / g.baseline;
  cv::Mat xyz;
  try {
    cv::reprojectImageTo3D(disparity, xyz, Q, false, CV_32F);
  } catch (const cv::Exception& e) {
    throw Error(name, "reprojection failed: " + e.err);
  }

  // Rectified left frame -> left camera frame (x_rect = R1 x_cam) -> world.
  const Eigen::Matrix3d rect_to_camera = calib.R1.transpose();
  const Eigen::Isometry3d camera_to_world = camera_pose.isometry();
  const double max_range = options.max_range > 0.0 ? options.max_range : std::numeric_limits<double>::infinity();
  const bool gate = options.expected_depth > 0.0;
  result.depth.width = rl.width;
  result.depth.height = rl.height;
  result.depth.values.assign(rl.size(), std::numeric_limits<float>::quiet_NaN());
  std::vector<Eigen::Vector3d> points;
  std::vector<std::uint32_t> colors;
  for (int y = 0; y < rl.height; ++y)
    for (int x = 0; x < rl.width; ++x) {
      if (!std::isfinite(result.disparity.at(x, y))) continue;
      ++result.matched_pixels;
      const cv::Vec3f p = xyz.at<cv::Vec3f>(y, x);
      const Eigen::Vector3d rect(p[0], p[1], p[2]);
      if (!rect.allFinite() || rect.z() <= 0.0) continue;
      const double range = rect.norm();
      if (range < options.min_range || range > max_range) continue;
      const Eigen::Vector3d in_camera = rect_to_camera * rect;
      if (gate && std::abs(in_camera.z() - options.expected_depth) > options.gate_width) {
        ++result.gated_points;
        continue;
      }
      result.depth.at(x, y) = static_cast<float>(rect.z());
      points.push_back(camera_to_world * in_camera);
      if (options.color) {
        const std::uint8_t* px = &rl.pixels[(static_cast<std::size_t>(y) * rl.width + x) * rl.channels];
        const std::uint32_t r = px[0], gch = rl.channels == 3 ? px[1] : px[0], b = rl.channels == 3 ? px[2] : px[0];
        colors.push_back((r << 16) | (gch << 8) | b);
      }
    }
  result.points_before_voxel = points.size();

  io::PointCloud& cloud = result.cloud;
  cloud.points = std::move(points);
  cloud.rgb = std::move(colors);
  cloud.viewpoint_position = camera_pose.position;
  cloud.viewpoint_orientation = camera_pose.orientation;
  cloud.has_viewpoint = true;
  cloud.stereo = io::StereoSource{g.f, g.baseline, -1.0};  // SGBM's own error is not known here
  if (options.voxel > 0.0) cloud = voxel_downsample(cloud, options.voxel, name);
  // After the downsampling, so that the neighbours of a point are those of
  // the seafloor's own spacing (the raw cloud is many times denser near the
  // camera than far from it) and the search runs over a few thousand points.
  if (options.outlier_neighbours > 0)
    cloud = remove_statistical_outliers(cloud, options.outlier_neighbours, options.outlier_std, &result.outlier_points);
  return result;
}

void CloudOptions::validate() const {
  if (!(min_range >= 0.0) || !std::isfinite(max_range) || !(voxel >= 0.0) || !std::isfinite(voxel) ||
      !std::isfinite(min_range))
    throw UsageError("ranges and voxel size must be finite and not negative");
  if (!(expected_depth >= 0.0) || !std::isfinite(expected_depth))
    throw QuantityError("expected range", " must be 0 (no gate) or a positive distance");
  if (expected_depth > 0.0 && (!(gate_width > 0.0) || !std::isfinite(gate_width)))
    throw QuantityError("range gate", " must be a positive distance");
  if (outlier_neighbours < 0 || outlier_neighbours > 1000)
    throw QuantityError("outlier neighbours", " must be 0 (off) to 1000");
  if (!(outlier_std > 0.0) || !std::isfinite(outlier_std)) throw QuantityError("outlier std", " must be positive");
}

io::PointCloud remove_statistical_outliers(const io::PointCloud& cloud, int neighbours, double std_mul,
                                           std::size_t* removed) {
  if (neighbours < 1 || neighbours > 1000) throw QuantityError("outlier neighbours", " must be 1 to 1000");
  if (!(std_mul > 0.0) || !std::isfinite(std_mul)) throw QuantityError("outlier std", " must be positive");
  if (removed) *removed = 0;
  // PCL's filter keeps every point of a cloud no larger than its neighbourhood.
  if (cloud.points.size() <= static_cast<std::size_t>(neighbours)) return cloud;
  const bool color = cloud.rgb.size() == cloud.points.size();
  const Eigen::Vector3d anchor = cloud.has_viewpoint ? cloud.viewpoint_position : cloud.points.front();
  pcl::PointCloud<pcl::PointXYZ>::Ptr in(new pcl::PointCloud<pcl::PointXYZ>);
  in->points.resize(cloud.points.size());
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    const Eigen::Vector3d local = cloud.points[i] - anchor;
    in->points[i] = pcl::PointXYZ(static_cast<float>(local.x()), static_cast<float>(local.y()),
                                  static_cast<float>(local.z()));
  }
  in->width = static_cast<std::uint32_t>(in->points.size());
  in->height = 1;
  pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor;
  sor.setInputCloud(in);
  sor.setMeanK(neighbours);
  sor.setStddevMulThresh(std_mul);
  pcl::Indices kept;
  {
    // PCL warns on stderr (a neighbour search that failed keeps no point).
    const StderrWarnings messages("outlier removal: ");
    sor.filter(kept);  // in input order
  }
  io::PointCloud result = without_points(cloud);
  result.points.reserve(kept.size());
  for (const auto i : kept) {
    result.points.push_back(cloud.points[static_cast<std::size_t>(i)]);
    if (color) result.rgb.push_back(cloud.rgb[static_cast<std::size_t>(i)]);
  }
  if (removed) *removed = cloud.points.size() - result.points.size();
  return result;
}

io::PointCloud voxel_downsample(const io::PointCloud& cloud, double voxel, const std::string& name) {
  if (!(voxel > 0.0) || !std::isfinite(voxel)) throw UsageError("voxel size must be positive");
  if (cloud.points.empty()) return cloud;
  const bool color = cloud.rgb.size() == cloud.points.size();
  const Eigen::Vector3d anchor = (cloud.viewpoint_position / voxel).array().floor().matrix() * voxel;
  Eigen::Vector3d lo = cloud.points.front(), hi = cloud.points.front();
  for (const auto& p : cloud.points) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const Eigen::Vector3d cells = ((hi - lo) / voxel).array().floor() + 1.0;
  // VoxelGrid indexes voxels with a 32-bit integer and silently returns its
  // input when they overflow it.
  if (cells.x() * cells.y() * cells.z() > static_cast<double>(std::numeric_limits<std::int32_t>::max()))
    throw Error(name, "the cloud spans too many voxels of " + std::to_string(voxel) +
                          " m for downsampling; limit it with a maximum range");
  pcl::PointCloud<pcl::PointXYZRGB>::Ptr in(new pcl::PointCloud<pcl::PointXYZRGB>);
  in->points.resize(cloud.points.size());
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    const Eigen::Vector3d local = cloud.points[i] - anchor;
    auto& q = in->points[i];
    q.x = static_cast<float>(local.x());
    q.y = static_cast<float>(local.y());
    q.z = static_cast<float>(local.z());
    const std::uint32_t c = color ? cloud.rgb[i] : 0u;
    q.r = (c >> 16) & 0xFF;
    q.g = (c >> 8) & 0xFF;
    q.b = c & 0xFF;
  }
  in->width = static_cast<std::uint32_t>(in->points.size());
  in->height = 1;
  pcl::PointCloud<pcl::PointXYZRGB> out;
  pcl::VoxelGrid<pcl::PointXYZRGB> grid;
  grid.setInputCloud(in);
  const float leaf = static_cast<float>(voxel);
  grid.setLeafSize(leaf, leaf, leaf);
  grid.setDownsampleAllData(color);
  {
    // PCL's float arithmetic may still find the voxels too many, print so
    // and return the cloud unfiltered: a warning, in PCL's words.
    const StderrWarnings messages(name + ": ");
    grid.filter(out);
  }
  io::PointCloud result = without_points(cloud);
  result.points.reserve(out.size());
  for (const auto& q : out.points) {
    result.points.push_back(anchor + Eigen::Vector3d(q.x, q.y, q.z));
    if (color) result.rgb.push_back((std::uint32_t(q.r) << 16) | (std::uint32_t(q.g) << 8) | q.b);
  }
  return result;
}

std::vector<StereoPairRow> read_stereo_pairs(const std::string& path) {
  const io::CsvTable table = io::CsvTable::read(path);
  if (table.rows() == 0) throw Error(table.name(), "stereo pair table has no rows");
  const std::size_t left = table.column("left_image"), right = table.column("right_image");
  const std::filesystem::path folder = path == "-" ? std::filesystem::path() : std::filesystem::path(path).parent_path();
  auto resolve = [&](const std::string& n) {
    const std::filesystem::path p(n);
    return p.is_absolute() ? n : (folder / p).string();
  };
  std::vector<StereoPairRow> rows;
  for (std::size_t r = 0; r < table.rows(); ++r) {
    StereoPairRow row;
    row.line = table.line_of(r);
    if (table.field(r, left).empty() || table.field(r, right).empty())
      throw Error(table.name(), row.line, "left_image and right_image must both be given");
    row.left = resolve(std::string(table.field(r, left)));
    row.right = resolve(std::string(table.field(r, right)));
    row.pose = io::pose_of_row(table, r);
    rows.push_back(std::move(row));
  }
  return rows;
}

DisparityErrors compare_disparity(const FloatImage& estimate, const FloatImage& truth,
                                  const RectifiedGeometry& geometry, double bad_threshold_px) {
  if (estimate.width != truth.width || estimate.height != truth.height)
    throw Error("ground truth is " + std::to_string(truth.width) + " x " + std::to_string(truth.height) +
                ", the disparity is " + std::to_string(estimate.width) + " x " + std::to_string(estimate.height));
  DisparityErrors e;
  e.bad_threshold_px = bad_threshold_px;
  std::vector<double> abs_err, depth_err, rel_err;
  double sum = 0.0;
  std::size_t bad = 0;
  for (std::size_t i = 0; i < truth.values.size(); ++i) {
    const double t = truth.values[i];
    if (!std::isfinite(t)) continue;
    ++e.truth_pixels;
    const double d = estimate.values[i];
    if (!std::isfinite(d)) continue;
    ++e.matched_pixels;
    const double err = std::abs(d - t);
    abs_err.push_back(err);
    sum += err;
    bad += err > bad_threshold_px;
    const double zt = geometry.depth(t), z = geometry.depth(d);
    if (std::isfinite(zt) && zt > 0.0 && std::isfinite(z)) {
      depth_err.push_back(std::abs(z - zt));
      rel_err.push_back(std::abs(z - zt) / zt);
    }
  }
  if (e.truth_pixels == 0) throw Error("ground truth has no valid pixel");
  e.coverage = static_cast<double>(e.matched_pixels) / e.truth_pixels;
  e.mean_abs_error_px = e.matched_pixels ? sum / e.matched_pixels : std::numeric_limits<double>::quiet_NaN();
  e.median_abs_error_px = median_of(abs_err);
  e.bad_share = e.matched_pixels ? static_cast<double>(bad) / e.matched_pixels : std::numeric_limits<double>::quiet_NaN();
  e.bad_or_missing_share = static_cast<double>(bad + (e.truth_pixels - e.matched_pixels)) / e.truth_pixels;
  e.median_abs_depth_error_m = median_of(depth_err);
  e.median_rel_depth_error = median_of(rel_err);
  return e;
}

PairsReport match_pair_table(const std::string& pairs_path, const StereoCalibration& calibration,
                             const MatcherOptions& matcher, const CloudOptions& cloud, const std::string& folder,
                             io::PcdEncoding encoding, const std::string& calibration_name,
                             const ProgressFn& progress) {
  const auto rows = read_stereo_pairs(pairs_path);
  std::filesystem::create_directories(folder);
  PairsReport report;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    report_progress(progress, "matching pairs", i, rows.size());
    const Image8 left = read_image(rows[i].left), right = read_image(rows[i].right);
    if (left.width != right.width || left.height != right.height)
      throw Error(pairs_path, rows[i].line,
                  "right image is " + std::to_string(right.width) + " x " + std::to_string(right.height) +
                      ", the left " + std::to_string(left.width) + " x " + std::to_string(left.height));
    const StereoResult result = stereo_to_cloud(left, right, calibration, rows[i].pose, matcher, cloud, calibration_name);
    const std::string target =
        (std::filesystem::path(folder) / (std::filesystem::path(rows[i].left).stem().string() + ".pcd")).string();
    io::write_pcd_file(target, result.cloud, encoding);
    ++report.clouds;
    report.points += result.cloud.points.size();
    report.gated_points += result.gated_points;
    report.outlier_points += result.outlier_points;
    if (result.unmatched_left_columns * std::max(1, report.width) >= report.unmatched_left_columns * result.width) {
      report.unmatched_left_columns = result.unmatched_left_columns;
      report.width = result.width;
    }
  }
  report_progress(progress, "matching pairs", rows.size(), rows.size());
  return report;
}

std::string disparity_errors_csv(const DisparityErrors& e) {
  std::ostringstream csv;
  io::CsvWriter w(csv, {"truth_pixels", "matched_pixels", "coverage", "median_abs_error_px", "mean_abs_error_px",
                        "bad_threshold_px", "bad_share", "bad_or_missing_share", "median_abs_depth_error_m",
                        "median_rel_depth_error"});
  w << e.truth_pixels << e.matched_pixels << e.coverage << e.median_abs_error_px << e.mean_abs_error_px
    << e.bad_threshold_px << e.bad_share << e.bad_or_missing_share << e.median_abs_depth_error_m
    << e.median_rel_depth_error;
  w.end_row();
  return csv.str();
}

}  // namespace auvsurvey::sensors
