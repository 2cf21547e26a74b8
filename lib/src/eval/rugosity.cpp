#include "auvsurvey/eval/rugosity.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "polygon.hpp"

namespace auvsurvey::eval {

namespace {

using detail::clip;
using detail::Polygon;

// Ratios of areas that are at least 1 by construction (|n . S| <= |S| <= sum
// of areas), computed with rounding: within 1e-12 below 1 is 1; anything
// further below is a fault and stays visible.
double at_least_one(double ratio) { return ratio < 1.0 && ratio > 1.0 - 1e-12 ? 1.0 : ratio; }

// Moments weighted by the horizontal (XY-projected) area, dA_xy = |n_z| dA:
// the least-squares fit of height over the window's horizontal extent. A wall
// has no horizontal extent and does not tilt the fit; the surface above and
// below an overhang both count, each at its own height.
struct Accumulator {
  double area = 0.0;
  Eigen::Vector3d vector_area = Eigen::Vector3d::Zero();  // sum of area x unit normal
  double xy_weight = 0.0;                                 // integral of dA_xy
  Eigen::Vector3d first = Eigen::Vector3d::Zero();        // integral of x dA_xy
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();       // integral of x x^T dA_xy
};

void add_triangle(Accumulator& acc, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d cross = (b - a).cross(c - a);
  const double area = 0.5 * cross.norm();
  if (!(area > 0.0)) return;
  acc.area += area;
  acc.vector_area += 0.5 * cross;
  const double w = 0.5 * std::abs(cross.z());
  if (!(w > 0.0)) return;
  acc.xy_weight += w;
  const Eigen::Vector3d sum = a + b + c;
  acc.first += w * sum / 3.0;
  // The exact second moment of a triangle (z is linear on it): A/12 (sum v v^T + s s^T).
  acc.second += w / 12.0 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + sum * sum.transpose());
}

// The plane z = a x + b y + c of least area-weighted squared height error:
// the normal equations in moments about the weighted centroid.
bool fit_height_plane(const Accumulator& acc, double& a, double& b) {
  if (!(acc.xy_weight > 0.0)) return false;
  const Eigen::Vector3d m = acc.first / acc.xy_weight;
  const Eigen::Matrix3d c = acc.second / acc.xy_weight - m * m.transpose();
  const double det = c(0, 0) * c(1, 1) - c(0, 1) * c(0, 1);
  if (!(det > 1e-14 * (c(0, 0) * c(1, 1)) && det > 0.0)) return false;
  a = (c(0, 2) * c(1, 1) - c(1, 2) * c(0, 1)) / det;
  b = (c(1, 2) * c(0, 0) - c(0, 2) * c(0, 1)) / det;
  return std::isfinite(a) && std::isfinite(b);
}

// "2^21" for a power of two, else the number.
std::string count_text(std::size_t n) {
  for (int bit = 0; bit < 64; ++bit)
    if (n == std::size_t{1} << bit) return "2^" + std::to_string(bit);
  return std::to_string(n);
}

}  // namespace

WindowRange window_grid(const Area& area, double size, std::size_t max_windows) {
  if (!(size > 0.0) || !std::isfinite(size)) throw UsageError("window sizes must be positive lengths");
  validate_area(area);
  const double columns_real = std::floor(area.width() / size + 1e-9);
  const double rows_real = std::floor(area.height() / size + 1e-9);
  // The area is the data's extent unless --area says otherwise, so too many
  // is bad data.
  const std::size_t limit = std::min(max_windows, kAddressableWindows);
  if (columns_real * rows_real > static_cast<double>(limit))
    throw Error("windows of " + human_number(size) + " m over an area of " + human_number(area.width()) + " x " +
                human_number(area.height()) + " m would be more than " + count_text(limit) + " windows");
  return {0, static_cast<std::size_t>(columns_real), 0, static_cast<std::size_t>(rows_real)};
}

std::vector<WindowRugosity> window_rugosity(const io::TriangleMesh& mesh, const Area& area, double size) {
  return window_rugosity(mesh, area, size, window_grid(area, size));
}

