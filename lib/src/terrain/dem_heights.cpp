// Terrain::height_at at many points, the DEM read a band of rows at a time
// (issue 28: a square kilometre's DEM at 0.1 m is 400 MB, and read_raster
// refuses more than 2^27 cells).
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "auvsurvey/terrain/terrain.hpp"
#include "sampling.hpp"

namespace auvsurvey::terrain {

namespace {
constexpr std::size_t kBandRows = 256;
}  // namespace

io::Raster dem_grid(const std::string& path) {
  io::RasterRowReader reader(terrain_files(path)[1]);
  return reader.header();
}

std::vector<double> dem_heights_at(const std::string& path, const std::vector<Eigen::Vector2d>& points) {
  const std::string tif = terrain_files(path)[1];
  io::RasterRowReader reader(tif);
  const io::Raster& grid = reader.header();
  // load_terrain keeps the band named height_m of a DEM of several; the
  // reader reads the first: elsewhere the DEM is read whole, as before.
  std::size_t height_band = 0;
  for (std::size_t b = 0; grid.band_names.size() > 1 && b < grid.band_names.size(); ++b)
    if (grid.band_names[b] == "height_m") height_band = b;
  if (height_band != 0) {
    const Terrain whole = load_terrain_dem(path);
    std::vector<double> heights(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) heights[i] = whole.height_at(points[i].x(), points[i].y());
    return heights;
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> heights(points.size(), nan);
  if (grid.cols == 0 || grid.rows == 0) return heights;
  // Each point's first row as bilinear_height takes it; the points off the
  // DEM stay NaN (its first test, before any cell is read).
  const double y_min = grid.y_max - static_cast<double>(grid.rows) * grid.dy;
  const double x_max = grid.x_min + static_cast<double>(grid.cols) * grid.dx;
  std::vector<std::size_t> order;
  std::vector<std::size_t> first_row(points.size(), 0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double x = points[i].x(), y = points[i].y();
    if (!(x >= grid.x_min && x <= x_max && y >= y_min && y <= grid.y_max)) continue;
    const double v = std::clamp((grid.y_max - y) / grid.dy - 0.5, 0.0, static_cast<double>(grid.rows - 1));
    first_row[i] = static_cast<std::size_t>(v);
    order.push_back(i);
  }
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return first_row[a] < first_row[b]; });
  // Bands of rows overlapping by one, so that a point's two rows lie in the
  // band of its first; only bands some point needs are read.
  std::vector<float> band;
  for (std::size_t k = 0; k < order.size();) {
    const std::size_t row0 = first_row[order[k]];
    const std::size_t rows = std::min(kBandRows, grid.rows - row0);
    band.resize(rows * grid.cols);
    reader.read_rows(row0, rows, band.data());
    const auto at = [&](std::size_t r, std::size_t c) { return static_cast<double>(band[(r - row0) * grid.cols + c]); };
    for (; k < order.size() && (first_row[order[k]] + 1 < row0 + rows || row0 + rows == grid.rows); ++k) {
      const std::size_t i = order[k];
      heights[i] = detail::bilinear_height(grid, points[i].x(), points[i].y(), at);
    }
  }
  return heights;
}

}  // namespace auvsurvey::terrain
