#include "auvsurvey/sensors/chessboard.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/quantity_error.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/sensors/image.hpp"
#include "cv_eigen.hpp"

namespace auvsurvey::sensors {
namespace {

cv::Mat grey_mat(const Image8& image) {
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.pixels.data()));
  cv::Mat grey;
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
  return grey;
}

}  // namespace

void ChessboardOptions::validate() const {
  if (cols < 2 || rows < 2 || cols > 100 || rows > 100) throw UsageError("the board needs 2 to 100 inner corners a side");
  if (!(max_view_rms >= 0.0) || !std::isfinite(max_view_rms)) throw QuantityError("max view rms", " must not be negative");
  if (!(square_size > 0.0) || !std::isfinite(square_size) || square_size > 10.0)
    throw QuantityError("square size", " must be a positive length in metres (at most 10)");
}

std::vector<ImagePair> read_image_list(const std::string& path) {
  const std::string text = io::read_file(path, 1u << 20);
  const std::string name = display_name(path);
  if (text.empty()) throw Error(name, "empty image list");
  // (Counting '<' against '>' saw 50,000 nested tags as depth 1.)
  detail::check_filestorage_nesting(text, name, "image list");
  std::vector<std::string> names;
  try {
    cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    if (!fs.isOpened()) throw Error(name, "not an OpenCV FileStorage image list");
    cv::FileNode list = fs["imagelist"];
    if (list.empty() || !list.isSeq()) throw Error(name, "has no 'imagelist' sequence");
    for (auto it = list.begin(); it != list.end(); ++it) {
      if (!(*it).isString()) throw Error(name, "imagelist holds something other than file names");
      names.push_back(static_cast<std::string>(*it));
    }
  } catch (const cv::Exception& e) {
    throw Error(name, "malformed image list: " + e.err);
  } catch (const std::logic_error& e) {
    // OpenCV's parser lets some malformed files through to std::string.
    throw Error(name, std::string("malformed image list: ") + e.what());
  }
  if (names.empty() || names.size() % 2 != 0)
    throw Error(name, "imagelist must hold left and right names in pairs (found " + std::to_string(names.size()) + ")");
  const std::filesystem::path folder = path == "-" ? std::filesystem::path() : std::filesystem::path(path).parent_path();
  std::vector<ImagePair> pairs;
  for (std::size_t i = 0; i < names.size(); i += 2) {
    auto resolve = [&](const std::string& n) {
      const std::filesystem::path p(n);
      return p.is_absolute() ? n : (folder / p).string();
    };
    pairs.emplace_back(resolve(names[i]), resolve(names[i + 1]));
  }
  return pairs;
}

