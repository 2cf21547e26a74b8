#pragma once
// Rasters through GDAL: any GDAL-readable DEM in; GeoTIFF out (one band a
// layer, float32, nodata NaN, the CRS when known) for QGIS.
// Georeferencing is north-up: cell (col, row) has its centre at
//   x = x_min + (col + 0.5) * dx,   y = y_max - (row + 0.5) * dy.

#include <string>
#include <vector>

namespace auvsurvey::io {

struct Raster {
  std::size_t cols = 0, rows = 0;
  double x_min = 0.0, y_max = 0.0;  // outer corner of cell (0, 0)
  double dx = 1.0, dy = 1.0;        // cell size, positive
  std::string crs_wkt;              // empty when unknown
  std::vector<std::string> band_names;
  // bands[b][row * cols + col]; NaN marks no data.
  std::vector<std::vector<float>> bands;

  double x_of(std::size_t col) const { return x_min + (static_cast<double>(col) + 0.5) * dx; }
  double y_of(std::size_t row) const { return y_max - (static_cast<double>(row) + 0.5) * dy; }
};

// Reads every band of any GDAL raster; nodata values become NaN.
Raster read_raster(const std::string& path);
// GeoTIFF, atomic (written to a temporary beside the target, then renamed).
void write_geotiff(const std::string& path, const Raster& raster);

}  // namespace auvsurvey::io
