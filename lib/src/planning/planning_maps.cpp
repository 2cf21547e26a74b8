#include <algorithm>
#include <cmath>
#include <cstdio>

#include "adaptive_detail.hpp"
#include "auvsurvey/io/polygon.hpp"
#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/csv.hpp"

namespace auvsurvey::planning {

using namespace detail;
using metrics::ColumnState;

// The 2D maps' steps, shared with map_set_step.cpp (adaptive_detail.hpp).
namespace detail {

// The tiles of the planning lattice, kPlanningTileCells on a side.
std::size_t tiles_along(std::size_t cells) { return (cells + kPlanningTileCells - 1) / kPlanningTileCells; }

// The 2D maps' lattice over the area, every cell unknown.
void init_maps(const AdaptiveOptions& options, PlanningMaps& m) {
  const Area area{{options.area.min.x(), options.area.min.y()}, {options.area.max.x(), options.area.max.y()}};
  m = PlanningMaps{};
  m.lattice = metrics::lattice_over(area, options.cell);
  const metrics::Lattice& g = m.lattice;
  const std::size_t n = g.size();
  m.inside.assign(n, 0);
  for (std::size_t j = 0; j < g.ny; ++j)
    for (std::size_t i = 0; i < g.nx; ++i)
      m.inside[j * g.nx + i] = g.x_of(i) <= options.area.max.x() && g.y_of(j) <= options.area.max.y();
  m.target = m.inside;
  if (options.polygon)
    for (std::size_t j = 0; j < g.ny; ++j)
      for (std::size_t i = 0; i < g.nx; ++i)
        if (m.target[j * g.nx + i]) m.target[j * g.nx + i] = options.polygon->contains({g.x_of(i), g.y_of(j)});
  m.state.assign(n, ColumnState::unknown);
  m.rugosity.assign(n, kNaN);
  m.top_z.assign(n, kNaN);
}

bool overlaps_bounds(const map::OccupancyMap& map, const Eigen::Vector2d& min, const Eigen::Vector2d& max) {
  Eigen::Vector3d bmin, bmax;
  map.bounds(bmin, bmax);
  return !(max.x() <= bmin.x() || min.x() >= bmax.x() || max.y() <= bmin.y() || min.y() >= bmax.y());
}

// Reads tile t of the 2D maps from the map; false when the tile lies outside
// the map's bounds (left unknown, and read again next time: the bounds grow).
bool read_tile(const map::OccupancyMap& map, const AdaptiveOptions& options, PlanningMaps& m, std::size_t t) {
  const metrics::Lattice& g = m.lattice;
  const std::size_t tnx = tiles_along(g.nx);
  const std::size_t i0 = (t % tnx) * kPlanningTileCells, j0 = (t / tnx) * kPlanningTileCells;
  const std::size_t ni = std::min(g.nx, i0 + kPlanningTileCells) - i0, nj = std::min(g.ny, j0 + kPlanningTileCells) - j0;
  const Eigen::Vector2d min(g.x_min + static_cast<double>(i0) * g.cell, g.y_min + static_cast<double>(j0) * g.cell);
  const Eigen::Vector2d max = min + Eigen::Vector2d(static_cast<double>(ni), static_cast<double>(nj)) * g.cell;
  for (std::size_t j = 0; j < nj; ++j)
    for (std::size_t i = 0; i < ni; ++i) {
      const std::size_t k = (j0 + j) * g.nx + i0 + i;
      m.state[k] = ColumnState::unknown;
      m.rugosity[k] = m.top_z[k] = kNaN;
    }
  if (!overlaps_bounds(map, min, max)) return false;
  metrics::RugosityOptions ro;
  ro.cell = options.cell;
  ro.area = Area{min, max};
  ro.window_m = options.rugosity_window_m;
  ro.top = options.rugosity_top;
  ro.observed = options.observed;
  const metrics::Grid grid = metrics::rugosity_grid(map, ro);
  if (grid.lattice.nx != ni || grid.lattice.ny != nj) throw Error("planning tile lattice mismatch (internal error)");
  const auto& state = grid.layer("state").values;
  const auto& rugosity = grid.layer("rugosity").values;
  const auto& top_z = grid.layer("top_z_m").values;
  for (std::size_t j = 0; j < nj; ++j)
    for (std::size_t i = 0; i < ni; ++i) {
      const std::size_t k = (j0 + j) * g.nx + i0 + i, q = j * ni + i;
      m.state[k] = static_cast<ColumnState>(static_cast<int>(state[q]));
      m.rugosity[k] = rugosity[q];
      m.top_z[k] = top_z[q];
    }
  return true;
}

void finish_maps(const AdaptiveOptions& options, PlanningMaps& m) {
  m.highest_top_z = options.unknown_surface_z;
  m.any_surface = false;
  for (std::size_t k = 0; k < m.lattice.size(); ++k)
    if (m.inside[k] && finite(m.top_z[k]) && (!m.any_surface || m.top_z[k] > m.highest_top_z)) {
      m.highest_top_z = m.top_z[k];
      m.any_surface = true;
    }
}

// The options the 2D maps depend on, and the map's lattice, as text.
std::string maps_key(const map::OccupancyMap& map, const AdaptiveOptions& o) {
  char buffer[512];
  const Eigen::Vector3d origin = map.frame().origin;
  // The polygon by identity: options share one, and a new one starts afresh.
  std::snprintf(buffer, sizeof buffer, "%a %a %a %a %a %a %a %a %a %a %a %a %a %d %p", o.area.min.x(), o.area.min.y(),
                o.area.max.x(), o.area.max.y(), o.cell, o.rugosity_window_m, o.observed.observed_p, o.observed.free_p,
                o.observed.clearance_m, map.resolution(), origin.x(), origin.y(), origin.z(),
                static_cast<int>(o.rugosity_top), static_cast<const void*>(o.polygon.get()));
  return buffer;
}

void check_area(const map::OccupancyMap& map, const AdaptiveOptions& options) {
  const Area& a = options.area;
  if (map.empty() || overlaps_bounds(map, {a.min.x(), a.min.y()}, {a.max.x(), a.max.y()})) return;
  Eigen::Vector3d bmin, bmax;
  map.bounds(bmin, bmax);
  throw Error("area " + io::format_double(a.min.x()) + "," + io::format_double(a.min.y()) + "," +
              io::format_double(a.max.x()) + "," + io::format_double(a.max.y()) + " lies outside the map, whose XY bounds are " +
              io::format_double(bmin.x()) + "," + io::format_double(bmin.y()) + "," + io::format_double(bmax.x()) + "," +
              io::format_double(bmax.y()));
}

// Brings the cache's 2D maps up to date with the map: the tiles that a brick
// changed since the last call can reach are read again.
const PlanningMaps& cached_maps(const map::OccupancyMap& map, const AdaptiveOptions& options, PlanningMaps& m,
                                std::vector<unsigned char>& valid, map::ChangeCursor& changes, std::string& key,
                                ReplanCache::Stats& stats) {
  check_area(map, options);
  const std::string now = maps_key(map, options);
  const auto changed = changes.changes(map);
  if (!changed || key != now || m.lattice.size() == 0) {
    init_maps(options, m);
    valid.assign(tiles_along(m.lattice.nx) * tiles_along(m.lattice.ny), 0);
    key = now;
  } else if (!changed->empty()) {
    const metrics::Lattice& g = m.lattice;
    const std::size_t tnx = tiles_along(g.nx), tny = tiles_along(g.ny);
    const double tile = static_cast<double>(kPlanningTileCells) * g.cell;
    // rugosity_grid reads the columns within half a window and a voxel of a
    // tile; one more voxel of slack for the voxel lattice's snapping.
    const double reach = 0.5 * options.rugosity_window_m + 2.0 * map.resolution();
    for (const map::Brick& b : *changed) {
      const double a0 = std::floor((b.min.x() - reach - g.x_min) / tile), a1 = std::floor((b.max.x() + reach - g.x_min) / tile);
      const double c0 = std::floor((b.min.y() - reach - g.y_min) / tile), c1 = std::floor((b.max.y() + reach - g.y_min) / tile);
      if (a1 < 0.0 || c1 < 0.0 || a0 >= static_cast<double>(tnx) || c0 >= static_cast<double>(tny)) continue;
      const auto i0 = static_cast<std::size_t>(std::max(0.0, a0)), j0 = static_cast<std::size_t>(std::max(0.0, c0));
      const auto i1 = static_cast<std::size_t>(std::min(static_cast<double>(tnx) - 1, a1));
      const auto j1 = static_cast<std::size_t>(std::min(static_cast<double>(tny) - 1, c1));
      for (std::size_t j = j0; j <= j1; ++j)
        for (std::size_t i = i0; i <= i1; ++i) valid[j * tnx + i] = 0;
    }
  }
  if (!map.empty())
    for (std::size_t t = 0; t < valid.size(); ++t) {
      if (valid[t]) {
        ++stats.tiles_reused;
        continue;
      }
      valid[t] = read_tile(map, options, m, t) ? 1 : 0;
      ++stats.tiles_computed;
    }
  finish_maps(options, m);
  return m;
}

}  // namespace detail

PlanningMaps planning_maps(const map::OccupancyMap& map, const AdaptiveOptions& options) {
  check_area(map, options);
  PlanningMaps m;
  init_maps(options, m);
  if (!map.empty()) {
    const std::size_t tiles = tiles_along(m.lattice.nx) * tiles_along(m.lattice.ny);
    for (std::size_t t = 0; t < tiles; ++t) read_tile(map, options, m, t);
  }
  finish_maps(options, m);
  return m;
}

const PlanningMaps& ReplanCache::maps(const map::OccupancyMap& map, const AdaptiveOptions& options) {
  return cached_maps(map, options, maps_, tile_valid_, changes_, key_, stats_);
}

void ReplanCache::adopt(const map::OccupancyMap& map, const AdaptiveOptions& options, PlanningMaps maps) {
  clear();
  key_ = maps_key(map, options);
  changes_.changes(map);
  tile_valid_.assign(tiles_along(maps.lattice.nx) * tiles_along(maps.lattice.ny), 1);
  maps_ = std::move(maps);
}

std::size_t planning_cell(const PlanningMaps& maps, double x, double y) {
  return cell_of(maps.lattice, maps.inside, x, y);
}

std::vector<double> local_top_surface(const PlanningMaps& maps, double radius) {
  const metrics::Lattice& g = maps.lattice;
  const std::size_t nx = g.nx, n = g.size();
  const auto reach = static_cast<long long>(std::floor(radius / g.cell + 1e-9));
  std::vector<double> surface(n, maps.highest_top_z);
  for (std::size_t k = 0; k < n; ++k) {
    const long long i = static_cast<long long>(k % nx), j = static_cast<long long>(k / nx);
    double top = kNaN;
    for (long long dj = -reach; dj <= reach; ++dj)
      for (long long di = -reach; di <= reach; ++di) {
        const long long a = i + di, b = j + dj;
        if (a < 0 || b < 0 || a >= static_cast<long long>(nx) || b >= static_cast<long long>(g.ny)) continue;
        const double z = maps.top_z[static_cast<std::size_t>(b) * nx + static_cast<std::size_t>(a)];
        if (finite(z) && !(z <= top)) top = z;
      }
    if (finite(top)) surface[k] = top;
  }
  return surface;
}

}  // namespace auvsurvey::planning
