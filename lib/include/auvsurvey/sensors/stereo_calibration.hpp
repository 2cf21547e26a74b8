#pragma once
// Stereo calibrations in the forms people have them:
//   - OpenCV FileStorage (YAML or XML) as stereoCalibrate / stereoRectify and
//     the OpenCV samples write them: M1 D1 M2 D2 R T and/or R1 R2 P1 P2 Q,
//     optionally image_width / image_height;
//   - Middlebury calib.txt: cam0, cam1, doffs, baseline (mm), width, height,
//     ndisp.
// Translations are held in metres.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "auvsurvey/sensors/camera.hpp"

namespace auvsurvey::sensors {

struct StereoCalibration {
  int width = 0;   // 0 when the file does not say
  int height = 0;
  // The raw (unrectified) cameras: intrinsics, distortion, and the pose of
  // the right camera relative to the left (x_right = R x_left + T).
  bool has_intrinsics = false;
  Eigen::Matrix3d M1 = Eigen::Matrix3d::Identity(), M2 = Eigen::Matrix3d::Identity();
  std::vector<double> D1, D2;
  bool has_extrinsics = false;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d T = Eigen::Vector3d::Zero();
  // Rectification: rotations into the rectified frames and the rectified
  // projections; P2(0,3) = -f * baseline.
  bool has_rectification = false;
  Eigen::Matrix3d R1 = Eigen::Matrix3d::Identity(), R2 = Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 3, 4> P1 = Eigen::Matrix<double, 3, 4>::Zero(), P2 = Eigen::Matrix<double, 3, 4>::Zero();
  // A disparity range hint in pixels (Middlebury ndisp), 0 when unknown.
  int ndisp = 0;
};

// The geometry of a rectified pair: depth Z = f * baseline / (d + doffs) for
// a disparity d = x_left - x_right in pixels.
struct RectifiedGeometry {
  int width = 0, height = 0;
  double f = 0.0;          // pixels
  double cx = 0.0, cy = 0.0;  // left principal point
  double doffs = 0.0;      // cx of the right camera minus cx of the left
  double baseline = 0.0;   // metres
  double depth(double disparity) const { return f * baseline / (disparity + doffs); }
  CameraModel camera() const;
};

// Where the file says nothing about units: FileStorage translations are taken
// as metres, a Middlebury baseline as millimetres. `unit_to_metres` > 0
// overrides that (for example 0.001 for a FileStorage calibrated in mm).
StereoCalibration read_stereo_calibration(const std::string& path, double unit_to_metres = 0.0);
// The `unit_to_metres` for a unit name: m, cm, mm, in (inches, 0.0254 m);
// auto gives 0 (the file's own convention). Throws UsageError otherwise.
double length_unit_to_metres(const std::string& unit);
StereoCalibration parse_stereo_calibration(const std::string& text, const std::string& name,
                                           double unit_to_metres = 0.0);

// Checks the calibration against the images (width x height) and fills R1 R2
// P1 P2 from M D R T when the file lacked them (OpenCV stereoRectify, zero
// disparity at infinity, alpha 0: only valid pixels in the rectified view).
// Throws Error naming `name` on a size mismatch or an absurd result.
void complete_rectification(StereoCalibration& calibration, int width, int height, const std::string& name);

// True when images must be remapped (distortion or a rectifying rotation).
bool needs_rectification(const StereoCalibration& calibration);

// The rectified geometry; checks it (finite, f > 0, 1e-4 m < baseline < 100 m)
// and throws Error naming `name` otherwise.
RectifiedGeometry rectified_geometry(const StereoCalibration& calibration, const std::string& name);

// The calibration of an ideal, already rectified pair (no distortion, right
// camera at +baseline along x), as cam-sim writes it.
StereoCalibration ideal_calibration(const CameraModel& camera);

// OpenCV FileStorage YAML with every matrix present (M1 D1 M2 D2 R T R1 R2 P1
// P2 Q, image_width, image_height), readable by read_stereo_calibration and
// by cv::FileStorage; atomic.
void write_stereo_calibration(const std::string& path, const StereoCalibration& calibration);

}  // namespace auvsurvey::sensors
