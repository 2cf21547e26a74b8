#include <cmath>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/raster.hpp"
#include "auvsurvey/metrics/grid.hpp"

namespace auvsurvey::metrics {

// One float32 band a layer, named after it, with its unit and description;
// rows north to south as GeoTIFF has them; categories as their codes, named
// (auvsurvey-formats(5)).
void write_grid_geotiff(const std::string& path, const Grid& grid, const std::string& driver) {
  const Lattice& g = grid.lattice;
  io::Raster raster;
  raster.cols = g.nx;
  raster.rows = g.ny;
  raster.x_min = g.x_min;
  raster.y_max = g.y_min + static_cast<double>(g.ny) * g.cell;
  raster.dx = raster.dy = g.cell;
  // GDAL reads "EPSG:n" as well as WKT.
  raster.crs_wkt = grid.crs;
  for (const auto& layer : grid.layers) {
    raster.band_names.push_back(layer.name);
    raster.band_units.push_back(layer.categories.empty() ? layer_unit(layer) : std::string());
    raster.band_long_names.push_back(layer.description);
    raster.band_categories.push_back(layer.categories);
    std::vector<float> band(g.size());
    for (std::size_t row = 0; row < g.ny; ++row) {
      const std::size_t j = g.ny - 1 - row;
      for (std::size_t i = 0; i < g.nx; ++i) band[row * g.nx + i] = static_cast<float>(layer.values[j * g.nx + i]);
    }
    raster.bands.push_back(std::move(band));
  }
  io::write_raster(path, raster, driver);
}

}  // namespace auvsurvey::metrics