std::vector<WindowRugosity> window_rugosity(const io::TriangleMesh& mesh, const Area& area, double size,
                                            const WindowRange& range) {
  const WindowRange grid = window_grid(area, size, kAddressableWindows);
  if (range.c1 > grid.c1 || range.r1 > grid.r1) throw Error("rugosity: windows past the area's grid");
  std::vector<WindowRugosity> windows;
  if (range.c1 <= range.c0 || range.r1 <= range.r0) return windows;
  const std::size_t columns = range.c1 - range.c0, rows = range.r1 - range.r0;
  const double c_first = static_cast<double>(range.c0), c_last = static_cast<double>(range.c1) - 1;
  const double r_first = static_cast<double>(range.r0), r_last = static_cast<double>(range.r1) - 1;

  // Moments about the area's corner: georeferenced coordinates would swamp
  // the covariance in rounding.
  const Eigen::Vector3d origin(area.min.x(), area.min.y(), 0.0);
  std::vector<Accumulator> accumulators(columns * rows);
  for (const auto& f : mesh.faces) {
    Polygon triangle;
    triangle.size = 3;
    for (int k = 0; k < 3; ++k) triangle.corners[k] = mesh.vertices[f[k]] - origin;
    Eigen::Vector2d lo = triangle.corners[0].head<2>(), hi = lo;
    for (int k = 1; k < 3; ++k) {
      lo = lo.cwiseMin(triangle.corners[k].head<2>());
      hi = hi.cwiseMax(triangle.corners[k].head<2>());
    }
    const double c0 = std::max(c_first, std::floor(lo.x() / size)), c1 = std::min(c_last, std::floor(hi.x() / size));
    const double r0 = std::max(r_first, std::floor(lo.y() / size)), r1 = std::min(r_last, std::floor(hi.y() / size));
    if (!(c0 <= c1) || !(r0 <= r1)) continue;
    for (auto r = static_cast<std::size_t>(r0); r <= static_cast<std::size_t>(r1); ++r) {
      const Polygon band = clip(clip(triangle, 1, static_cast<double>(r) * size, -1.0), 1,
                                static_cast<double>(r + 1) * size, 1.0);
      if (band.size < 3) continue;
      for (auto c = static_cast<std::size_t>(c0); c <= static_cast<std::size_t>(c1); ++c) {
        const Polygon piece = clip(clip(band, 0, static_cast<double>(c) * size, -1.0), 0,
                                   static_cast<double>(c + 1) * size, 1.0);
        Accumulator& acc = accumulators[(r - range.r0) * columns + (c - range.c0)];
        for (int k = 1; k + 1 < piece.size; ++k) add_triangle(acc, piece.corners[0], piece.corners[k], piece.corners[k + 1]);
      }
    }
  }

  windows.reserve(columns * rows);
  const double nan = std::nan("");
  for (std::size_t r = range.r0; r < range.r1; ++r)
    for (std::size_t c = range.c0; c < range.c1; ++c) {
      const Accumulator& acc = accumulators[(r - range.r0) * columns + (c - range.c0)];
      WindowRugosity w;
      w.size = size;
      w.column = c;
      w.row = r;
      w.center = area.min + Eigen::Vector2d((static_cast<double>(c) + 0.5) * size, (static_cast<double>(r) + 0.5) * size);
      w.surface_area = acc.area;
      // Signed sums: for a consistently oriented sheet the projection of the
      // vector area is the area of the surface's shadow, folds included once.
      w.xy_area = std::abs(acc.vector_area.z());
      w.coverage = w.xy_area / (size * size);
      w.rugosity = w.xy_rugosity = nan;
      w.plane_normal = Eigen::Vector3d::Constant(nan);
      double a = 0.0, b = 0.0;
      if (acc.area > 0.0 && fit_height_plane(acc, a, b)) {
        w.plane_normal = Eigen::Vector3d(-a, -b, 1.0).normalized();
        // |n . sum of vector areas| <= sum of areas: never below 1.
        w.plane_area = std::abs(acc.vector_area.dot(w.plane_normal));
        if (w.plane_area > 0.0) w.rugosity = at_least_one(acc.area / w.plane_area);
      }
      if (acc.area > 0.0 && w.xy_area > 0.0) w.xy_rugosity = at_least_one(acc.area / w.xy_area);
      windows.push_back(w);
    }
  return windows;
}

RugosityComparison compare_rugosity(const std::vector<WindowRugosity>& estimate,
                                    const std::vector<WindowRugosity>& truth, double min_coverage) {
  if (estimate.size() != truth.size()) throw Error("rugosity: the two window grids differ");
  RugosityTally tally(min_coverage);
  for (std::size_t i = 0; i < truth.size(); ++i) tally.add(estimate[i], truth[i]);
  return tally.result(truth.empty() ? 0.0 : truth.front().size);
}

// Coverage is a sum of clipped areas: a window covered exactly to the
// threshold (a height field of column centres stops half a column short of
// the area's edge, 0.95 of a 1 m window at 0.1 m) must not count on one side
// of a rounding and not on the other, as a tile or the whole area happens to
// add it up: enough_ is the threshold less 1e-9.
void RugosityTally::add(const WindowScore& e, const WindowScore& t) {
  if (t.coverage < enough_ || !std::isfinite(t.rugosity) || !std::isfinite(t.xy_rugosity)) return;
  const bool covered = e.coverage >= enough_ && std::isfinite(e.rugosity) && std::isfinite(e.xy_rugosity);
  const double claimed = covered ? e.rugosity : 1.0;
  ++site_windows_;
  site_squared_ += (claimed - t.rugosity) * (claimed - t.rugosity);
  if (!covered) return;
  ++windows_;
  squared_ += (e.rugosity - t.rugosity) * (e.rugosity - t.rugosity);
  xy_squared_ += (e.xy_rugosity - t.xy_rugosity) * (e.xy_rugosity - t.xy_rugosity);
  truth_sum_ += t.rugosity;
}

RugosityComparison RugosityTally::result(double size) const {
  RugosityComparison result;
  result.size = size;
  result.windows = windows_;
  result.site_windows = site_windows_;
  const double n = static_cast<double>(windows_);
  result.mse = windows_ ? squared_ / n : std::nan("");
  result.xy_mse = windows_ ? xy_squared_ / n : std::nan("");
  result.truth_mean = windows_ ? truth_sum_ / n : std::nan("");
  result.site_mse = site_windows_ ? site_squared_ / static_cast<double>(site_windows_) : std::nan("");
  return result;
}

}  // namespace auvsurvey::eval
