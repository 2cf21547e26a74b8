#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/metrics/tiled.hpp"
#include "margin_reader.hpp"

namespace auvsurvey::metrics {

Area map_set_area(const map::MapSet& set, const std::optional<Area>& requested) {
  const auto tiles = set.tiles();
  if (tiles.empty()) throw Error(set.dir(), "the map set has no tile: it knows no voxel");
  const double inf = std::numeric_limits<double>::infinity();
  Eigen::Vector2d occ_lo = Eigen::Vector2d::Constant(inf), occ_hi = -occ_lo;
  Eigen::Vector2d b_lo = occ_lo, b_hi = occ_hi;
  bool any = false;
  if (requested) {
    // A given area is checked against the tiles' boxes, from their names
    // alone: every job of a parallel run reads only its own tiles.
    for (const map::TileKey key : tiles) {
      Eigen::Vector2d lo, hi;
      set.box_of(key, lo, hi);
      b_lo = b_lo.cwiseMin(lo);
      b_hi = b_hi.cwiseMax(hi);
    }
    any = true;
  }
  // One tile in memory at a time; what surface_area and grid_area read of the one map.
  for (const map::TileKey key : requested ? std::vector<map::TileKey>{} : tiles) {
    const map::OccupancyMap tile = set.read_tile(key);
    if (tile.empty()) continue;
    any = true;
    Eigen::Vector3d lo, hi;
    tile.bounds(lo, hi);
    b_lo = b_lo.cwiseMin(lo.head<2>());
    b_hi = b_hi.cwiseMax(hi.head<2>());
    tile.for_each_leaf([&](const map::Leaf& leaf) {
      if (!(leaf.log_odds > 0.0f)) return;
      const Eigen::Vector2d half = Eigen::Vector2d::Constant(0.5 * leaf.size);
      occ_lo = occ_lo.cwiseMin(leaf.center.head<2>() - half);
      occ_hi = occ_hi.cwiseMax(leaf.center.head<2>() + half);
    });
  }
  if (!any) throw Error(set.dir(), "the map set is empty: it knows no voxel");
  if (!requested) {
    if ((occ_lo.array() < occ_hi.array()).all()) return Area{occ_lo, occ_hi};
    return Area{b_lo, b_hi};
  }
  const Area& a = *requested;
  if (!a.min.allFinite() || !a.max.allFinite() || (a.max.array() <= a.min.array()).any())
    throw UsageError("area must have finite corners with xmin < xmax and ymin < ymax");
  if (a.max.x() <= b_lo.x() || a.min.x() >= b_hi.x() || a.max.y() <= b_lo.y() || a.min.y() >= b_hi.y())
    throw Error(set.dir(), "area " + human_number(a.min.x()) + "," + human_number(a.min.y()) + "," +
                               human_number(a.max.x()) + "," + human_number(a.max.y()) +
                               " lies outside the map set, whose XY bounds are " + human_number(b_lo.x()) + "," +
                               human_number(b_lo.y()) + "," + human_number(b_hi.x()) + "," + human_number(b_hi.y()));
  return a;
}


TiledGridReport rugosity_tiles(const map::MapSet& set, const RugosityOptions& options, const GridRowFn& each_row,
                               std::optional<double> margin_m, const ProgressFn& progress,
                               std::optional<int> tile_row) {
  const map::MapSetIndex& index = set.index();
  const double res = index.resolution;
  RugosityOptions o = options;
  const double need = rugosity_margin_m(o, res);
  double margin = need + res;  // a column more than the windows reach: the map's column box snaps outward
  if (margin_m) {
    margin = *margin_m;
  } else if (need > index.margin + 1e-9) {
    throw UsageError("a " + human_number(o.window_m) + " m window needs a margin of " + human_number(need) +
                     " m; the map set " + set.dir() + " has " + human_number(index.margin) +
                     " m (make it with a larger --margin)");
  } else {
    margin = std::min(margin, index.margin);
  }
  const Area area = map_set_area(set, o.area);
  TiledGridReport report;
  report.lattice = lattice_over(area, o.cell.value_or(res), std::size_t{1} << 42);
  report.margin_m = margin;
  const Lattice& g = report.lattice;
  const auto columns = detail::runs(g.nx, [&](std::size_t i) { return g.x_of(i); }, index.frame.origin.x(), index.tile_edge);
  const auto rows = detail::runs(g.ny, [&](std::size_t j) { return g.y_of(j); }, index.frame.origin.y(), index.tile_edge);
  std::size_t done = 0;
  // Strips are cut only for the tiles whose cells are computed (a row job's row).
  detail::MarginReader reader(set, std::min(margin, index.margin), [&](map::TileKey k) {
    return !columns.empty() && !rows.empty() && k.x >= columns.front().tile && k.x <= columns.back().tile &&
           (tile_row ? k.y == *tile_row : k.y >= rows.front().tile && k.y <= rows.back().tile);
  });
  for (const detail::Run& r : rows) {
    if (tile_row && r.tile != *tile_row) continue;
    std::vector<GridPart> row;
    row.reserve(columns.size());
    for (const detail::Run& c : columns) {
      report_progress(progress, "rugosity tiles", done++, rows.size() * columns.size());
      GridPart part;
      part.key = map::TileKey{c.tile, r.tile};
      part.i0 = c.first;
      part.j0 = r.first;
      if (!set.on_grid(part.key)) throw Error(set.dir(), "the grid reaches past the map set's grid");
      const map::OccupancyMap region = reader.region(part.key);
      part.no_data = region.empty();
      part.grid = rugosity_grid_part(region, o, g, c.first, c.end, r.first, r.end);
      row.push_back(std::move(part));
      ++report.tiles;
    }
    each_row(g, row);
  }
  report_progress(progress, "rugosity tiles", done, rows.size() * columns.size());
  return report;
}

}  // namespace auvsurvey::metrics
