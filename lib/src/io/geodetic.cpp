#include "auvsurvey/io/geodetic.hpp"

#include <cpl_error.h>
#include <geodesic.h>
#include <ogr_spatialref.h>

#include <cmath>
#include <filesystem>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/file.hpp"

namespace auvsurvey::io {

bool crs_is_projected(const std::string& crs) {
  if (crs.empty()) return false;
  OGRSpatialReference srs;
  CPLPushErrorHandler(CPLQuietErrorHandler);
  const bool ok = srs.SetFromUserInput(crs.c_str()) == OGRERR_NONE;
  CPLPopErrorHandler();
  return ok && srs.IsProjected() != 0;
}

std::string compact_crs(const std::string& crs) {
  if (crs.empty()) return crs;
  OGRSpatialReference srs;
  CPLPushErrorHandler(CPLQuietErrorHandler);
  const bool ok = srs.SetFromUserInput(crs.c_str()) == OGRERR_NONE;
  // A WKT from a GeoTIFF often names its CRS without the code of the whole:
  // GDAL then finds it from the parts.
  if (ok && !srs.GetAuthorityCode(nullptr)) srs.AutoIdentifyEPSG();
  CPLPopErrorHandler();
  if (!ok) return crs;
  const char* name = srs.GetAuthorityName(nullptr);
  const char* code = srs.GetAuthorityCode(nullptr);
  if (!name || !code) return crs;
  const std::string compact = std::string(name) + ":" + code;
  // Only when the code means the same CRS (no axis or datum change lost).
  OGRSpatialReference back;
  CPLPushErrorHandler(CPLQuietErrorHandler);
  const bool same = back.SetFromUserInput(compact.c_str()) == OGRERR_NONE && back.IsSame(&srs) != 0;
  CPLPopErrorHandler();
  return same ? compact : crs;
}

bool same_crs(const std::string& a, const std::string& b) {
  if (a.empty() || b.empty()) return false;
  if (a == b) return true;
  OGRSpatialReference sa, sb;
  CPLPushErrorHandler(CPLQuietErrorHandler);
  const bool ok = sa.SetFromUserInput(a.c_str()) == OGRERR_NONE && sb.SetFromUserInput(b.c_str()) == OGRERR_NONE;
  // The axis order of the definition is not the data's (x east everywhere here).
  const char* const options[] = {"IGNORE_DATA_AXIS_TO_SRS_AXIS_MAPPING=YES", "CRITERION=EQUIVALENT_EXCEPT_AXIS_ORDER_GEOGCRS", nullptr};
  const bool same = ok && sa.IsSame(&sb, options) != 0;
  CPLPopErrorHandler();
  return same;
}

std::string crs_sidecar_path(const std::string& path) {
  if (path.empty() || path == "-") return {};
  const std::filesystem::path p(path);
  return (p.parent_path() / p.stem()).string() + ".prj";
}

void write_crs_sidecar(const std::string& path, const std::string& crs) {
  OGRSpatialReference srs;
  CPLPushErrorHandler(CPLQuietErrorHandler);
  const bool ok = srs.SetFromUserInput(crs.c_str()) == OGRERR_NONE;
  char* wkt = nullptr;
  const char* const format[] = {"FORMAT=WKT1_ESRI", nullptr};
  const bool exported = ok && srs.exportToWkt(&wkt, format) == OGRERR_NONE && wkt;
  CPLPopErrorHandler();
  const std::string text = exported ? std::string(wkt) + "\n" : std::string();
  CPLFree(wkt);
  if (!exported) throw Error(crs_sidecar_path(path), "GDAL cannot write the CRS '" + crs.substr(0, 80) + "' as WKT");
  write_file_atomically(crs_sidecar_path(path), text);
}

struct LonLatProjector::Impl {
  OGRSpatialReference source, target;
  std::unique_ptr<OGRCoordinateTransformation> transform;
};

LonLatProjector::LonLatProjector(const std::string& crs) : impl_(std::make_unique<Impl>()), crs_(crs) {
  if (!crs_is_projected(crs)) throw Error("the CRS '" + crs.substr(0, 80) + "' is not a projected CRS GDAL can read");
  // x = longitude, y = latitude and x = easting, y = northing, whatever
  // axis order the EPSG definitions give.
  impl_->source.SetWellKnownGeogCS("WGS84");
  impl_->source.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  impl_->target.SetFromUserInput(crs.c_str());
  impl_->target.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  CPLPushErrorHandler(CPLQuietErrorHandler);
  impl_->transform.reset(OGRCreateCoordinateTransformation(&impl_->source, &impl_->target));
  CPLPopErrorHandler();
  if (!impl_->transform) throw Error("PROJ cannot transform WGS 84 longitude and latitude into '" + crs.substr(0, 80) + "'");
}

LonLatProjector::~LonLatProjector() = default;

void LonLatProjector::project(std::vector<double>& x, std::vector<double>& y) const {
  if (x.size() != y.size()) throw Error("longitude and latitude counts differ");
  if (x.empty()) return;
  std::vector<int> ok(x.size(), 0);
  CPLPushErrorHandler(CPLQuietErrorHandler);
  const bool all = impl_->transform->Transform(x.size(), x.data(), y.data(), nullptr, ok.data()) != 0;
  CPLPopErrorHandler();
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!all || !ok[i] || !std::isfinite(x[i]) || !std::isfinite(y[i]))
      throw Error("PROJ cannot transform a position into " + crs_);
}

void offset_lonlat(double lon_deg, double lat_deg, double east_m, double north_m, double& lon_out, double& lat_out) {
  // The offset is a straight line in the level plane at the ship; on the
  // ellipsoid that is the geodesic leaving at its azimuth (Karney's
  // algorithm in PROJ), whereas adding metres to degrees would keep an east
  // offset on the parallel, 0.2 m off the geodesic at 4 km and 9 degrees.
  static const geod_geodesic wgs84 = [] {
    geod_geodesic g;
    geod_init(&g, 6378137.0, 1.0 / 298.257223563);
    return g;
  }();
  const double distance = std::hypot(east_m, north_m);
  if (distance == 0.0) {
    lon_out = lon_deg, lat_out = lat_deg;
    return;
  }
  const double azimuth = std::atan2(east_m, north_m) * 180.0 / M_PI;
  geod_direct(&wgs84, lat_deg, lon_deg, azimuth, distance, &lat_out, &lon_out, nullptr);
}

}  // namespace auvsurvey::io
