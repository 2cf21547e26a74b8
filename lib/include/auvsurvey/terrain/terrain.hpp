#pragma once
// The common terrain form: a metric triangle mesh, a DEM and a texture, z up.
// On disk a terrain is three files with one stem:
//   <stem>.ply   the mesh (binary PLY, double x y z, world metres)
//   <stem>.tif   the DEM (GeoTIFF, float32 height, NaN/nodata where no surface)
//   <stem>.png   the albedo texture, RGB, draped north-up over the DEM's extent
// so that texture pixel (c, r) of a W x H image covers
//   x = x_min + (c + 0.5) * (x_max - x_min) / W,  y = y_max - (r + 0.5) * (y_max - y_min) / H.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "auvsurvey/io/mesh.hpp"
#include "auvsurvey/io/raster.hpp"

namespace auvsurvey::terrain {

struct Texture {
  std::size_t width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // row-major, 3 bytes a pixel
  // Bilinear albedo in [0, 1] per channel at world (x, y) over the DEM extent.
  Eigen::Vector3d sample(double x, double y, double x_min, double x_max, double y_min, double y_max) const;
};

struct Terrain {
  io::TriangleMesh mesh;
  io::Raster dem;  // one band, "height_m"
  Texture texture;
  // Where the ground is reef: weight 0 (bare sand) to 1 (reef) on the DEM's
  // grid (band "reef_weight"), from the model that made the terrain; empty
  // when nothing says (a loaded terrain). Not one of the three files:
  // terrain-make --reef-mask writes it, and experiments read it to tell reef
  // windows from sand windows.
  io::Raster reef;
  double x_min() const { return dem.x_min; }
  double x_max() const { return dem.x_min + static_cast<double>(dem.cols) * dem.dx; }
  double y_min() const { return dem.y_max - static_cast<double>(dem.rows) * dem.dy; }
  double y_max() const { return dem.y_max; }
  // Bilinear DEM height at (x, y); NaN outside or on nodata.
  double height_at(double x, double y) const;
  Eigen::Vector3d albedo_at(double x, double y) const {
    return texture.sample(x, y, x_min(), x_max(), y_min(), y_max());
  }
};

// `path` may be the stem or any of the three files.
Terrain load_terrain(const std::string& path);
// The DEM alone, as load_terrain reads it (mesh and texture left empty): for
// a simulation whose ray caster reads the mesh file in chunks itself
// (sim::TiledRaycaster), so that the whole mesh is never held.
Terrain load_terrain_dem(const std::string& path);
// The DEM's grid (size, georeferencing, CRS, band names), without its bands.
io::Raster dem_grid(const std::string& path);
// Terrain::height_at of load_terrain_dem(path) at each point, the DEM read a
// band of rows at a time, so never held whole (nor limited to read_raster's
// cells): for a survey's track over a DEM of a square kilometre.
std::vector<double> dem_heights_at(const std::string& path, const std::vector<Eigen::Vector2d>& points);
// The three files (.ply, .tif, .png) of the terrain `path` names, as
// load_terrain reads them: for the check that no output replaces one.
std::vector<std::string> terrain_files(const std::string& path);
// Writes <stem>.ply, <stem>.tif and <stem>.png, each atomically.
void save_terrain(const std::string& stem, const Terrain& terrain);

}  // namespace auvsurvey::terrain
