#pragma once
// The mesh and the texture of a surface given as functions of (x, y), over a
// DEM's extent: what a synthetic terrain and a mosaic both make from their
// own surface model, each at its own resolution.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <functional>
#include <limits>

#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/io/mesh.hpp"
#include "auvsurvey/io/raster.hpp"
#include "auvsurvey/terrain/terrain.hpp"

namespace auvsurvey::terrain::detail {

// The grids the functions below sample, without bands: the DEM's over
// [x_min, x_min + width] x [y_min, y_min + length] in cols x rows cells sized
// to tile the extent exactly (band name "height_m"), and a mesh's of cols x
// rows vertices at the cell centres of the DEM's extent.
io::Raster dem_grid(double x_min, double y_min, double width, double length, std::size_t cols, std::size_t rows);
io::Raster mesh_grid(const io::Raster& dem, std::size_t cols, std::size_t rows);
// Row r of a width x height texture draped north-up over the DEM's extent:
// width RGB pixels into `out`.
void texture_row(const io::Raster& dem, std::size_t width, std::size_t height, std::size_t r,
                 const std::function<Eigen::Vector3d(double, double)>& albedo, std::uint8_t* out);

// Terrain::height_at's bilinear height at (x, y) over the grid of `dem`
// (its bands are not read: at(row, col) gives a cell's height); NaN outside
// and next to no data.
template <class At>
double bilinear_height(const io::Raster& dem, double x, double y, const At& at) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double x_max = dem.x_min + static_cast<double>(dem.cols) * dem.dx;
  const double y_min = dem.y_max - static_cast<double>(dem.rows) * dem.dy;
  if (!(x >= dem.x_min && x <= x_max && y >= y_min && y <= dem.y_max)) return nan;
  const double u = std::clamp((x - dem.x_min) / dem.dx - 0.5, 0.0, static_cast<double>(dem.cols - 1));
  const double v = std::clamp((dem.y_max - y) / dem.dy - 0.5, 0.0, static_cast<double>(dem.rows - 1));
  const std::size_t c0 = static_cast<std::size_t>(u), r0 = static_cast<std::size_t>(v);
  const std::size_t c1 = std::min(c0 + 1, dem.cols - 1), r1 = std::min(r0 + 1, dem.rows - 1);
  const double fu = u - static_cast<double>(c0), fv = v - static_cast<double>(r0);
  double sum = 0.0;
  const std::size_t cs[2] = {c0, c1}, rs[2] = {r0, r1};
  const double wc[2] = {1.0 - fu, fu}, wr[2] = {1.0 - fv, fv};
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      const double w = wr[i] * wc[j];
      if (w == 0.0) continue;
      const double z = at(rs[i], cs[j]);
      if (std::isnan(z)) return nan;  // a cell with no surface poisons its neighbourhood
      sum += w * z;
    }
  return sum;
}

// The DEM (band "height_m") and the reef weight (band "reef_weight") of
// `terrain` over [x_min, x_min + width] x [y_min, y_min + length], cols x rows
// cells sized to tile the extent exactly; sample(x, y, z, weight) gives both
// at a cell centre.
void sample_dem(Terrain& terrain, double x_min, double y_min, double width, double length, std::size_t cols,
                std::size_t rows, const std::function<void(double, double, double&, double&)>& sample,
                const ProgressFn& progress);

// A regular grid of cols x rows vertices at the cell centres of the DEM's
// extent, heights in double (the DEM's floats would round them).
io::TriangleMesh sample_mesh(const io::Raster& dem, std::size_t cols, std::size_t rows,
                             const std::function<double(double, double)>& height, const ProgressFn& progress);

// A width x height texture draped north-up over the DEM's extent.
Texture sample_texture(const io::Raster& dem, std::size_t width, std::size_t height,
                       const std::function<Eigen::Vector3d(double, double)>& albedo, const ProgressFn& progress);

}  // namespace auvsurvey::terrain::detail
