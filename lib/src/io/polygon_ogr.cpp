// Polygon areas from any OGR vector source, into the map's CRS with PROJ.
#include <cpl_error.h>
#include <gdal_priv.h>
#include <ogr_geometry.h>
#include <ogrsf_frmts.h>

#include <cmath>
#include <memory>
#include <mutex>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/polygon.hpp"
#include "gdal_errors.hpp"

namespace auvsurvey::io {
namespace {

constexpr std::size_t kMaxVertices = 10'000'000;

struct Closer {
  void operator()(GDALDataset* d) const { GDALClose(GDALDataset::ToHandle(d)); }
};

std::string last_gdal_message() {
  const char* m = CPLGetLastErrorMsg();
  return m && *m ? std::string(m) : std::string("GDAL gave no reason");
}

class Reader {
 public:
  Reader(const std::string& path, OGRCoordinateTransformation* transform) : path_(path), transform_(transform) {}

  std::vector<Eigen::Vector2d> ring(const OGRLinearRing* r) {
    std::vector<Eigen::Vector2d> out;
    if (!r) return out;
    const int n = r->getNumPoints();
    if (n < 0 || vertices_ + static_cast<std::size_t>(n) > kMaxVertices)
      throw Error(path_, "more than " + std::to_string(kMaxVertices) + " polygon vertices");
    vertices_ += static_cast<std::size_t>(n);
    std::vector<double> x(static_cast<std::size_t>(n)), y(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) x[static_cast<std::size_t>(i)] = r->getX(i), y[static_cast<std::size_t>(i)] = r->getY(i);
    if (transform_ && n > 0 && !transform_->Transform(static_cast<std::size_t>(n), x.data(), y.data()))
      throw Error(path_, "PROJ cannot transform the polygon into the map's CRS: " + last_gdal_message());
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d p(x[static_cast<std::size_t>(i)], y[static_cast<std::size_t>(i)]);
      // Past 1e9 m (any planet) no map frame keeps a map's resolution.
      if (!(p.cwiseAbs().maxCoeff() <= 1e9)) throw Error(path_, "a polygon vertex is not a finite number within 1e9");
      out.push_back(p);
    }
    if (out.size() > 1 && out.front() == out.back()) out.pop_back();  // OGR closes its rings
    if (out.size() < 3) throw Error(path_, "a polygon ring has fewer than 3 vertices");
    return out;
  }

  void polygon(const OGRPolygon* g, PolygonArea& area) {
    Polygon p;
    p.outer = ring(g->getExteriorRing());
    for (int k = 0; k < g->getNumInteriorRings(); ++k) p.holes.push_back(ring(g->getInteriorRing(k)));
    area.polygons.push_back(std::move(p));
  }

 private:
  std::string path_;
  OGRCoordinateTransformation* transform_;
  std::size_t vertices_ = 0;
};

}  // namespace

PolygonArea read_polygon_area(const std::string& path, const std::string& target_crs) {
  static std::once_flag once;
  std::call_once(once, [] { GDALAllRegister(); });
  const std::string source = path == "-" ? "/vsistdin/" : path;
  // GDAL's and PROJ's messages (GDAL sets the log function of the PROJ
  // context it uses, which reports PROJ's as GDAL errors "PROJ: ..."):
  // warnings ("Non closed ring detected") reach the user, and so do errors
  // after which the read went on (a layer CRS PROJ does not know is dropped).
  detail::GdalErrors errors(path, source);
  std::unique_ptr<GDALDataset, Closer> ds(
      GDALDataset::FromHandle(GDALOpenEx(source.c_str(), GDAL_OF_VECTOR | GDAL_OF_READONLY, nullptr, nullptr, nullptr)));
  if (!ds) throw Error(path, "not a vector file OGR can read: " + last_gdal_message());
  if (ds->GetLayerCount() < 1) throw Error(path, "holds no layer");
  OGRLayer* layer = ds->GetLayer(0);

  PolygonArea area;
  OGRSpatialReference target;
  target.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  const bool has_target = !target_crs.empty() && target.SetFromUserInput(target_crs.c_str()) == OGRERR_NONE;
  if (!target_crs.empty() && !has_target) throw Error(path, "GDAL cannot read the map's CRS '" + target_crs + "'");
  std::unique_ptr<OGRCoordinateTransformation> transform;
  if (const OGRSpatialReference* layer_srs = layer->GetSpatialRef()) {
    OGRSpatialReference source_srs(*layer_srs);
    source_srs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    if (has_target) {
      if (!source_srs.IsSame(&target)) {
        transform.reset(OGRCreateCoordinateTransformation(&source_srs, &target));
        if (!transform) throw Error(path, "PROJ cannot transform the layer's CRS into the map's: " + last_gdal_message());
      }
      area.crs = target_crs;
    } else {
      if (source_srs.IsGeographic())
        throw Error(path, "the polygons are in degrees and the map has no CRS to put them in");
      char* wkt = nullptr;
      source_srs.exportToWkt(&wkt);
      area.crs = wkt ? wkt : "";
      CPLFree(wkt);
    }
  } else {
    area.crs = target_crs;  // taken to be in the map's coordinates
  }

  Reader reader(path, transform.get());
  layer->ResetReading();
  std::size_t other = 0;
  for (auto& feature : *layer) {
    const OGRGeometry* g = feature->GetGeometryRef();
    if (!g) continue;
    const auto type = wkbFlatten(g->getGeometryType());
    if (type == wkbPolygon) {
      reader.polygon(g->toPolygon(), area);
    } else if (type == wkbMultiPolygon) {
      for (const OGRPolygon* p : *g->toMultiPolygon()) reader.polygon(p, area);
    } else {
      ++other;
    }
  }
  if (area.polygons.empty())
    throw Error(path, "its first layer holds no polygon" +
                          (other ? " (" + std::to_string(other) + (other == 1 ? " other geometry)" : " other geometries)")
                                 : std::string()));
  if (!(area.area() > 0.0)) throw Error(path, "its polygons enclose no area");
  area.min = area.polygons.front().outer.front();
  area.max = area.min;
  for (const Polygon& p : area.polygons)
    for (const Eigen::Vector2d& v : p.outer) area.min = area.min.cwiseMin(v), area.max = area.max.cwiseMax(v);
  errors.failures_as_warnings();
  return area;
}

}  // namespace auvsurvey::io
