#pragma once
// Real terrain into the common form: a DEM (any GDAL raster: GeoTIFF, BAG,
// ASCII grid, ...) or a mesh (PLY, OBJ, OFF), with a generated texture.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <memory>
#include <string>

#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/terrain/terrain.hpp"

namespace auvsurvey::terrain {

struct ImportOptions {
  bool depth_positive_down = false;           // negate: depths become heights
  std::optional<std::array<double, 4>> crop;  // xmin, ymin, xmax, ymax in input coordinates
  bool recentre = false;  // subtract the extent's centre from x, y and the median height from z
  double resolution_m = 0.0;          // DEM cell of a rasterised mesh; 0: from the mesh's edge lengths
  double mesh_resolution_m = 0.0;     // mesh spacing of an imported DEM; 0: the DEM's own cells
  double texture_resolution_m = 0.0;  // 0: the DEM cell, but no coarser than 0.01 m
  std::uint64_t seed = 1;             // of the generated texture
  // A DEM in a geographic CRS (degrees) is reprojected with GDAL to the UTM
  // zone of its centre, or to target_crs when set (which applies to any DEM
  // with a CRS); refuse_geographic makes a geographic DEM an error instead.
  std::string target_crs;
  bool refuse_geographic = false;
};

struct ImportReport {
  bool from_mesh = false;
  bool negated = false;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // subtracted from every coordinate
  std::size_t valid_cells = 0;                       // DEM cells with a height
  std::string reprojected_to;                        // the CRS a DEM was reprojected to; empty: none
  bool reprojected_from_geographic = false;
};

// Reads `path` (a mesh by content or extension, otherwise a raster through
// GDAL; '-' reads a raster from stdin) and builds a terrain. Throws Error for
// unreadable data and a DEM with no valid cell, UsageError for bad options.
Terrain import_terrain(const std::string& path, const ImportOptions& options, ImportReport* report = nullptr,
                       const ProgressFn& progress = {});

// The generated texture: the synthetic palette, coral where the DEM is steep,
// sand where it is smooth, dark grey where it has no data.
Texture make_texture(const io::Raster& dem, double resolution_m, std::uint64_t seed, const ProgressFn& progress = {});

// A ground-truth surface (mesh-eval's): a mesh (by content or extension) as
// it is, or a DEM (any GDAL raster, by content) triangulated as
// import_terrain makes a terrain's mesh of it: two triangles a square of
// valid cell centres, holes where there is no data. A DEM in degrees is
// reprojected into `frame_crs` (the map's) when that is projected, else into
// the UTM zone of its centre; a projected DEM whose CRS is not `frame_crs`
// (both known) is an Error, as is a raster GDAL cannot read or one with no
// two adjacent valid cells.
struct TruthSurface {
  io::TriangleMesh mesh;
  std::string crs;             // the DEM's, compact (io::compact_crs); "" for a mesh or a DEM without one
  bool from_dem = false;
  std::string reprojected_to;  // "" unless a DEM in degrees was reprojected
};
TruthSurface import_truth_surface(const std::string& path, const std::string& frame_crs = "");

// A DEM ground truth read a window at a time (a map set's evaluation, whose
// memory must not grow with the site): for any block of cells, the faces
// that import_truth_surface's mesh of the DEM holds there, bit for bit and
// in its order. open() checks the DEM as import_truth_surface does, reading
// it a band of rows at a time (the same Errors); it gives nullptr where
// import_truth_surface must read the file whole: a mesh, standard input, or
// a DEM in degrees (reprojected).
class DemTruth {
 public:
  static std::unique_ptr<DemTruth> open(const std::string& path, const std::string& frame_crs = "");
  ~DemTruth();
  DemTruth(const DemTruth&) = delete;
  DemTruth& operator=(const DemTruth&) = delete;
  const io::Raster& grid() const;  // the DEM's cells and georeferencing, no bands
  const std::string& name() const;  // the file, as errors name it
  // What the whole mesh's vertices (the valid cells) span.
  std::size_t vertices() const;
  double x_lo() const, x_hi() const, y_lo() const, y_hi() const, z_lo() const, z_hi() const;
  // The faces of the cells whose corners are rows [r0, r1] and columns
  // [c0, c1] of the DEM (clamped to it), in the whole mesh's order, their
  // vertices where the whole mesh has them (valid cells only, row-major).
  io::TriangleMesh cells(std::size_t r0, std::size_t r1, std::size_t c0, std::size_t c1);

 private:
  DemTruth();
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace auvsurvey::terrain
