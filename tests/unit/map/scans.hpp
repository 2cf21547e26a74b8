#pragma once
// Synthetic scans shaped like the two sensors, for map tests and benchmarks.
#include <Eigen/Core>
#include <cmath>
#include <random>
#include <vector>

namespace auvsurvey::synthetic {

inline double seafloor(double x, double y) { return 0.3 * std::sin(0.7 * x) * std::cos(0.5 * y) + 0.05 * std::sin(5 * x); }

struct Scan {
  Eigen::Vector3d origin;
  std::vector<Eigen::Vector3d> points;
};

// One multibeam ping: `beams` beams over a 60 degree swath from `altitude` above the floor.
inline Scan multibeam_ping(double x, double y, double altitude, int beams = 600) {
  Scan s;
  s.origin = Eigen::Vector3d(x, y, seafloor(x, y) + altitude);
  for (int b = 0; b < beams; ++b) {
    const double angle = (-30.0 + 60.0 * b / (beams - 1)) * M_PI / 180.0;
    const double across = s.origin.z() * std::tan(angle);
    const double px = x, py = y + across;
    s.points.emplace_back(px, py, seafloor(px, py));
  }
  return s;
}

// A downward stereo depth image: `w` x `h` points over the camera footprint.
inline Scan stereo_view(double x, double y, double altitude, int w = 256, int h = 192, unsigned seed = 1) {
  Scan s;
  s.origin = Eigen::Vector3d(x, y, seafloor(x, y) + altitude);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.005);
  const double half_w = altitude * std::tan(30.0 * M_PI / 180.0), half_h = half_w * h / w;
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      const double px = x - half_w + 2 * half_w * (c + 0.5) / w, py = y - half_h + 2 * half_h * (r + 0.5) / h;
      s.points.emplace_back(px, py, seafloor(px, py) + noise(rng));
    }
  return s;
}

}  // namespace auvsurvey::synthetic
