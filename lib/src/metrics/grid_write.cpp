// Writing grids as files. With grid_png.cpp (OpenCV) and grid_geotiff.cpp
// (GDAL) it is a library of its own, auvsurvey_metrics_output, so that
// planners that compute grids but write none start without OpenCV's codecs
// and GDAL.
#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/metrics/grid.hpp"

namespace auvsurvey::metrics {

// Defined in grid_geotiff.cpp.
void write_grid_geotiff(const std::string& path, const Grid& grid, const std::string& driver);

void write_grid(const std::string& path, const Grid& grid, const PngOptions& png, const std::string& raster_driver) {
  switch (grid_format_for(path, raster_driver)) {
    case GridFormat::csv: {
      io::AtomicOutput out(path);
      write_grid_csv(out.stream(), grid);
      out.commit();
      return;
    }
    case GridFormat::png: {
      const std::string bytes = render_png(grid, png);
      io::write_file_atomically(path, bytes);
      return;
    }
    case GridFormat::geotiff: write_grid_geotiff(path, grid, raster_driver); return;
  }
}

}  // namespace auvsurvey::metrics
