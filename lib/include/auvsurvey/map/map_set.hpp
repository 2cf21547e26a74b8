#pragma once
// Map sets: a survey-sized site as a folder of OctoMap tiles (issue 28).
//
// One map holds the whole site in memory; a square kilometre at 0.1 m is
// about a billion leaves. A map set cuts the site into square tiles on a
// fixed grid of the map frame, each a plain .ot file that stock OctoMap tools
// read, plus an index (auvsurvey-formats(5), "Map sets"):
//
//   DIR/index.mapset          resolution, tile edge, margin, frame origin, CRS
//   DIR/tile_<i>_<j>.ot       the voxels of tile (i, j), with its .frame sidecar
//
// Every tile shares the set's frame, so a voxel has the same octree key in a
// tile as in the one map the site would be: tile (i, j) holds the key columns
// kx in [2^15 + i n, 2^15 + (i+1) n), ky likewise, n = tile edge / resolution
// (a power of two, so a tile is whole octree nodes and a pruned leaf never
// crosses a tile's edge). Put together (assemble), the tiles are that map.
//
// Writing streams: scans are routed to the tiles their rays cross and kept in
// spill files, one a tile, in input order; each tile is then made alone from
// its scans, so memory holds one tile at a time whatever the order of the
// input. Tile-local products (oct-rugosity) read a tile with a margin of its
// neighbours' columns.

#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/map/insert.hpp"
#include "auvsurvey/map/occupancy_map.hpp"

namespace auvsurvey::map {

struct MapSetIndex {
  double resolution = 0.1;
  // Tile edge, metres: resolution x a power of two from 2^4 to 2^15.
  double tile_edge = 25.6;
  // How far a tile-local product may read into the neighbours, metres (at
  // most the tile edge): it bounds their windows (oct-rugosity's window is
  // at most 2 (margin - resolution)).
  double margin = 5.0;
  MapFrame frame;

  // Voxels along a tile's edge.
  std::uint32_t tile_voxels() const;
  // Throws UsageError naming the bad field.
  void validate() const;
  // The tile edge a user asked for, or the default of 256 voxels.
  static double default_tile_edge(double resolution) { return 256.0 * resolution; }
};

// Tiles in row-major order, south to north, west to east: the order of a
// grid's rows (metrics/grid.hpp).
struct TileKey {
  int x = 0, y = 0;
  bool operator<(const TileKey& o) const { return y != o.y ? y < o.y : x < o.x; }
  bool operator==(const TileKey& o) const { return x == o.x && y == o.y; }
  bool operator!=(const TileKey& o) const { return !(*this == o); }
};

class MapSet {
 public:
  // The name of the index inside the folder.
  static constexpr const char* kIndexName = "index.mapset";
  // Whether `path` names a map set: it ends in '/', or is a folder holding an index.
  static bool names_map_set(const std::string& path);

  // A new, empty set in `dir` (made if missing). Error when `dir` already
  // holds an index or tiles (update it with open()), or is not a folder.
  static MapSet create(const std::string& dir, const MapSetIndex& index);
  // Reads the index. Error (naming the folder or the index) when it is
  // missing or damaged.
  static MapSet open(const std::string& dir);
  // A new set that the jobs of one run write together, a row of tiles each
  // (--tile-row): every job writes the same index, atomically, so the set
  // is whole whichever jobs run and in whatever order. The index is written
  // as create() writes it, or left as it is where `dir` already holds the
  // same bytes (another job's); Error when it holds another index.
  static MapSet join(const std::string& dir, const MapSetIndex& index);

  const MapSetIndex& index() const { return index_; }
  const std::string& dir() const { return dir_; }
  std::string tile_path(TileKey key) const;

  // The tiles present, in TileKey order. Error for a tile name outside the
  // grid (past the addressable cube).
  std::vector<TileKey> tiles() const;
  bool has_tile(TileKey key) const;
  // Whether the tile lies inside the addressable cube of the frame.
  bool on_grid(TileKey key) const;
  // The tile holding a world point (its voxel's column); Error when it lies
  // outside the grid.
  TileKey tile_of(const Eigen::Vector3d& world) const;
  ColumnBox columns_of(TileKey key) const;
  // The tile's XY box, world metres.
  void box_of(TileKey key, Eigen::Vector2d& min, Eigen::Vector2d& max) const;

