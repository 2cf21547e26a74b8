#include "auvsurvey/terrain/write.hpp"

#include <utility>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/terrain/banded.hpp"
#include "auvsurvey/terrain/grid.hpp"
#include "auvsurvey/terrain/terrain.hpp"

namespace auvsurvey::terrain {

namespace {

// The extent by Terrain's (and WrittenTerrain's) own expressions, so the
// same bits whichever object holds the grid.
bool holds_a_window(const io::Raster& dem, double window_m) {
  const double x_max = dem.x_min + static_cast<double>(dem.cols) * dem.dx;
  const double y_min = dem.y_max - static_cast<double>(dem.rows) * dem.dy;
  return x_max - dem.x_min >= window_m && dem.y_max - y_min >= window_m;
}

void refuse_smaller_than_a_window(const TerrainOutputs& outputs) {
  if (outputs.rugosity_required)
    throw UsageError("the terrain is smaller than one --truth-window of " + human_number(outputs.window_m) + " m");
}

BandedOptions banded_options(const TerrainOutputs& outputs) {
  BandedOptions options;
  options.band_rows = *outputs.band_rows;
  return options;
}

WrittenTerrain from_bands(BandedTerrain&& banded) {
  WrittenTerrain written;
  written.dem = std::move(banded.dem);
  written.mesh_vertices = banded.mesh_vertices;
  written.mesh_faces = banded.mesh_faces;
  written.texture_width = banded.texture_width;
  written.texture_height = banded.texture_height;
  written.rugosity = std::move(banded.rugosity);
  written.reef_windows = std::move(banded.reef_windows);
  written.banded = true;
  return written;
}

// A terrain held whole: its windows, then save_terrain's files and the reef mask.
WrittenTerrain write_held(const Terrain& t, const TerrainOutputs& outputs) {
  WrittenTerrain written;
  const bool fits = holds_a_window(t.dem, outputs.window_m);
  if (!fits) refuse_smaller_than_a_window(outputs);
  const bool has_reef = !t.reef.bands.empty();
  if (fits) written.rugosity = dem_rugosity(t.dem, outputs.window_m);
  if (fits && has_reef) written.reef_windows = window_mean(t.reef, outputs.window_m);
  save_terrain(outputs.stem, t);
  if (!outputs.reef_mask_path.empty() && has_reef)
    io::write_raster(outputs.reef_mask_path, t.reef, outputs.reef_mask_driver);
  written.dem = t.dem;
  written.mesh_vertices = t.mesh.vertices.size();
  written.mesh_faces = t.mesh.faces.size();
  written.texture_width = t.texture.width;
  written.texture_height = t.texture.height;
  return written;
}

}  // namespace

WrittenTerrain write_synthetic(const SyntheticOptions& options, const TerrainOutputs& outputs,
                               const ProgressFn& progress) {
  if (!outputs.band_rows) return write_held(make_synthetic_terrain(options, progress), outputs);
  options.validate(kMaxStreamedMeshVertices);
  BandedOptions banded = banded_options(outputs);
  if (holds_a_window(synthetic_dem_grid(options), outputs.window_m)) banded.window_m = outputs.window_m;
  else refuse_smaller_than_a_window(outputs);
  // GeoTIFF's bytes are written a band at a time; another format's writer
  // takes the reef weight whole.
  const bool reef_mask_in_bands = io::is_geotiff_driver(outputs.reef_mask_driver);
  if (reef_mask_in_bands) banded.reef_mask_path = outputs.reef_mask_path;
  else banded.keep_reef = !outputs.reef_mask_path.empty();
  BandedTerrain made = write_synthetic_terrain(outputs.stem, options, banded, progress);
  if (made.reef && !reef_mask_in_bands) io::write_raster(outputs.reef_mask_path, *made.reef, outputs.reef_mask_driver);
  return from_bands(std::move(made));
}

WrittenTerrain write_mosaic(const MosaicOptions& options, const TerrainOutputs& outputs, MosaicReport* report,
                            const ProgressFn& progress) {
  return write_held(make_mosaic_terrain(options, report, progress), outputs);
}

WrittenTerrain write_import(const std::string& path, const ImportOptions& options, const TerrainOutputs& outputs,
                            ImportReport* report, const ProgressFn& progress) {
  if (outputs.band_rows) {
    BandedOptions banded = banded_options(outputs);
    banded.window_m = outputs.window_m;  // none where the DEM is smaller than a window
    if (std::optional<BandedTerrain> made = import_dem_in_bands(path, outputs.stem, options, banded, report, progress)) {
      if (!holds_a_window(made->dem, outputs.window_m)) refuse_smaller_than_a_window(outputs);
      return from_bands(std::move(*made));
    }
  }
  return write_held(import_terrain(path, options, report, progress), outputs);
}

}  // namespace auvsurvey::terrain
