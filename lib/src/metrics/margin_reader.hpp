#pragma once
// What the tile-local products of a map set share (metrics/tiled.hpp):
// reading a tile with its neighbours' margin, and cutting a lattice's cells
// by the tile their centre lies in.
#include <functional>
#include <map>
#include <set>
#include <utility>
#include <vector>

#include "auvsurvey/map/map_set.hpp"

namespace auvsurvey::metrics::detail {

// A tile and its neighbours' margin, each tile file read twice at most
// rather than nine times: the first time a tile is read, the strips its
// neighbours will need are cut from it and kept until they are used (in
// row-major order: two rows of strips at most). With `consumer`, strips are
// cut only for the tiles it accepts: those region() will be asked for (a job
// of one row reads its neighbours' rows only for the strips its row needs).
class MarginReader {
 public:
  MarginReader(const map::MapSet& set, double margin, std::function<bool(map::TileKey)> consumer = {})
      : set_(set), margin_(margin), consumer_(std::move(consumer)) {}

  map::OccupancyMap region(map::TileKey key) {
    // Strips for tiles already done (or never to be: off the lattice's rows) go.
    for (auto it = strips_.begin(); it != strips_.end();)
      it = it->first.first < key ? strips_.erase(it) : std::next(it);
    std::vector<map::OccupancyMap> pieces;
    pieces.reserve(9);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const map::TileKey n{key.x + dx, key.y + dy};
        if (!set_.on_grid(n) || !set_.has_tile(n)) continue;
        if (n == key) {
          map::OccupancyMap own = set_.read_tile(n);
          if (cut_.insert(n).second) cut(n, own);
          pieces.push_back(std::move(own));
          continue;
        }
        if (cut_.insert(n).second) cut(n, set_.read_tile(n));
        const auto it = strips_.find({key, n});
        if (it == strips_.end()) continue;
        pieces.push_back(std::move(it->second));
        strips_.erase(it);
      }
    if (pieces.empty()) return set_.empty_map();
    std::vector<const map::OccupancyMap*> parts;
    for (const auto& p : pieces) parts.push_back(&p);
    return map::OccupancyMap::assemble(parts, set_.margin_box(key, margin_));
  }

 private:
  // The strips of `source` its neighbours read.
  void cut(map::TileKey source, const map::OccupancyMap& tile) {
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const map::TileKey c{source.x + dx, source.y + dy};
        if (c == source || !set_.on_grid(c) || (consumer_ && !consumer_(c))) continue;
        map::OccupancyMap strip = map::OccupancyMap::assemble({&tile}, set_.margin_box(c, margin_));
        if (!strip.empty() || !strip.surface_heights().empty() || !strip.camera_coverage().empty())
          strips_.emplace(std::make_pair(c, source), std::move(strip));
      }
  }

  const map::MapSet& set_;
  double margin_;
  std::function<bool(map::TileKey)> consumer_;
  std::map<std::pair<map::TileKey, map::TileKey>, map::OccupancyMap> strips_;  // (consumer, source)
  std::set<map::TileKey> cut_;
};

// Runs of cells by the tile their centre lies in: (tile index, first, end).
struct Run {
  int tile = 0;
  std::size_t first = 0, end = 0;
};
inline std::vector<Run> runs(std::size_t n, const std::function<double(std::size_t)>& centre, double origin, double edge) {
  std::vector<Run> out;
  for (std::size_t i = 0; i < n; ++i) {
    const int t = static_cast<int>(std::floor((centre(i) - origin) / edge));
    if (out.empty() || out.back().tile != t) out.push_back(Run{t, i, i});
    out.back().end = i + 1;
  }
  return out;
}

}  // namespace auvsurvey::metrics::detail
