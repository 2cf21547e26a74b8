#pragma once
// Chessboard stereo calibration: findChessboardCorners + cornerSubPix on each
// pair, then stereoCalibrate and stereoRectify (OpenCV).

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/sensors/stereo_calibration.hpp"

namespace auvsurvey::sensors {

struct ChessboardOptions {
  int cols = 9;              // inner corners along a row
  int rows = 6;              // inner corners along a column
  double square_size = 0.0;  // metres; sets the unit of T
  bool fix_aspect_ratio = true;  // square pixels (fx = fy); false: aspect ratio estimated
  // Pairs whose reprojection RMS in either view exceeds this are dropped and
  // the calibration is redone once (a mis-detected corner spoils a whole
  // calibration); 0 keeps every pair.
  double max_view_rms = 1.0;
  void validate() const;  // throws UsageError
};

using ImagePair = std::pair<std::string, std::string>;

// The image list of an OpenCV stereo_calib.xml/.yml (a sequence "imagelist"
// of file names, left and right alternating). Relative names are taken
// relative to the list file's folder.
std::vector<ImagePair> read_image_list(const std::string& path);

struct ChessboardCalibration {
  StereoCalibration calibration;  // intrinsics, extrinsics and rectification
  double rms_px = 0.0;            // stereoCalibrate's RMS reprojection error
  double mean_row_error_px = 0.0; // |y_left - y_right| of corners after rectification
  double max_row_error_px = 0.0;
  std::size_t pairs_used = 0;
  std::vector<std::string> rejected;  // pairs where the board was not found in both
  std::vector<std::string> outliers;  // pairs dropped for a view RMS above max_view_rms
};

ChessboardCalibration calibrate_chessboard(const std::vector<ImagePair>& pairs, const ChessboardOptions& options,
                                           const ProgressFn& progress = {});

}  // namespace auvsurvey::sensors
