#pragma once
// Vector outputs through GDAL's OGR, for GIS: a planned path as a GeoJSON
// line in the map's CRS.

#include <Eigen/Core>
#include <string>
#include <vector>

namespace auvsurvey::io {

// `points` (world metres: x east, y north, z up) as a GeoJSON
// FeatureCollection of one LineString Z feature, layer "path", in `crs`
// (recorded as GeoJSON 2008's "crs" member, which GDAL and QGIS read:
// RFC 7946 allows WGS 84 degrees only). The feature's properties are the
// waypoint count, the horizontal length in metres (as a path table's s_m) and what made it (auvsurvey_version,
// auvsurvey_command: core/provenance.hpp). Atomic; "-" writes to stdout.
// Throws UsageError without a CRS (a GeoJSON reader would take metres for
// degrees) or with fewer than 2 points, Error when GDAL cannot write.
void write_path_geojson(const std::string& target, const std::vector<Eigen::Vector3d>& points, const std::string& crs);

}  // namespace auvsurvey::io
