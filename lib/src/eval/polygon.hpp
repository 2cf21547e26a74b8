#pragma once
// Exact clipping of a triangle against vertical half-spaces (the rugosity
// windows, the scored area). Internal to the eval stage.
#include <Eigen/Core>
#include <array>

namespace auvsurvey::eval::detail {

// A triangle clipped by four planes has at most seven corners.
struct Polygon {
  std::array<Eigen::Vector3d, 8> corners;
  int size = 0;
};

// Sutherland-Hodgman against one vertical half-space: keep where
// sign * (p[axis] - bound) <= 0. Interpolation along an edge stays on the
// triangle's plane, so the clipped polygon is exact.
inline Polygon clip(const Polygon& in, int axis, double bound, double sign) {
  Polygon out;
  for (int i = 0; i < in.size; ++i) {
    const Eigen::Vector3d& a = in.corners[i];
    const Eigen::Vector3d& b = in.corners[(i + 1) % in.size];
    const double da = sign * (a[axis] - bound), db = sign * (b[axis] - bound);
    if (da <= 0.0) out.corners[out.size++] = a;
    if ((da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0)) {
      const double t = da / (da - db);
      Eigen::Vector3d crossing = a + t * (b - a);
      crossing[axis] = bound;  // exactly on the edge, so neighbours tile without gaps
      out.corners[out.size++] = crossing;
    }
  }
  return out;
}

// The part of a polygon inside [x0, x1] x [y0, y1].
inline Polygon clip_to_box(const Polygon& in, double x0, double y0, double x1, double y1) {
  return clip(clip(clip(clip(in, 1, y0, -1.0), 1, y1, 1.0), 0, x0, -1.0), 0, x1, 1.0);
}

}  // namespace auvsurvey::eval::detail
