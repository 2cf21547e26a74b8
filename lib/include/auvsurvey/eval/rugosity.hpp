#pragma once
// Multi-scale rugosity of a mesh (Friedman et al. 2012): on a grid of square
// XY windows of several sizes, the surface area inside each window over the
// area of its projection onto the window's best-fit plane, and the plain ratio
// to the XY-projected area. Triangles are clipped to each window exactly
// (convex polygon clipping against the window's four vertical planes).
//
// The best-fit plane is the least-squares fit of height over the window's
// horizontal extent, z = a x + b y + c, each piece of surface weighted by its
// horizontal (XY-projected) area: the plane a DEM-based analysis fits, which
// Friedman et al. 2012 describe as the plane of best fit to the window's
// surface. A principal-axis (total least squares) plane is not used: on coral
// heads with near-vertical walls it follows the walls (a 76 degree tilt where
// the height fit has 6) and divides by a sliver. The projection is of the
// signed vector area, so rugosity = area / |n . sum(area x normal)|, which is
// never below 1 (|n . S| <= |S| <= area) and exactly 1 on a plane; a
// vertical-sided box on a plane gives its exact, finite area ratio.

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
  Eigen::Vector3d plane_normal = Eigen::Vector3d::Zero();  // that plane's unit normal (z up); NaN without one
  double coverage = 0.0;              // xy_area / window area
  // surface_area / plane_area and surface_area / xy_area; NaN without surface.
  double rugosity = 0.0;
  double xy_rugosity = 0.0;
};

// Windows of edge `size` tile `area` from area.min; a partial window at the
// far edges is dropped.
std::vector<WindowRugosity> window_rugosity(const io::TriangleMesh& mesh, const Area& area, double size);

// Columns [c0, c1) and rows [r0, r1) of that grid of windows.
struct WindowRange {
  std::size_t c0 = 0, c1 = 0, r0 = 0, r1 = 0;
};
// The most windows of one size that a caller holding a whole grid may ask
// for: 128 bytes of moments a window, so 2^21 windows is 256 MB.
constexpr std::size_t kMaxWindows = std::size_t{1} << 21;
// A grid held a part at a time (a map set's, a band of tiles at a time) must
// still be addressable: its window indices exact in a double.
constexpr std::size_t kAddressableWindows = std::size_t{1} << 53;
// The whole grid of windows of `size` over `area` (Error past `max_windows`
// windows).
WindowRange window_grid(const Area& area, double size, std::size_t max_windows = kMaxWindows);
// The windows of `range` alone, in row-major order, each bit for bit what the
// whole grid gives for it from the same faces in the same order: a map set's
// evaluation computes a tile's windows from the faces near the tile. The
// grid need only be addressable; the caller bounds the range, whose windows
// are held.
std::vector<WindowRugosity> window_rugosity(const io::TriangleMesh& mesh, const Area& area, double size,
                                            const WindowRange& range);

struct RugosityComparison {
  double size = 0.0;
  std::size_t windows = 0;     // windows both surfaces cover
  double mse = 0.0;            // of the best-fit-plane rugosity (the Friedman one); NaN when windows == 0
  double xy_mse = 0.0;         // of the XY-projected one
  double truth_mean = 0.0;     // mean ground-truth best-fit-plane rugosity over those windows
  // Over every window the truth covers, a window the estimate does not cover
  // scoring as flat ground (rugosity 1): what a map that knows nothing there
  // claims. Unlike `mse`, it compares maps that cover different ground, such
  // as camera-only maps of different paths; where the estimate covers every
  // window it equals `mse`.
  std::size_t site_windows = 0;
  double site_mse = 0.0;       // NaN when site_windows == 0
};

// `estimate` and `truth` are the same window grid; a window counts for `mse`
// when both cover at least `min_coverage` of it, and for `site_mse` when the
// truth does.
RugosityComparison compare_rugosity(const std::vector<WindowRugosity>& estimate,
                                    const std::vector<WindowRugosity>& truth, double min_coverage);

// What compare_rugosity reads of a window.
struct WindowScore {
  double coverage = 0.0, rugosity = 0.0, xy_rugosity = 0.0;
  WindowScore() = default;
  WindowScore(const WindowRugosity& w) : coverage(w.coverage), rugosity(w.rugosity), xy_rugosity(w.xy_rugosity) {}
};

// compare_rugosity a pair of windows at a time, with no grid held: pairs
// added in the grid's order give its comparison bit for bit (a map set's
// evaluation adds them a band of tiles at a time).
class RugosityTally {
 public:
  explicit RugosityTally(double min_coverage) : enough_(min_coverage - 1e-9) {}
  void add(const WindowScore& estimate, const WindowScore& truth);
  RugosityComparison result(double size) const;

 private:
  double enough_;
  std::size_t windows_ = 0, site_windows_ = 0;
  double squared_ = 0.0, xy_squared_ = 0.0, truth_sum_ = 0.0, site_squared_ = 0.0;
};

}  // namespace auvsurvey::eval
