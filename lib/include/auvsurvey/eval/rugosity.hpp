#pragma once
// Multi-scale rugosity of a mesh (Friedman et al. 2012): on a grid of square
// XY windows of several sizes, the surface area inside each window over the
// area of its projection onto the window's best-fit plane, and the plain ratio
// to the XY-projected area. Triangles are clipped to each window exactly
// (convex polygon clipping against the window's four vertical planes).

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "auvsurvey/eval/geometry.hpp"
#include "auvsurvey/io/mesh.hpp"

namespace auvsurvey::eval {

struct WindowRugosity {
  double size = 0.0;                  // window edge, metres
  std::size_t column = 0, row = 0;    // window index from area.min
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double surface_area = 0.0;          // m^2 of surface inside the window
  double xy_area = 0.0;               // m^2 of that surface projected onto XY
  double plane_area = 0.0;            // m^2 of it projected onto its best-fit plane
  double coverage = 0.0;              // xy_area / window area
  // surface_area / plane_area and surface_area / xy_area; NaN without surface.
  double rugosity = 0.0;
  double xy_rugosity = 0.0;
};

// Windows of edge `size` tile `area` from area.min; a partial window at the
// far edges is dropped.
std::vector<WindowRugosity> window_rugosity(const io::TriangleMesh& mesh, const Area& area, double size);

struct RugosityComparison {
  double size = 0.0;
  std::size_t windows = 0;     // windows both surfaces cover
  double mse = 0.0;            // of the best-fit-plane rugosity; NaN when windows == 0
  double xy_mse = 0.0;         // of the XY-projected one
  double truth_mean = 0.0;     // mean ground-truth rugosity over those windows
};

// `estimate` and `truth` are the same window grid; a window counts when both
// cover at least `min_coverage` of it.
RugosityComparison compare_rugosity(const std::vector<WindowRugosity>& estimate,
                                    const std::vector<WindowRugosity>& truth, double min_coverage);

}  // namespace auvsurvey::eval