ChessboardCalibration calibrate_chessboard(const std::vector<ImagePair>& pairs, const ChessboardOptions& options,
                                           const ProgressFn& progress) {
  options.validate();
  if (pairs.empty()) throw UsageError("no image pairs to calibrate from");
  const cv::Size board(options.cols, options.rows);
  std::vector<std::vector<cv::Point2f>> left_corners, right_corners;
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<cv::Point3f> board_points;
  for (int i = 0; i < options.rows; ++i)
    for (int j = 0; j < options.cols; ++j)
      board_points.emplace_back(static_cast<float>(j * options.square_size), static_cast<float>(i * options.square_size), 0.0f);
  ChessboardCalibration result;
  std::vector<ImagePair> used;
  cv::Size size;
  try {
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      report_progress(progress, "finding corners", k, pairs.size());
      std::vector<cv::Point2f> corners[2];
      bool found = true;
      for (int side = 0; side < 2 && found; ++side) {
        const std::string& file = side == 0 ? pairs[k].first : pairs[k].second;
        const Image8 image = read_image(file);
        const cv::Size this_size(image.width, image.height);
        if (size.empty()) size = this_size;
        if (this_size != size)
          throw Error(file, "image is " + std::to_string(image.width) + " x " + std::to_string(image.height) +
                                ", the first is " + std::to_string(size.width) + " x " + std::to_string(size.height));
        const cv::Mat grey = grey_mat(image);
        found = cv::findChessboardCorners(grey, board, corners[side],
                                          cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
        if (found)
          cv::cornerSubPix(grey, corners[side], cv::Size(11, 11), cv::Size(-1, -1),
                           cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 30, 0.01));
      }
      if (!found) {
        result.rejected.push_back(pairs[k].first + " " + pairs[k].second);
        continue;
      }
      used.push_back(pairs[k]);
      left_corners.push_back(corners[0]);
      right_corners.push_back(corners[1]);
      object_points.push_back(board_points);
    }
    report_progress(progress, "finding corners", pairs.size(), pairs.size());
    if (object_points.size() < 3)
      throw Error("the board was found in both images of only " + std::to_string(object_points.size()) +
                  " pairs; at least 3 are needed");

    // Square pixels: starting from the homography's own aspect ratio and
    // then fixing it (as OpenCV's stereo_calib sample does) locks in its
    // error; on the OpenCV sample pairs that costs 0.63 px RMS against 0.47.
    const double aspect = options.fix_aspect_ratio ? 1.0 : 0.0;
    int flags = cv::CALIB_USE_INTRINSIC_GUESS | cv::CALIB_ZERO_TANGENT_DIST | cv::CALIB_SAME_FOCAL_LENGTH |
                cv::CALIB_RATIONAL_MODEL | cv::CALIB_FIX_K3 | cv::CALIB_FIX_K4 | cv::CALIB_FIX_K5;
    if (options.fix_aspect_ratio) flags |= cv::CALIB_FIX_ASPECT_RATIO;
    cv::Mat M1, M2, D1, D2, R, T, E, F, per_view;
    auto calibrate = [&] {
      M1 = cv::initCameraMatrix2D(object_points, left_corners, size, aspect);
      M2 = cv::initCameraMatrix2D(object_points, right_corners, size, aspect);
      D1.release();
      D2.release();
      return cv::stereoCalibrate(object_points, left_corners, right_corners, M1, D1, M2, D2, size, R, T, E, F,
                                 per_view, flags,
                                 cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-5));
    };
    result.rms_px = calibrate();
    if (options.max_view_rms > 0.0) {
      std::vector<std::size_t> keep;
      for (int k = 0; k < per_view.rows; ++k) {
        if (std::max(per_view.at<double>(k, 0), per_view.at<double>(k, 1)) <= options.max_view_rms) keep.push_back(k);
        else result.outliers.push_back(used[k].first + " " + used[k].second);
      }
      if (!result.outliers.empty() && keep.size() >= 3) {
        auto subset = [&](auto& v) {
          std::remove_reference_t<decltype(v)> out;
          for (std::size_t k : keep) out.push_back(v[k]);
          v = std::move(out);
        };
        subset(object_points);
        subset(left_corners);
        subset(right_corners);
        result.rms_px = calibrate();
      } else {
        result.outliers.clear();
      }
    }
    result.pairs_used = object_points.size();
    cv::Mat R1, R2, P1, P2, Q;
    cv::stereoRectify(M1, D1, M2, D2, size, R, T, R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, 0.0);

    // How well rectification aligns rows: the same corner in both views
    // should land on the same rectified row.
    double sum = 0.0;
    std::size_t count = 0;
    for (std::size_t k = 0; k < left_corners.size(); ++k) {
      std::vector<cv::Point2f> l, r;
      cv::undistortPoints(left_corners[k], l, M1, D1, R1, P1);
      cv::undistortPoints(right_corners[k], r, M2, D2, R2, P2);
      for (std::size_t i = 0; i < l.size(); ++i) {
        const double dy = std::abs(l[i].y - r[i].y);
        sum += dy;
        result.max_row_error_px = std::max(result.max_row_error_px, dy);
        ++count;
      }
    }
    result.mean_row_error_px = sum / static_cast<double>(count);

    StereoCalibration& c = result.calibration;
    c.width = size.width;
    c.height = size.height;
    c.has_intrinsics = c.has_extrinsics = c.has_rectification = true;
    c.M1 = detail::to_eigen<3, 3>(M1);
    c.M2 = detail::to_eigen<3, 3>(M2);
    c.D1.assign(D1.begin<double>(), D1.end<double>());
    c.D2.assign(D2.begin<double>(), D2.end<double>());
    c.R = detail::to_eigen<3, 3>(R);
    c.T = detail::to_eigen<3, 1>(T);
    c.R1 = detail::to_eigen<3, 3>(R1);
    c.R2 = detail::to_eigen<3, 3>(R2);
    c.P1 = detail::to_eigen<3, 4>(P1);
    c.P2 = detail::to_eigen<3, 4>(P2);
  } catch (const cv::Exception& e) {
    throw Error("calibration failed: " + e.err);
  }
  if (!std::isfinite(result.rms_px)) throw Error("calibration did not converge");
  return result;
}

}  // namespace auvsurvey::sensors
