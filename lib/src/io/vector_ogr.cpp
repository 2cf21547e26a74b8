#include <cpl_conv.h>
#include <cpl_error.h>
#include <cpl_string.h>
#include <cpl_vsi.h>
#include <gdal_priv.h>
#include <ogrsf_frmts.h>

#include <atomic>
#include <memory>
#include <mutex>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/provenance.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/io/vector.hpp"

namespace auvsurvey::io {

void write_path_geojson(const std::string& target, const std::vector<Eigen::Vector3d>& points, const std::string& crs) {
  if (crs.empty())
    throw UsageError(display_name(target) + ": a GeoJSON path needs the map's CRS (the map records none; GeoJSON "
                     "without one is read as longitude and latitude)");
  if (points.size() < 2) throw UsageError(display_name(target) + ": a path of fewer than 2 waypoints is no line");
  static std::once_flag once;
  std::call_once(once, [] { GDALAllRegister(); });
  OGRSpatialReference srs;
  CPLPushErrorHandler(CPLQuietErrorHandler);
  CPLErrorReset();
  const bool crs_ok = srs.SetFromUserInput(crs.c_str()) == OGRERR_NONE;
  srs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);  // x east, y north as the waypoints are
  static std::atomic<unsigned> counter{0};
  const std::string mem = "/vsimem/auvsurvey_path_" + std::to_string(counter++) + ".geojson";
  std::string failure;
  GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GeoJSON");
  if (!crs_ok) failure = "GDAL cannot read the CRS '" + crs.substr(0, 80) + "'";
  else if (!driver) failure = "GDAL has no GeoJSON driver";
  if (failure.empty()) {
    struct Close {
      void operator()(GDALDataset* d) const { GDALClose(GDALDataset::ToHandle(d)); }
    };
    std::unique_ptr<GDALDataset, Close> ds(driver->Create(mem.c_str(), 0, 0, 0, GDT_Unknown, nullptr));
    char** layer_options = CSLSetNameValue(nullptr, "RFC7946", "NO");
    OGRLayer* layer = ds ? ds->CreateLayer("path", &srs, wkbLineString25D, layer_options) : nullptr;
    CSLDestroy(layer_options);
    if (layer) {
      OGRFieldDefn waypoints("waypoints", OFTInteger), length("length_m", OFTReal), version("auvsurvey_version", OFTString),
          command("auvsurvey_command", OFTString);
      for (OGRFieldDefn* f : {&waypoints, &length, &version, &command}) layer->CreateField(f);
      OGRLineString line;
      double metres = 0.0;
      for (std::size_t i = 0; i < points.size(); ++i) {
        line.addPoint(points[i].x(), points[i].y(), points[i].z());
        if (i) metres += (points[i] - points[i - 1]).head<2>().norm();  // horizontal, as s_m
      }
      OGRFeature feature(layer->GetLayerDefn());
      feature.SetField("waypoints", static_cast<int>(points.size()));
      feature.SetField("length_m", metres);
      const Provenance made_by = provenance();
      feature.SetField("auvsurvey_version", made_by.version.c_str());
      if (!made_by.command.empty()) feature.SetField("auvsurvey_command", made_by.command.c_str());
      feature.SetGeometry(&line);
      if (layer->CreateFeature(&feature) != OGRERR_NONE) failure = "GDAL cannot write the path";
    } else {
      failure = "GDAL cannot create a GeoJSON layer";
    }
    if (!failure.empty() && CPLGetLastErrorMsg()[0]) failure += std::string(": ") + CPLGetLastErrorMsg();
  }  // closing the dataset writes the file
  CPLPopErrorHandler();
  struct Unlink {
    std::string name;
    ~Unlink() { VSIUnlink(name.c_str()); }
  } unlink_mem{mem};
  if (!failure.empty()) throw Error(target, failure);
  vsi_l_offset length = 0;
  GByte* bytes = VSIGetMemFileBuffer(mem.c_str(), &length, FALSE);
  if (!bytes) throw Error(target, "GDAL wrote no GeoJSON");
  AtomicOutput out(target);
  out.stream().write(reinterpret_cast<const char*>(bytes), static_cast<std::streamsize>(length));
  out.commit();
}

}  // namespace auvsurvey::io
