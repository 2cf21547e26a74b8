#pragma once
// terrain-make's one library call: a terrain made (synthetic, a mosaic or an
// import) and written as save_terrain writes it, with the rugosity windows'
// grids and the reef mask. Where the source allows it the terrain is made and
// written a band of rows at a time (banded.hpp), the same bytes as the
// terrain held whole; where only the whole terrain can be made (a mosaic, a
// mesh, a reprojection, --recentre, standard input) it is held whole.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/io/raster.hpp"
#include "auvsurvey/terrain/import.hpp"
#include "auvsurvey/terrain/mosaic.hpp"
#include "auvsurvey/terrain/synthetic.hpp"

namespace auvsurvey::terrain {

struct TerrainOutputs {
  std::string stem;  // <stem>.tif, <stem>.ply, <stem>.png
  // The truth windows' edge, metres: the rugosity and reef windows' grids.
  double window_m = 1.0;
  // The rugosity grid is wanted (terrain-make --rugosity): a terrain smaller
  // than one window is then an error (UsageError) rather than no grid.
  bool rugosity_required = false;
  // The reef weight's raster ("" none) and its GDAL driver ("" GeoTIFF); a
  // source without a reef model (an import) writes none.
  std::string reef_mask_path, reef_mask_driver;
  // Rows a band (BandedOptions::band_rows, 0: its default); std::nullopt:
  // always held whole.
  std::optional<std::size_t> band_rows = std::size_t{0};
};

struct WrittenTerrain {
  io::Raster dem;  // the DEM's grid; its heights too where it was held whole
  std::uint64_t mesh_vertices = 0, mesh_faces = 0;
  std::size_t texture_width = 0, texture_height = 0;
  std::optional<io::Raster> rugosity;      // dem_rugosity(dem, window_m); none smaller than a window
  std::optional<io::Raster> reef_windows;  // window_mean(reef weight, window_m), where it has reef
  bool banded = false;                     // made and written in bands
  // The extent, as Terrain's.
  double x_min() const { return dem.x_min; }
  double x_max() const { return dem.x_min + static_cast<double>(dem.cols) * dem.dx; }
  double y_min() const { return dem.y_max - static_cast<double>(dem.rows) * dem.dy; }
  double y_max() const { return dem.y_max; }
};

// Each writes the files atomically (in the caller's CommitGroup, if any);
// UsageError for bad options, Error where a file cannot be written.
WrittenTerrain write_synthetic(const SyntheticOptions& options, const TerrainOutputs& outputs,
                               const ProgressFn& progress = {});
WrittenTerrain write_mosaic(const MosaicOptions& options, const TerrainOutputs& outputs, MosaicReport* report = nullptr,
                            const ProgressFn& progress = {});
WrittenTerrain write_import(const std::string& path, const ImportOptions& options, const TerrainOutputs& outputs,
                            ImportReport* report = nullptr, const ProgressFn& progress = {});

}  // namespace auvsurvey::terrain
