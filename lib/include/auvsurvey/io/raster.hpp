#pragma once
// Rasters through GDAL: any GDAL-readable DEM in; GeoTIFF out (one band a
// layer, float32, nodata NaN, the CRS when known) for QGIS.
// Georeferencing is north-up: cell (col, row) has its centre at
//   x = x_min + (col + 0.5) * dx,   y = y_max - (row + 0.5) * dy.

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace auvsurvey::io {

struct Raster {
  std::size_t cols = 0, rows = 0;
  double x_min = 0.0, y_max = 0.0;  // outer corner of cell (0, 0)
  double dx = 1.0, dy = 1.0;        // cell size, positive
  std::string crs_wkt;              // empty when unknown
  std::vector<std::string> band_names;  // each band's GDAL description: an identifier such as "top_z_m"
  // Optional, one a band where given (fewer: the rest have none):
  //   units: GDAL's unit type ("m"); where empty, from the name's suffix
  //          (_m: m, _rad: rad, _nats: nats), else none;
  //   long names: a sentence for the band (band metadata LONG_NAME, as CF
  //          calls it);
  //   categories: the names of the codes 0, 1, ... of a categorical band
  //          (GDAL category names and a raster attribute table, which GeoTIFF
  //          keeps in the .aux.xml sidecar, and band metadata CATEGORIES
  //          "0:name,1:name,..." inside the file).
  std::vector<std::string> band_units, band_long_names;
  std::vector<std::vector<std::string>> band_categories;
  // Dataset metadata items written with the file, in order.
  std::vector<std::pair<std::string, std::string>> metadata;
  // bands[b][row * cols + col]; NaN marks no data.
  std::vector<std::vector<float>> bands;

  double x_of(std::size_t col) const { return x_min + (static_cast<double>(col) + 0.5) * dx; }
  double y_of(std::size_t row) const { return y_max - (static_cast<double>(row) + 0.5) * dy; }
};

// Reads every band of any GDAL raster; nodata values become NaN.
Raster read_raster(const std::string& path);
// The first band of a raster a few rows at a time, values as read_raster
// reads them and rows north-up whatever the file's order, for a raster never
// held whole (so without read_raster's limit on its cells): header() is the
// grid and every band's name, without bands; read_rows(row0, rows, out)
// fills rows x header().cols floats. The file's checks are read_raster's.
class RasterRowReader {
 public:
  explicit RasterRowReader(const std::string& path);
  ~RasterRowReader();
  RasterRowReader(const RasterRowReader&) = delete;
  RasterRowReader& operator=(const RasterRowReader&) = delete;
  const Raster& header() const;
  void read_rows(std::size_t row0, std::size_t rows, float* out);
  // The window of columns [col0, col0 + cols) of those rows: rows x cols
  // floats, as read_rows gives them. The blocks decoded are dropped after
  // each window, so memory is the window's whatever the order of windows.
  void read_window(std::size_t row0, std::size_t rows, std::size_t col0, std::size_t cols, float* out);

 private:
  struct State;
  std::unique_ptr<State> state_;
};
// GeoTIFF, atomic (written to a temporary beside the target, then renamed).
// Every file records what made it: TIFFTAG_SOFTWARE "auvsurvey <version>",
// AUVSURVEY_VERSION and, in a tool's run, AUVSURVEY_COMMAND (the command
// line, core/provenance.hpp). A file with category names gets its
// <path>.aux.xml sidecar beside it, in the same commit (none for "-"); a
// sidecar left by the file it replaces is emptied, since its statistics
// and categories were the old file's.
void write_geotiff(const std::string& path, const Raster& raster);
// The GeoTIFF write_geotiff makes, byte for byte, written a few rows at a
// time, so that the raster is never held whole: `header` gives everything
// but the bands (size, georeferencing, names, metadata), write_rows the next
// rows of every band (bands[b] holds rows x header.cols floats), commit()
// the file once every row is written (atomic, as write_geotiff; the
// temporary beside the target is what GDAL writes into). Rows are gathered
// into whole rows of tiles (256), each written and flushed once.
class GeoTiffRowWriter {
 public:
  GeoTiffRowWriter(const std::string& path, const Raster& header, int bands = 1);
  ~GeoTiffRowWriter();
  GeoTiffRowWriter(const GeoTiffRowWriter&) = delete;
  GeoTiffRowWriter& operator=(const GeoTiffRowWriter&) = delete;
  void write_rows(std::size_t rows, const std::vector<const float*>& bands);
  void commit();

 private:
  struct State;
  std::unique_ptr<State> state_;
};
// The raster in GDAL's `driver` format ("COG", "netCDF", ...; "" or "GTiff":
// write_geotiff): the GeoTIFF write_geotiff makes, copied by GDALCreateCopy,
// which any driver that can write (Create or CreateCopy) takes; every file
// the driver makes (a header, an .aux.xml) is committed beside `path`, as
// AtomicOutput commits. UsageError for a driver GDAL lacks or cannot write
// with, and for "-"; Error when the driver refuses the raster.
void write_raster(const std::string& path, const Raster& raster, const std::string& driver);
// True for the drivers write_raster writes as write_geotiff ("" and GTiff).
bool is_geotiff_driver(const std::string& driver);
// The check write_raster makes of `driver`, for a tool to make before any work.
void check_raster_driver(const std::string& driver);
// A GDAL VRT mosaic of GeoTIFF tiles of one grid (GDALBuildVRT), sources
// named relative to it, bands named as the first tile's; atomic.
void write_vrt_mosaic(const std::string& vrt_path, const std::vector<std::string>& tiles);

// True when `crs` (WKT, "EPSG:n", ...) is geographic: angles of latitude and
// longitude, not metres. False for an empty or unreadable CRS.
bool crs_is_geographic(const std::string& crs);
// The WGS 84 UTM zone holding a point, as "EPSG:326zz" (north) or
// "EPSG:327zz" (south); the Norway and Svalbard exceptions are not made.
std::string utm_crs_for(double lon_deg, double lat_deg);
// The UTM zone of a geographic raster's centre. Throws Error when its CRS is
// not geographic.
std::string utm_crs_for(const Raster& raster);
// The raster in `crs` through GDAL's warper (bilinear; no data stays no
// data), on square cells of `cell` in the target's units; 0: the cell GDAL
// suggests (about the source cell's size). Throws Error when GDAL cannot.
Raster reproject_raster(const Raster& raster, const std::string& crs, double cell = 0.0);

}  // namespace auvsurvey::io