  // Reads a tile; Error when its resolution or frame differ from the index's
  // or it holds voxels outside its columns.
  OccupancyMap read_tile(TileKey key) const;
  // An empty map in the set's frame.
  OccupancyMap empty_map() const;
  // Writes the map's voxels in the tile's columns as the tile (atomically).
  void write_tile(TileKey key, const OccupancyMap& map) const;
  // The tile and `margin` metres of its neighbours' columns around it (at
  // most index().margin: UsageError past it), in one map.
  OccupancyMap read_with_margin(TileKey key, double margin) const;
  // The columns read_with_margin reads for a tile: its own and `margin`
  // metres (rounded up to whole columns) around them.
  ColumnBox margin_box(TileKey key, double margin) const;
  // Every tile in one map (for sites that fit one).
  OccupancyMap merged() const;

 private:
  MapSet(std::string dir, MapSetIndex index);
  std::string dir_;
  MapSetIndex index_;
  std::shared_ptr<const octomap::OcTree> keys_;  // an empty tree of the resolution: OctoMap's own coordToKey
};

struct TiledInsertReport {
  std::size_t scans = 0, points = 0;
  std::size_t tiles_written = 0;
  std::size_t spill_bytes = 0;  // the spill files' total size
};

// Streams scans into a map set. add() routes each ray (its whole length,
// cut at the model's max range) to every tile its voxels can lie in and
// appends the scan's share to that tile's spill file; finish() makes each
// tile from its scans in their order (from the tile already there when
// updating), so each tile's voxels get the same updates in the same order as
// in one map, and the tiles equal that map's columns. finish() makes the
// tiles on the library's threads (two finished tiles a thread in memory, and
// each thread's tile being made with its spill file read back whole) and
// writes them in key order, so the bytes do not depend on the thread count.
class TiledInserter {
 public:
  // `update`: tiles already in the set are read and updated; otherwise the
  // set must hold no tile. Spill files go to a folder inside the set, removed
  // when done. With `tile_row`, one job's share of a run: only the tiles of
  // that row of the grid (TileKey::y) get scans and are written (and, when not
  // updating, that row must hold no tile; the other rows may).
  TiledInserter(const MapSet& set, bool update, std::optional<int> tile_row = std::nullopt);
  ~TiledInserter();
  TiledInserter(const TiledInserter&) = delete;
  TiledInserter& operator=(const TiledInserter&) = delete;

  // Error naming `source` when a point or the origin lies outside the grid.
  void add(const Scan& scan, const std::string& source);
  TiledInsertReport finish(const ProgressFn& progress = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// oct-insert into a map set: what insert_cloud_files does for one map. A new
// set (`set` empty) is made in `dir` with the frame insert_cloud_files would
// choose, `tile_edge` and `margin`. With `tile_row`, one job of many
// (oct-insert --tile-row): every cloud is read and routed, only that row's
// tiles are made, and a new set is joined (MapSet::join), so the jobs' tiles
// together are the sequential run's, byte for byte.
TiledInsertReport insert_cloud_files_tiled(std::optional<MapSet>& set, const std::string& dir,
                                           const std::vector<std::string>& paths, const InsertOptions& options,
                                           const NewMapOptions& new_map, double tile_edge, double margin,
                                           InsertReport& report, const ProgressFn& progress = {},
                                           std::optional<int> tile_row = std::nullopt);

// A whole map cut into a new map set in `dir` (survey -o DIR/): the set's
// frame and resolution are the map's, its tile edge and margin `grid`'s, and
// each tile holding a voxel is written (renamed into place with the run's
// other outputs: io::CommitGroup). Error when `dir` exists and is not an
// empty folder: check_new_map_set_folder says so (UsageError) before a long
// run.
MapSet write_map_as_set(const OccupancyMap& map, const std::string& dir, const MapSetIndex& grid);
void check_new_map_set_folder(const std::string& dir);
// The grid of a set cut from a map of `resolution` (write_map_as_set sets
// the frame): each of `tile_edge` and `margin` given, else the `like` set's
// (the prior's), else the defaults (256 voxels; 5 m, or the tile edge where
// less). UsageError for a bad one.
MapSetIndex new_map_set_grid(double resolution, std::optional<double> tile_edge, std::optional<double> margin,
                             const MapSetIndex* like = nullptr);

}  // namespace auvsurvey::map
