// Reprojecting rasters with GDAL's warper: a DEM in degrees of latitude and
// longitude becomes one in metres (the local UTM zone) before it is meshed.
#include <cpl_error.h>
#include <cpl_string.h>
#include <gdal_alg.h>
#include <gdal_priv.h>
#include <gdalwarper.h>
#include <ogr_spatialref.h>

#include <cmath>
#include <limits>
#include <memory>
#include <mutex>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/raster.hpp"
#include "gdal_errors.hpp"

namespace auvsurvey::io {
namespace {

constexpr std::uint64_t kMaxWarpedCells = std::uint64_t{1} << 28;

using detail::GdalErrors;

struct DatasetCloser {
  void operator()(GDALDataset* d) const { GDALClose(GDALDataset::ToHandle(d)); }
};
using DatasetPtr = std::unique_ptr<GDALDataset, DatasetCloser>;

OGRSpatialReference spatial_reference(const std::string& crs) {
  OGRSpatialReference srs;
  // Geotransforms hold x = longitude, y = latitude whatever the CRS's axis order.
  srs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  if (crs.empty() || srs.SetFromUserInput(crs.c_str()) != OGRERR_NONE)
    throw Error("GDAL cannot read the CRS '" + crs.substr(0, 80) + "'");
  return srs;
}

std::string wkt_of(const OGRSpatialReference& srs) {
  char* text = nullptr;
  srs.exportToWkt(&text);
  std::string wkt = text ? text : "";
  CPLFree(text);
  return wkt;
}

DatasetPtr mem_dataset(std::size_t cols, std::size_t rows, int bands) {
  static std::once_flag once;
  std::call_once(once, [] { GDALAllRegister(); });
  GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("MEM");
  if (!driver) throw Error("GDAL has no MEM driver");
  DatasetPtr ds(driver->Create("", static_cast<int>(cols), static_cast<int>(rows), bands, GDT_Float32, nullptr));
  if (!ds) throw Error("GDAL cannot create an in-memory raster");
  for (int b = 1; b <= bands; ++b) ds->GetRasterBand(b)->SetNoDataValue(std::numeric_limits<double>::quiet_NaN());
  return ds;
}

}  // namespace

bool crs_is_geographic(const std::string& crs) {
  if (crs.empty()) return false;
  OGRSpatialReference srs;
  if (srs.SetFromUserInput(crs.c_str()) != OGRERR_NONE) return false;
  return srs.IsGeographic() != 0;
}

std::string utm_crs_for(double lon_deg, double lat_deg) {
  if (!std::isfinite(lon_deg) || !std::isfinite(lat_deg) || std::abs(lat_deg) > 90.0)
    throw Error("no UTM zone for longitude " + std::to_string(lon_deg) + ", latitude " + std::to_string(lat_deg));
  const double lon = std::fmod(std::fmod(lon_deg + 180.0, 360.0) + 360.0, 360.0);  // 0 .. 360 from 180 W
  const int zone = std::min(60, static_cast<int>(std::floor(lon / 6.0)) + 1);
  return "EPSG:" + std::to_string((lat_deg >= 0.0 ? 32600 : 32700) + zone);
}

std::string utm_crs_for(const Raster& raster) {
  if (!crs_is_geographic(raster.crs_wkt)) throw Error("the raster's CRS is not geographic");
  const double x = raster.x_min + 0.5 * static_cast<double>(raster.cols) * raster.dx;
  const double y = raster.y_max - 0.5 * static_cast<double>(raster.rows) * raster.dy;
  // Longitude and latitude on the raster's own datum: a zone is 6 degrees
  // wide, so the datum shift (tens of metres) does not matter here.
  return utm_crs_for(x, y);
}

Raster reproject_raster(const Raster& raster, const std::string& crs, double cell) {
  if (raster.cols == 0 || raster.rows == 0 || raster.bands.empty()) throw Error("the raster to reproject is empty");
  if (raster.crs_wkt.empty()) throw Error("the raster has no CRS to reproject from");
  if (!(cell >= 0.0) || !std::isfinite(cell)) throw UsageError("the reprojected cell size must be positive");
  GdalErrors errors;
  const OGRSpatialReference source_srs = spatial_reference(raster.crs_wkt), target_srs = spatial_reference(crs);
  const std::string source_wkt = wkt_of(source_srs), target_wkt = wkt_of(target_srs);
  const int bands = static_cast<int>(raster.bands.size());

  DatasetPtr source = mem_dataset(raster.cols, raster.rows, bands);
  double gt[6] = {raster.x_min, raster.dx, 0.0, raster.y_max, 0.0, -raster.dy};
  source->SetGeoTransform(gt);
  source->SetProjection(source_wkt.c_str());
  for (int b = 0; b < bands; ++b) {
    auto& data = const_cast<std::vector<float>&>(raster.bands[static_cast<std::size_t>(b)]);
    if (source->GetRasterBand(b + 1)->RasterIO(GF_Write, 0, 0, static_cast<int>(raster.cols),
                                               static_cast<int>(raster.rows), data.data(),
                                               static_cast<int>(raster.cols), static_cast<int>(raster.rows),
                                               GDT_Float32, 0, 0) != CE_None)
      throw Error("cannot fill GDAL's in-memory raster: " + errors.last());
  }

  // The target grid: GDAL's suggestion (square cells about the source's),
  // or cells of the size asked for over the same extent.
  void* transformer = GDALCreateGenImgProjTransformer(GDALDataset::ToHandle(source.get()), source_wkt.c_str(),
                                                      nullptr, target_wkt.c_str(), FALSE, 0.0, 1);
  if (!transformer) throw Error("GDAL cannot transform from the raster's CRS to " + crs + ": " + errors.last());
  double out_gt[6];
  int out_cols = 0, out_rows = 0;
  const CPLErr suggested = GDALSuggestedWarpOutput(GDALDataset::ToHandle(source.get()), GDALGenImgProjTransform,
                                                   transformer, out_gt, &out_cols, &out_rows);
  GDALDestroyGenImgProjTransformer(transformer);
  if (suggested != CE_None || out_cols <= 0 || out_rows <= 0)
    throw Error("GDAL finds no extent for the raster in " + crs + ": " + errors.last());
  if (cell > 0.0) {
    const double width = out_gt[1] * out_cols, height = -out_gt[5] * out_rows;
    out_cols = static_cast<int>(std::max(1.0, std::ceil(width / cell)));
    out_rows = static_cast<int>(std::max(1.0, std::ceil(height / cell)));
    out_gt[1] = cell;
    out_gt[5] = -cell;
  }
  if (static_cast<std::uint64_t>(out_cols) * static_cast<std::uint64_t>(out_rows) * bands > kMaxWarpedCells)
    throw Error("the reprojected raster of " + std::to_string(out_cols) + " x " + std::to_string(out_rows) +
                " cells is larger than the limit");

  DatasetPtr target = mem_dataset(static_cast<std::size_t>(out_cols), static_cast<std::size_t>(out_rows), bands);
  target->SetGeoTransform(out_gt);
  target->SetProjection(target_wkt.c_str());
  std::unique_ptr<GDALWarpOptions, void (*)(GDALWarpOptions*)> warp(GDALCreateWarpOptions(), GDALDestroyWarpOptions);
  warp->padfSrcNoDataReal = static_cast<double*>(CPLMalloc(sizeof(double) * bands));
  warp->padfDstNoDataReal = static_cast<double*>(CPLMalloc(sizeof(double) * bands));
  for (int b = 0; b < bands; ++b) warp->padfSrcNoDataReal[b] = warp->padfDstNoDataReal[b] = std::nan("");
  warp->papszWarpOptions = CSLSetNameValue(warp->papszWarpOptions, "INIT_DEST", "NO_DATA");
  if (GDALReprojectImage(GDALDataset::ToHandle(source.get()), source_wkt.c_str(),
                         GDALDataset::ToHandle(target.get()), target_wkt.c_str(), GRA_Bilinear, 0.0, 0.125, nullptr,
                         nullptr, warp.get()) != CE_None)
    throw Error("GDAL cannot reproject the raster to " + crs + ": " + errors.last());

  Raster out;
  out.cols = static_cast<std::size_t>(out_cols);
  out.rows = static_cast<std::size_t>(out_rows);
  out.x_min = out_gt[0];
  out.y_max = out_gt[3];
  out.dx = out_gt[1];
  out.dy = -out_gt[5];
  out.crs_wkt = target_wkt;
  out.band_names = raster.band_names;
  for (int b = 1; b <= bands; ++b) {
    std::vector<float> values(out.cols * out.rows);
    if (target->GetRasterBand(b)->RasterIO(GF_Read, 0, 0, out_cols, out_rows, values.data(), out_cols, out_rows,
                                           GDT_Float32, 0, 0) != CE_None)
      throw Error("cannot read the reprojected raster: " + errors.last());
    for (float& v : values)
      if (!std::isfinite(v)) v = std::numeric_limits<float>::quiet_NaN();
    out.bands.push_back(std::move(values));
  }
  return out;
}

}  // namespace auvsurvey::io
