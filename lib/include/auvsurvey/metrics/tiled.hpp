#pragma once
// Tile-local products of a map set (map/map_set.hpp, issue 28): a grid
// computed tile by tile, each tile read with a margin of its neighbours, so
// that memory holds a row of tiles' grids and one tile's map however large
// the site. The cells are the one map's (the same lattice, the same values
// bit for bit: rugosity_grid_part), handed out a row of tiles at a time,
// south to north, so that a CSV written from them has the one map's rows in
// its order.

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/map/map_set.hpp"
#include "auvsurvey/metrics/grid.hpp"
#include "auvsurvey/metrics/infogain.hpp"
#include "auvsurvey/metrics/rugosity.hpp"

namespace auvsurvey::metrics {

// One tile's cells [i0, i0 + nx) x [j0, j0 + ny) of the whole lattice.
struct GridPart {
  map::TileKey key;
  std::size_t i0 = 0, j0 = 0;
  Grid grid;
  bool no_data = false;  // neither the tile nor a neighbour exists: nothing to write as a tile
};
using GridRowFn = std::function<void(const Lattice& whole, const std::vector<GridPart>& row)>;

struct TiledGridReport {
  Lattice lattice;
  std::size_t tiles = 0;  // parts computed
  double margin_m = 0.0;  // read from the neighbours
};

// What rugosity_grid's area would be for the one map: the XY box of the
// tiles' occupied voxels (their bounds where none is occupied), or
// `requested`, checked against the tiles' boxes (no tile is read). Error for
// a set with no tile.
Area map_set_area(const map::MapSet& set, const std::optional<Area>& requested);

// rugosity_grid over a map set. The margin read is rugosity_margin_m
// (UsageError when the set's index allows less); `margin_m` replaces it
// (tests show that a smaller one breaks the seams). With `tile_row`, only
// that row of tiles (the tiles j of the set's grid) is computed: one job of
// many (GNU parallel, a Slurm array); a row with no cell of the grid gives
// none.
TiledGridReport rugosity_tiles(const map::MapSet& set, const RugosityOptions& options, const GridRowFn& each_row,
                               std::optional<double> margin_m = std::nullopt, const ProgressFn& progress = {},
                               std::optional<int> tile_row = std::nullopt);

// How far a gain view over a map set reads into a tile's neighbours: the XY
// reach of its rays (max_range times the sine of the widest ray's angle from
// straight down) or the surface window, whichever is larger, and two voxels.
double gain_margin_m(const InfoGainOptions& options, double resolution);
// The XY bounds of a map set's voxels, free ones too: grid_area's default for
// the one map (each tile read alone). Error for a set with no voxel.
Area map_set_bounds(const map::MapSet& set);
// The highest local top surface (local_surface_z) of the lattice's cells in
// the merged map, from the column tops of the tiles their windows reach, each
// tile read alone (no margin, no view): what holds the cameras of cells with
// no surface. nullopt where no window holds an occupied voxel. A tile's
// columns are read in bands of rows of at most `band_columns` columns (at
// least one row), so a tile of 2^15 voxels a side needs no 2^30-column grid.
std::optional<double> highest_surface_z(const map::MapSet& set, const Lattice& lattice, double surface_radius,
                                        std::size_t band_columns = std::size_t{1} << 22);
// The lattice of a map set's gain map (infogain_tiles): `area` as
// grid_area's for the one map (default: map_set_bounds), at `step`.
Lattice gain_lattice(const map::MapSet& set, const std::optional<Area>& area, double step);
// highest_surface_z of that lattice, Error where there is none (no seafloor
// to hold the altitude above); options.hold_z when given. What
// infogain_tiles holds the cameras of cells with no surface above, and the
// one map's hold_surface_z (infogain.hpp) bit for bit: computed once, it is
// what row jobs take as options.hold_z so that none reads the whole grid.
double hold_surface_z(const map::MapSet& set, const std::optional<Area>& area, double step,
                      const InfoGainOptions& options);
double hold_surface_z(const map::MapSet& set, const Lattice& lattice, double surface_radius);
// infogain_grid over a map set (GainMethod::exact): each tile read once, with
// the margin its rays reach (gain_margin_m; UsageError when the set's index
// allows less; `margin_m` replaces it, and tests show that a smaller one
// breaks the seams): its cells' local top surfaces, then their views' gains.
// The cameras of cells with no surface are held above the highest surface of
// the whole grid, as for one map (highest_surface_z, found the first time a
// cell needs it; options.hold_z instead when given, and then no tile outside
// the computed cells' margins is read), so the cells and values are
// infogain_grid's of the merged map bit for bit. `area` as grid_area's (default: map_set_bounds).
// UsageError for GainMethod::footprint. With `tile_row`, only that row of
// tiles is computed, as rugosity_tiles's; its values are still the whole
// grid's.
TiledGridReport infogain_tiles(const map::MapSet& set, const std::optional<Area>& area, double step,
                               const InfoGainOptions& options, const GridRowFn& each_row,
                               std::optional<double> margin_m = std::nullopt, const ProgressFn& progress = {},
                               std::optional<int> tile_row = std::nullopt);

// Writes tiled grids (auvsurvey_metrics_output): a CSV of every cell in the
// one map's order, and a folder of GeoTIFF tiles tile_<i>_<j>.tif with their
// GDAL VRT mosaic, mosaic.vrt. Either may be empty. Each tile is in place as
// soon as it is written; the CSV and the mosaic at finish().
class TiledGridWriter {
 public:
  TiledGridWriter(std::string csv, std::string dir);
  // One job's share of a run (a row of tiles): the CSV has the header only
  // when `header`, may hold no cell (an empty file), and no mosaic is
  // written (one over every job's tiles: gdalbuildvrt).
  void set_job(bool header) {
    job_ = true;
    header_ = header;
  }
  ~TiledGridWriter();
  void row(const Lattice& whole, const std::vector<GridPart>& parts);
  void finish();
  std::size_t tiles_written() const { return tiles_.size(); }

 private:
  struct Csv;
  std::unique_ptr<Csv> csv_;
  std::string dir_;
  std::vector<std::string> tiles_;
  bool job_ = false, header_ = true;
};

// oct-rugosity on a map set (auvsurvey_metrics_output): each output a CSV
// ("-": stdout) or a folder (a name ending in '/') of GeoTIFF tiles and
// their mosaic; UsageError for any other.
// `tile_row`: one job's row of tiles (rugosity_tiles, TiledGridWriter::set_job).
TiledGridReport write_rugosity_tiles(const map::MapSet& set, const RugosityOptions& options,
                                     const std::vector<std::string>& outputs, const ProgressFn& progress = {},
                                     std::optional<int> tile_row = std::nullopt);

// oct-infogain on a map set (auvsurvey_metrics_output): outputs as
// write_rugosity_tiles's, `tile_row` too (it needs `area`).
TiledGridReport write_infogain_tiles(const map::MapSet& set, const std::optional<Area>& area, double step,
                                     const InfoGainOptions& options, const std::vector<std::string>& outputs,
                                     const ProgressFn& progress = {}, std::optional<int> tile_row = std::nullopt);

}  // namespace auvsurvey::metrics
