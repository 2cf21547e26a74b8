// Rasters in any GDAL format that can write them (-of / --output-format):
// the GeoTIFF write_geotiff makes, copied with GDALCreateCopy into the
// driver asked for, so every format gets the same georeferencing, band
// names, units, nodata and provenance metadata as far as it can hold them.
#include <cpl_conv.h>
#include <cpl_error.h>
#include <gdal_priv.h>

#include <stdlib.h>

#include <filesystem>
#include <memory>
#include <mutex>
#include <system_error>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/quantity_error.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/io/raster.hpp"
#include "gdal_errors.hpp"

namespace auvsurvey::io {

bool is_geotiff_driver(const std::string& driver) { return driver.empty() || EQUAL(driver.c_str(), "GTiff"); }

namespace {

GDALDriver* find_driver(const std::string& name) {
  static std::once_flag once;
  std::call_once(once, [] { GDALAllRegister(); });
  return GetGDALDriverManager()->GetDriverByName(name.c_str());
}

// A folder of its own for the files a driver makes (some make several: a
// header, a PAM .aux.xml), removed with all it holds.
struct ScratchDir {
  std::filesystem::path path;
  ScratchDir() {
    std::string templ = (std::filesystem::temp_directory_path() / "auvsurvey-raster-XXXXXX").string();
    if (!::mkdtemp(templ.data())) throw Error("cannot make a temporary folder for a raster");
    path = templ;
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};

}  // namespace

void check_raster_driver(const std::string& driver) {
  if (is_geotiff_driver(driver)) return;
  GDALDriver* d = find_driver(driver);
  if (!d)
    throw QuantityError("output format", " " + driver + ": GDAL has no such driver (gdalinfo --formats lists them)");
  if (!d->GetMetadataItem(GDAL_DCAP_RASTER))
    throw QuantityError("output format", " " + driver + ": GDAL's " + driver + " driver is not a raster driver");
  if (!d->GetMetadataItem(GDAL_DCAP_CREATE) && !d->GetMetadataItem(GDAL_DCAP_CREATECOPY))
    throw QuantityError("output format", " " + driver + ": GDAL's " + driver +
                     " driver reads rasters but cannot write them (gdalinfo --formats marks writers rw)");
}

void write_raster(const std::string& path, const Raster& raster, const std::string& driver) {
  if (is_geotiff_driver(driver)) {
    write_geotiff(path, raster);
    return;
  }
  check_raster_driver(driver);
  if (path == "-") throw QuantityError("output format", " " + driver + " writes files: give -o a file name, not '-'");
  GDALDriver* d = find_driver(driver);
  const ScratchDir scratch;
  const std::filesystem::path target(path);
  const std::string source = (scratch.path / "auvsurvey-source.tif").string();
  const std::string made = (scratch.path / target.filename()).string();
  {
    // The source GeoTIFF is not part of the run's outputs.
    CommitNow now;
    write_geotiff(source, raster);
  }
  std::string message;
  bool made_it = false;
  {
    // A driver that copies with a loss says so as a GDAL warning ("XYZ
    // driver only uses the first band of the dataset"): one of ours.
    const detail::GdalErrors errors(path, made);
    GDALDataset* src = GDALDataset::Open(source.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY);
    GDALDataset* out = src ? d->CreateCopy(made.c_str(), src, FALSE, nullptr, nullptr, nullptr) : nullptr;
    message = CPLGetLastErrorMsg();
    while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) message.pop_back();
    made_it = out != nullptr;
    if (out) GDALClose(GDALDataset::ToHandle(out));
    if (src) GDALClose(GDALDataset::ToHandle(src));
  }
  if (!made_it)
    throw Error(path, "GDAL's " + driver + " driver cannot write this raster" + (message.empty() ? "" : ": " + message));
  // Every file the driver made goes beside the target, committed with the
  // run's other outputs (io::CommitGroup).
  for (const auto& entry : std::filesystem::directory_iterator(scratch.path)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("auvsurvey-source.tif", 0) == 0 || !entry.is_regular_file()) continue;
    AtomicOutput file((target.parent_path() / name).string());
    const std::string bytes = read_file(entry.path().string());
    file.stream().write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    file.commit();
  }
}

}  // namespace auvsurvey::io
