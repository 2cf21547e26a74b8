// One map written as a map set (map_set.hpp): survey -o DIR/, whose loop
// holds the site in one map and cuts it into tiles only at the end.
#include <filesystem>
#include <set>
#include <system_error>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/map/map_set.hpp"

namespace auvsurvey::map {
namespace fs = std::filesystem;

void check_new_map_set_folder(const std::string& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return;
  if (!fs::is_directory(dir, ec)) throw UsageError(dir + " exists and is not a folder, so cannot be a new map set");
  if (!fs::is_empty(dir, ec)) throw UsageError(dir + " is not empty: a new map set goes into a new or empty folder");
}

MapSet write_map_as_set(const OccupancyMap& map, const std::string& dir, double tile_edge, double margin) {
  MapSetIndex index;
  index.resolution = map.resolution();
  index.tile_edge = tile_edge;
  index.margin = margin;
  index.frame = map.frame();
  index.validate();
  check_new_map_set_folder(dir);
  // Like every output of a run, the index and tiles are renamed into place
  // only when the run succeeds (io::CommitGroup).
  MapSet set = MapSet::create(dir, index);
  // The tiles that hold a voxel. A pruned leaf never crosses a tile's edge
  // but may cover several tiles: its first and last voxel centres name them.
  std::set<TileKey> keys;
  const double half_voxel = 0.5 * index.resolution;
  map.for_each_leaf([&](const Leaf& leaf) {
    const double reach = 0.5 * leaf.size - half_voxel;
    const TileKey lo = set.tile_of(leaf.center - Eigen::Vector3d(reach, reach, 0.0));
    const TileKey hi = set.tile_of(leaf.center + Eigen::Vector3d(reach, reach, 0.0));
    for (int y = lo.y; y <= hi.y; ++y)
      for (int x = lo.x; x <= hi.x; ++x) keys.insert(TileKey{x, y});
  });
  for (TileKey key : keys) set.write_tile(key, map);
  return set;
}

}  // namespace auvsurvey::map
