#pragma once
// Survey areas as polygons (permits, reef outlines), as users keep them:
// GeoJSON, shapefiles, GeoPackages or any vector source OGR (GDAL) reads.
// The geometry (PolygonArea) needs no GDAL; reading it does
// (read_polygon_area, in the raster library).

#include <Eigen/Core>
#include <string>
#include <vector>

namespace auvsurvey::io {

struct Polygon {
  std::vector<Eigen::Vector2d> outer;               // a ring, not closed (first vertex not repeated)
  std::vector<std::vector<Eigen::Vector2d>> holes;  // rings inside it
};

struct PolygonArea {
  std::vector<Polygon> polygons;
  std::string crs;  // the CRS the coordinates are in (the target's); empty when unknown
  Eigen::Vector2d min = Eigen::Vector2d::Zero(), max = Eigen::Vector2d::Zero();  // bounding box

  // Inside some polygon's outer ring and none of its holes (a point on an
  // edge may fall either side).
  bool contains(const Eigen::Vector2d& p) const;
  // Sum of the polygons' areas less their holes (square units of the CRS).
  double area() const;
};

// Reads every Polygon and MultiPolygon of the first layer of `path` (any
// OGR vector source). With a `target_crs` and a layer CRS, coordinates are
// transformed into target_crs (PROJ); a layer without a CRS is taken to be
// in target_crs already. A layer in degrees with no target is refused: a
// map's metres cannot be matched to it. Throws Error (naming the file) when
// nothing can be read, no polygon (or no area) is found, a ring has fewer than 3
// vertices or one not finite or beyond 1e9, or the layer holds more than 10
// million vertices.
PolygonArea read_polygon_area(const std::string& path, const std::string& target_crs);

}  // namespace auvsurvey::io
