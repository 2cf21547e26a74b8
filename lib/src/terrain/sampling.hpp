#pragma once
// The mesh and the texture of a surface given as functions of (x, y), over a
// DEM's extent: what a synthetic terrain and a mosaic both make from their
// own surface model, each at its own resolution.

#include <Eigen/Core>
#include <cstddef>
#include <functional>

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
