#pragma once
// A synthetic terrain written a band of rows at a time, never held whole:
// the DEM, the mesh and the texture of make_synthetic_terrain, and the
// files save_terrain writes of them, byte for byte, for a site of any size
// the formats hold (a square kilometre at 0.1 m is 100 M DEM cells and as
// many mesh vertices). Every surface value is a pure function of the
// position, the seed and the extent (synthetic.hpp), so a band holds what
// the whole site holds there; the rugosity windows take whole windows a band
// and the one row past them that their last quads reach.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/io/raster.hpp"
#include "auvsurvey/terrain/import.hpp"
#include "auvsurvey/terrain/synthetic.hpp"

namespace auvsurvey::terrain {

struct BandedOptions {
  // DEM rows (and mesh and texture rows) made and written at a time; 0:
  // about kBandCells cells a band. Rounded up to whole rugosity windows.
  std::size_t band_rows = 0;
  // The rugosity windows' edge (dem_rugosity's and window_mean's grids);
  // none where the site is smaller than one window.
  std::optional<double> window_m;
  // Where the reef weight goes (GeoTIFF, write_geotiff's bytes); "" none.
  std::string reef_mask_path;
  // Also hand the reef weight back whole (for another format's writer).
  bool keep_reef = false;
};

inline constexpr std::size_t kBandCells = std::size_t{1} << 22;
// The synthetic mesh's limit when it is written in bands: a PLY face's
// 32-bit signed index (make_synthetic_terrain holds kMaxMeshVertices).
inline constexpr std::uint64_t kMaxStreamedMeshVertices = std::uint64_t{2147483647};

struct BandedTerrain {
  io::Raster dem;  // the DEM's grid (size, cells, georeferencing), without its bands
  std::uint64_t mesh_vertices = 0, mesh_faces = 0;
  std::size_t texture_width = 0, texture_height = 0;
  std::optional<io::Raster> rugosity;  // dem_rugosity(dem, window_m)
  std::optional<io::Raster> reef_windows;  // window_mean(reef weight, window_m)
  std::optional<io::Raster> reef;  // the reef weight (band "reef_weight"), with keep_reef
};

// The DEM's grid make_synthetic_terrain lays out (no bands): the extent in
// whole cells of about the resolution.
io::Raster synthetic_dem_grid(const SyntheticOptions& options);

// Writes <stem>.tif, <stem>.ply and <stem>.png (and the reef mask) as
// save_terrain(stem, make_synthetic_terrain(options)) writes them, each
// atomically (in the caller's CommitGroup, if any). The options are
// checked as SyntheticOptions::validate checks them, with the mesh's limit
// kMaxStreamedMeshVertices (UsageError); Error where the disk cannot hold
// the mesh.
BandedTerrain write_synthetic_terrain(const std::string& stem, const SyntheticOptions& options,
                                      const BandedOptions& banded, const ProgressFn& progress = {});

// A DEM imported as import_terrain imports it and save_terrain writes it,
// byte for byte, a few rows at a time (so without read_raster's limit on the
// cells): the DEM is read four times, to count the mesh's vertices and
// triangles (and check every height), for the DEM, the windows and the
// vertices, for the faces, and for the texture. Nothing where only the
// whole import can do it (std::nullopt: a mesh, standard input, a DEM to
// reproject, --recentre, a mesh at other spacing than the DEM's cells).
// The report's offset and reprojection stay unset; no reef.
std::optional<BandedTerrain> import_dem_in_bands(const std::string& path, const std::string& stem,
                                                 const ImportOptions& options, const BandedOptions& banded,
                                                 ImportReport* report = nullptr, const ProgressFn& progress = {});

}  // namespace auvsurvey::terrain
