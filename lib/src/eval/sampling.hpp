#pragma once
// The arithmetic of sample_surface (internal), shared with a map set's
// evaluation, which draws the same samples from the faces of its tiles.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <random>

namespace auvsurvey::eval::detail {

// A uniform double in [0, 1) from the top 53 bits of the engine's output.
inline double canonical(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// The point of triangle (a, b, c) that canonical numbers u (after its square
// root) and t give: uniform in the triangle (Osada et al. 2002).
inline Eigen::Vector3d point_in_triangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                         double s, double t) {
  return (1.0 - s) * a + s * (1.0 - t) * b + s * t * c;
}

}  // namespace auvsurvey::eval::detail
