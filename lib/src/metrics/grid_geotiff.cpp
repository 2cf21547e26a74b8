#include "auvsurvey/core/error.hpp"
#include "auvsurvey/metrics/grid.hpp"

namespace auvsurvey::metrics {

// GeoTIFF output goes through io::write_geotiff once io/raster lands.
void write_grid_geotiff(const std::string& path, const Grid&) {
  throw UsageError("GeoTIFF output ('" + path + "') is not available in this build yet; write .csv or .png");
}

}  // namespace auvsurvey::metrics
