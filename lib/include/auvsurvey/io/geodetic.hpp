#pragma once
// Geographic positions (WGS 84 longitude and latitude) into a projected CRS,
// through PROJ as GDAL gives it (OGRCoordinateTransformation), for sonar
// records that give the ship's position in degrees (GSF).

#include <memory>
#include <string>
#include <vector>

namespace auvsurvey::io {

// True when GDAL reads `crs` ("EPSG:32658", WKT, PROJ strings) as a
// projected CRS (metres on a map, not angles).
bool crs_is_projected(const std::string& crs);

// The CRS as its authority code ("EPSG:32755") when GDAL identifies the
// whole CRS with one, else `crs` unchanged: the short form that map frames,
// captions and sidecars record. "" stays "".
std::string compact_crs(const std::string& crs);

// True when GDAL reads `a` and `b` (WKT, "EPSG:n", ...) as the same CRS
// (OGRSpatialReference::IsSame); false when either is empty or unreadable.
bool same_crs(const std::string& a, const std::string& b);

// The sidecar that records the CRS of a file whose format has no place for
// one (a PLY mesh): <stem>.prj beside it, the CRS as ESRI WKT, which GIS
// tools read beside shapefiles. "-" has none ("").
std::string crs_sidecar_path(const std::string& path);
// Writes it atomically; throws Error when GDAL cannot read `crs`.
void write_crs_sidecar(const std::string& path, const std::string& crs);

class LonLatProjector {
 public:
  // Throws Error when `crs` is unreadable or not projected.
  explicit LonLatProjector(const std::string& crs);
  ~LonLatProjector();
  LonLatProjector(const LonLatProjector&) = delete;
  LonLatProjector& operator=(const LonLatProjector&) = delete;

  // lon (degrees east) and lat (degrees north) become easting and northing,
  // in place, in one call to PROJ. Throws Error when a point cannot be
  // transformed.
  void project(std::vector<double>& lon_to_x, std::vector<double>& lat_to_y) const;
  const std::string& crs() const { return crs_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string crs_;
};

// The point reached from (lon, lat) along the WGS 84 geodesic that leaves
// toward `east_m` east and `north_m` north (true north, not grid north) for
// their length: where a level offset measured at the ship lands. Projecting
// the result then handles the grid's convergence and scale.
void offset_lonlat(double lon_deg, double lat_deg, double east_m, double north_m, double& lon_out, double& lat_out);

}  // namespace auvsurvey::io
