// A GDAL VRT mosaic over GeoTIFF tiles: map-set products (issue 28) are
// written tile by tile and read as one raster through the mosaic.
#include <gdal.h>
#include <gdal_utils.h>

#include <algorithm>
#include <filesystem>
#include <memory>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/raster.hpp"

namespace auvsurvey::io {

void write_vrt_mosaic(const std::string& vrt_path, const std::vector<std::string>& tiles) {
  if (tiles.empty()) throw Error(vrt_path, "a mosaic needs at least one tile");
  GDALAllRegister();
  // GDALBuildVRT, the library call behind gdalbuildvrt: every band of the
  // tiles, their nodata, sources named relative to the mosaic.
  std::unique_ptr<GDALBuildVRTOptions, void (*)(GDALBuildVRTOptions*)> options(GDALBuildVRTOptionsNew(nullptr, nullptr),
                                                                                GDALBuildVRTOptionsFree);
  std::vector<const char*> names;
  for (const auto& t : tiles) names.push_back(t.c_str());
  // Written beside it and renamed, as every output is: a reader never sees half a mosaic.
  const std::string temporary = vrt_path + ".tmp.vrt";
  int usage_error = 0;
  GDALDatasetH vrt = GDALBuildVRT(temporary.c_str(), static_cast<int>(names.size()), nullptr, names.data(),
                                  options.get(), &usage_error);
  if (!vrt || usage_error) {
    std::error_code ec;
    std::filesystem::remove(temporary, ec);
    throw Error(vrt_path, std::string("GDAL could not build the mosaic: ") + CPLGetLastErrorMsg());
  }
  // GDALBuildVRT leaves the bands unnamed; they keep the tiles' layer names.
  if (GDALDatasetH first = GDALOpen(tiles.front().c_str(), GA_ReadOnly)) {
    const int bands = std::min(GDALGetRasterCount(first), GDALGetRasterCount(vrt));
    for (int b = 1; b <= bands; ++b)
      GDALSetDescription(GDALGetRasterBand(vrt, b), GDALGetDescription(GDALGetRasterBand(first, b)));
    GDALClose(first);
  }
  GDALClose(vrt);
  std::error_code ec;
  std::filesystem::rename(temporary, vrt_path, ec);
  if (ec) {
    std::filesystem::remove(temporary, ec);
    throw Error(vrt_path, "cannot write the mosaic: " + ec.message());
  }
}

}  // namespace auvsurvey::io
