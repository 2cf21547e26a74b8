#pragma once
// A survey site made of real DEM tiles (any GDAL raster) set on synthetic
// sand: terrain-make --mosaic.
//
// The model, per placement of a tile:
//   - the tile's data is its valid cells plus its small holes (nodata areas
//     enclosed by data, up to fill_holes_m2), filled from their rim inwards;
//     nodata reaching the tile's edge and larger holes are outside it;
//   - levelled: the least-squares plane z = a x + b y + c of its valid cells
//     is subtracted, so what is left is relief about zero;
//   - feathered: a weight w rises from 0 at the edge of the data to 1 at
//     feather_m inside it (smoothstep of the Euclidean distance to the
//     nearest cell outside), so the tile fades into the sand;
//   - mirrored (x -> -x in the tile's frame) and turned counter-clockwise by
//     any angle about the centre of its data's bounding box, then moved to
//     its place on the site;
//   - set on the sand: z = (1 - w) sand(x, y) + w plane(x, y) + w relief,
//     where plane is the least-squares plane of the sand under the tile's
//     data, so the reef sits on the sand's swell without its ripples.
// Tiles never overlap: no two placements' data share a cell of an
// occupancy grid of at least 5 cm, and each lies wholly inside the site.
// The surface is a function of (x, y), so the DEM, the mesh and the texture
// sample it at their own resolutions, as for a synthetic terrain; the
// terrain's reef raster is w. A mosaic has no CRS: its coordinates are local
// metres, with the south-west corner at the site's origin.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/terrain/synthetic.hpp"
#include "auvsurvey/terrain/terrain.hpp"

namespace auvsurvey::terrain {

// Where one placement goes: the centre of its data at (x, y) of the site.
struct TilePlacement {
  double x = 0.0, y = 0.0;
  std::optional<double> angle_deg;  // counter-clockwise; unset: drawn by the seed
  std::optional<bool> mirror;       // unset: drawn by the seed when the angle is, else false
};

// "X,Y[,ANGLE_DEG[,MIRROR]]" with MIRROR 0 or 1. Throws UsageError.
TilePlacement parse_placement(const std::string& text);

struct MosaicOptions {
  std::vector<std::string> tiles;  // rasters; the first band is height (z up)
  // Placements: the i-th uses tile i mod tiles.size(). 0: one per tile, or
  // one per given place when there are more.
  std::size_t count = 0;
  std::vector<TilePlacement> places;  // the first placements; the rest are drawn
  // When set, each placement cuts a piece of WIDTH x LENGTH metres (in the
  // tile's own axes) at a seeded place in its tile, with at least half of its
  // cells valid, instead of using the whole tile.
  std::optional<std::array<double, 2>> piece_m;
  double feather_m = 0.2;
  double fill_holes_m2 = 0.01;  // enclosed nodata areas up to this are filled
  bool depth_positive_down = false;  // tiles hold depths: negate them
  // The site: extent, origin, DEM / mesh / texture cells and the seed, as
  // for synthetic terrain. kind flat sets the tiles on the plane z = 0; any
  // other kind on the synthetic sand (its swells and ripples, the same for
  // uneven and even). roughness is not used.
  SyntheticOptions site;
  std::size_t max_tries = 2000;  // random positions tried per placement
  // Throws UsageError for bad values (the site's as SyntheticOptions does).
  void validate() const;
};

struct PlacedTile {
  std::size_t tile = 0;  // index into MosaicOptions::tiles
  double x = 0, y = 0, angle_deg = 0;
  bool mirror = false;
  bool given = false;  // from MosaicOptions::places
  // The part of the tile used, in its cells (the whole tile without pieces).
  std::size_t col0 = 0, row0 = 0, cols = 0, rows = 0;
  std::size_t valid_cells = 0, filled_cells = 0;  // filled: small holes
  double tilt_deg = 0;    // of the plane removed
  double relief_m = 0;    // 5 % to 95 % range of the levelled heights
  double max_weight = 0;  // below 1 when the data is narrower than twice the feather
  std::size_t tries = 0;  // positions drawn before this one fitted (0: given)
};

struct MosaicReport {
  std::vector<PlacedTile> placed;
  double reef_fraction = 0;  // of DEM cells with a weight above 0
  double core_fraction = 0;  // of DEM cells with weight 1 (within 1e-6)
};

// Reads the tiles, places them and builds the terrain (mesh, DEM "height_m",
// texture, and reef "reef_weight"). Throws Error naming the tile for an
// unreadable tile, one with too little data to level, one in degrees, a
// piece that cannot be cut, or placements that do not fit; UsageError for bad
// options. Same options, same bytes, whatever the thread count.
Terrain make_mosaic_terrain(const MosaicOptions& options, MosaicReport* report = nullptr,
                            const ProgressFn& progress = {});

// The placements as CSV (tile path, x_m, y_m, angle_deg, mirror, the piece's
// cells, valid and filled cells, tilt, relief, max weight).
void write_placements_csv(const std::string& path, const MosaicOptions& options, const MosaicReport& report);

}  // namespace auvsurvey::terrain
