#pragma once
// The pinhole stereo camera shared by cam-sim (rendering), stereo2cloud
// (reprojection) and oct-infogain (which rays a view casts). The paper's
// camera is the default: 1024 x 768, baseline 0.12 m, about 60 x 47 degrees.

#include <Eigen/Core>
#include <cmath>

namespace auvsurvey::sensors {

struct CameraModel {
  int width = 1024;
  int height = 768;
  double fx = 886.8;  // pixels; 1024 px over 60 degrees horizontally
  double fy = 886.8;
  double cx = 511.5;
  double cy = 383.5;
  double baseline = 0.12;  // metres, right camera at +x of the left

  // Square pixels, principal point at the image centre.
  static CameraModel from_fov(int width, int height, double horizontal_fov_rad, double baseline = 0.12) {
    CameraModel c;
    c.width = width;
    c.height = height;
    c.fx = c.fy = 0.5 * width / std::tan(0.5 * horizontal_fov_rad);
    c.cx = 0.5 * (width - 1);
    c.cy = 0.5 * (height - 1);
    c.baseline = baseline;
    return c;
  }
  double horizontal_fov() const { return 2.0 * std::atan(0.5 * width / fx); }
  double vertical_fov() const { return 2.0 * std::atan(0.5 * height / fy); }
  // Unit ray through pixel (u, v) (pixel centres at integers) in the camera frame.
  Eigen::Vector3d ray(double u, double v) const {
    return Eigen::Vector3d((u - cx) / fx, (v - cy) / fy, 1.0).normalized();
  }
  // Stereo depth standard deviation at depth z for a disparity error of sigma_d pixels.
  double depth_sigma(double z, double sigma_disparity_px) const { return z * z / (fx * baseline) * sigma_disparity_px; }
};

}  // namespace auvsurvey::sensors
