// One map written as a map set (map_set.hpp): survey -o DIR/, whose loop
// holds the site in one map and cuts it into tiles only at the end.
#include <algorithm>
#include <filesystem>
#include <set>
#include <system_error>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/map/map_set.hpp"

namespace auvsurvey::map {
namespace fs = std::filesystem;

namespace {

// "" when `dir` may take a new set (missing, or an empty folder), else why not.
std::string why_not_new(const std::string& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return "";
  if (!fs::is_directory(dir, ec)) return "exists and is not a folder, so cannot be a new map set";
  if (!fs::is_empty(dir, ec)) return "is not empty: a new map set goes into a new or empty folder";
  return "";
}

}  // namespace

void check_new_map_set_folder(const std::string& dir) {
  if (const std::string why = why_not_new(dir); !why.empty()) throw UsageError(dir + " " + why);
}

MapSetIndex new_map_set_grid(double resolution, std::optional<double> tile_edge, std::optional<double> margin,
                             const MapSetIndex* like) {
  MapSetIndex index;
  index.resolution = resolution;
  index.tile_edge = tile_edge ? *tile_edge : like ? like->tile_edge : MapSetIndex::default_tile_edge(index.resolution);
  index.margin = margin ? *margin : like ? like->margin : std::min(MapSetIndex{}.margin, index.tile_edge);
  index.validate();
  return index;
}

MapSet write_map_as_set(const OccupancyMap& map, const std::string& dir, const MapSetIndex& grid) {
  MapSetIndex index = grid;
  index.resolution = map.resolution();
  index.frame = map.frame();
  index.validate();
  // Checked before the run too (check_new_map_set_folder): here the folder
  // filled while the run went on.
  if (const std::string why = why_not_new(dir); !why.empty()) throw Error(dir, why);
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
