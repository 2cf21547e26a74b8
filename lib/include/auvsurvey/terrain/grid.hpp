#pragma once
// Conversions between the terrain's DEM and mesh, and DEM-based rugosity.

#include <cstddef>
#include <functional>
#include <vector>

#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/io/mesh.hpp"
#include "auvsurvey/io/raster.hpp"

namespace auvsurvey::terrain {

// A triangle mesh over the DEM's cell centres (band 0): two triangles a cell
// quad whose four corners have a height, one where exactly three do.
// Triangles are counter-clockwise seen from above.
io::TriangleMesh mesh_from_dem(const io::Raster& dem);

// Top surface of a mesh: the highest point of any triangle over each cell
// centre of a grid, NaN where no triangle covers it.
io::Raster rasterise_top_surface(const io::TriangleMesh& mesh, double x_min, double y_max, double cell,
                                 std::size_t cols, std::size_t rows);

// Surface-area rugosity of a DEM in square windows of `window_m` (rounded to
// whole cells): the area of the DEM's triangulated surface over the window
// divided by the area of its projection onto the window's least-squares
// plane (Friedman et al. 2012). One cell a window; NaN where fewer than
// `min_valid` of the window's cell quads have a surface.
io::Raster dem_rugosity(const io::Raster& dem, double window_m, double min_valid = 0.5);

// The mean of band 0 over the same windows as dem_rugosity (no-data cells
// ignored; NaN where a window has none): e.g. the reef weight of each
// rugosity window.
io::Raster window_mean(const io::Raster& raster, double window_m);

// The DEM averaged over a square of `width_m` around each cell (no-data cells
// ignored): what a sonar footprint of that size can resolve.
io::Raster smooth_dem(const io::Raster& dem, double width_m);

struct Summary {
  std::size_t count = 0;  // finite values
  double min = 0, p05 = 0, median = 0, p95 = 0, max = 0, mean = 0;
};
Summary summarise(const std::vector<float>& values);

// The rugosity of reef windows (mean reef weight 0.5 or more) and of bare
// sand windows (weight 0) apart: `rugosity` is dem_rugosity's grid of
// `window_m` windows, `reef` a terrain's reef weight on its DEM's grid.
struct ReefSandRugosity {
  Summary reef, sand;
};
ReefSandRugosity rugosity_by_reef(const io::Raster& rugosity, const io::Raster& reef, double window_m);
// The same from the windows' mean reef weight (window_mean's grid).
ReefSandRugosity rugosity_by_reef_windows(const io::Raster& rugosity, const io::Raster& window_weight);

// dem_rugosity's and window_mean's grids, value for value, from a DEM given
// a band of rows at a time (one never held whole): `dem` gives the grid (its
// bands are not read). add_band(row0, rows, h, w) takes the heights of DEM
// rows row0 to row0 + rows, and of the next row where there is one (the
// last quads of a window reach it: h holds rows + 1 rows then), and with
// `weights` the reef weight of the same rows (w, rows of them); row0 and
// rows are whole windows (a multiple of window_rows()), the last band
// excepted. Bands may come in any order.
class BandedWindows {
 public:
  BandedWindows(const io::Raster& dem, double window_m, bool weights, double min_valid = 0.5);
  std::size_t window_rows() const { return k_; }
  void add_band(std::size_t row0, std::size_t rows, const float* h, const float* w);
  io::Raster rugosity;  // band "rugosity", as dem_rugosity
  io::Raster weight;    // band "reef_weight", as window_mean of the reef weight (no band without `weights`)

 private:
  io::Raster dem_;
  std::size_t k_ = 1;
  double min_valid_;
  bool weights_;
};

// Spearman rank correlation over the positions where both are finite.
double rank_correlation(const std::vector<float>& a, const std::vector<float>& b);

// Runs fn(row) for every row in [0, rows) on the machine's cores; rows are
// independent, so the result does not depend on the thread count.
void for_each_row(std::size_t rows, const std::function<void(std::size_t)>& fn, const ProgressFn& progress,
                  const std::string& stage);

}  // namespace auvsurvey::terrain
