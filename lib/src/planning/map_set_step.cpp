// Planning on a map set (map_set_step.hpp): the tiles a step reads, the
// horizon's window, and the informed planner's 2D maps block by block.
#include "auvsurvey/planning/map_set_step.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "adaptive_detail.hpp"
#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"

namespace auvsurvey::planning {

using namespace detail;

namespace {

bool same_area(const Area& a, const Area& b) { return a.min == b.min && a.max == b.max; }

Area grown(const Area& a, double by) {
  return Area{a.min - Eigen::Vector2d::Constant(by), a.max + Eigen::Vector2d::Constant(by)};
}

// Whether the map knows a voxel over the box (its XY bounds overlap it), as
// the 2D maps decide whether to read a planning tile.
bool knows_over(const map::OccupancyMap& map, const Area& box) {
  if (map.empty()) return false;
  Eigen::Vector3d lo, hi;
  map.bounds(lo, hi);
  return !(box.max.x() <= lo.x() || box.min.x() >= hi.x() || box.max.y() <= lo.y() || box.min.y() >= hi.y());
}

std::string area_text(const Area& a) {
  return io::format_double(a.min.x()) + "," + io::format_double(a.min.y()) + "," + io::format_double(a.max.x()) +
         "," + io::format_double(a.max.y());
}

}  // namespace

Area step_window(const Area& area, double cell, double x, double y, double horizon_m) {
  if (!(horizon_m > 0.0) || !std::isfinite(horizon_m)) return area;
  const double tile = static_cast<double>(kPlanningTileCells) * cell;
  Area w;
  for (int a = 0; a < 2; ++a) {
    const double p = a == 0 ? x : y;
    const double tiles = std::ceil((area.max[a] - area.min[a]) / tile - 1e-9);
    const double t0 = std::clamp(std::floor((p - horizon_m - area.min[a]) / tile), 0.0, tiles - 1.0);
    const double t1 = std::clamp(std::ceil((p + horizon_m - area.min[a]) / tile), t0 + 1.0, tiles);
    w.min[a] = area.min[a] + t0 * tile;
    w.max[a] = t1 >= tiles ? area.max[a] : area.min[a] + t1 * tile;
  }
  return w;
}

double step_reach(const AdaptiveOptions& options, Method method, double resolution) {
  // planning_maps: half a rugosity window and two voxels (cached_maps' reach).
  double reach = 0.5 * options.rugosity_window_m + 2.0 * resolution;
  if (method == Method::fb || options.beta == 0.0) return reach + resolution;  // no gain is read
  // footprint_gains: the top surface within the footprint's half diagonal and
  // the surface radius (and two voxels) of the lattice.
  const sensors::CameraModel& cam = options.gain.camera;
  const double hw = options.altitude * 0.5 * static_cast<double>(cam.width) / cam.fx;
  const double hh = options.altitude * 0.5 * static_cast<double>(cam.height) / cam.fy;
  reach = std::max(reach, std::hypot(hw, hh) + options.surface_radius + 2.0 * resolution);
  // Exact views: at gain cell centres holding a planning cell's centre, rays
  // of at most max_range.
  if (options.gain.method == metrics::GainMethod::exact)
    reach = std::max(reach, options.gain.max_range + options.gain_cell + resolution);
  return reach + resolution;
}

namespace {

// The key columns the box touches (offset by 2^15), clamped to the cube:
// [x0, x1) x [y0, y1).
map::ColumnBox columns_touched(const map::MapSet& set, const Area& box) {
  const map::MapSetIndex& ix = set.index();
  const Eigen::Vector2d o = ix.frame.origin.head<2>();
  const double res = ix.resolution;
  auto key = [&](double v, double origin) {
    return std::clamp(std::floor((v - origin) / res) + 32768.0, 0.0, 65535.0);
  };
  map::ColumnBox columns;
  columns.x0 = static_cast<std::uint32_t>(key(box.min.x(), o.x()));
  columns.y0 = static_cast<std::uint32_t>(key(box.min.y(), o.y()));
  columns.x1 = static_cast<std::uint32_t>(key(box.max.x(), o.x())) + 1;
  columns.y1 = static_cast<std::uint32_t>(key(box.max.y(), o.y())) + 1;
  return columns;
}

}  // namespace

std::vector<map::TileKey> tiles_within(const map::MapSet& set, const Area& box) {
  const map::ColumnBox columns = columns_touched(set, box);
  const double n = static_cast<double>(set.index().tile_voxels());
  auto tile = [&](std::uint32_t k) { return static_cast<int>(std::floor((static_cast<double>(k) - 32768.0) / n)); };
  std::vector<map::TileKey> keys;
  for (int ty = tile(columns.y0); ty <= tile(columns.y1 - 1); ++ty)
    for (int tx = tile(columns.x0); tx <= tile(columns.x1 - 1); ++tx)
      if (set.on_grid(map::TileKey{tx, ty})) keys.push_back(map::TileKey{tx, ty});
  return keys;
}

map::OccupancyMap read_area(const map::MapSet& set, const Area& box, std::size_t* tiles_read) {
  const map::ColumnBox columns = columns_touched(set, box);
  std::vector<map::OccupancyMap> pieces;
  for (const map::TileKey k : tiles_within(set, box)) {
    if (!set.has_tile(k)) continue;  // a missing tile is unknown ground
    const map::OccupancyMap whole = set.read_tile(k);
    if (tiles_read) ++*tiles_read;
    if (whole.empty()) continue;
    pieces.push_back(map::OccupancyMap::assemble({&whole}, columns));
  }
  std::vector<const map::OccupancyMap*> parts;
  for (const auto& p : pieces) parts.push_back(&p);
  if (parts.empty()) return set.empty_map();
  if (parts.size() == 1) return std::move(pieces.front());
  return map::OccupancyMap::assemble(parts, columns);
}

void check_area(const map::MapSet& set, const Area& area) {
  const std::vector<map::TileKey> tiles = set.tiles();
  if (tiles.empty()) return;
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const map::TileKey k : tiles) {
    Eigen::Vector2d a, b;
    set.box_of(k, a, b);
    if (!(area.max.x() <= a.x() || area.min.x() >= b.x() || area.max.y() <= a.y() || area.min.y() >= b.y())) return;
    lo = lo.cwiseMin(a);
    hi = hi.cwiseMax(b);
  }
  throw Error(set.dir(), "area " + area_text(area) + " lies outside the map set, whose tiles cover " +
                             area_text(Area{lo, hi}));
}

ReplanStep replan_within(const WindowMap& map_for, const VehiclePose& pose, Method method,
                         const AdaptiveOptions& options, double horizon_m, HorizonReport* report) {
  if (!(horizon_m >= 0.0) || std::isinf(horizon_m)) throw UsageError("horizon must be 0 or a positive length");
  if (horizon_m > 0.0 && horizon_m < options.cell)
    throw UsageError("horizon must be at least one planning cell (" + human_number(options.cell) + " m)");
  options.validate();
  HorizonReport own;
  HorizonReport& r = report ? *report : own;
  r = HorizonReport{};
  if (horizon_m == 0.0) {  // the whole area, as replan
    r.window = options.area;
    return replan(map_for(options.area), pose, method, options);
  }
  for (double h = horizon_m;; h *= 2.0) {
    const Area window = step_window(options.area, options.cell, pose.x, pose.y, h);
    AdaptiveOptions o = options;
    o.area = window;
    const map::OccupancyMap& map = map_for(window);
    r.window = window;
    r.horizon_m = h;
    ReplanStep step;
    if (knows_over(map, window) || map.empty()) {
      step = replan(map, pose, method, o);
    } else {
      // Nothing known over the window: unknown ground, not an area off the map.
      const map::OccupancyMap unknown(map.resolution(), map.frame());
      step = replan(unknown, pose, method, o);
    }
    if (!step.done || same_area(window, options.area)) return step;
    ++r.tries;
  }
}

ReplanStep replan_within(const map::OccupancyMap& map, const VehiclePose& pose, Method method,
                         const AdaptiveOptions& options, double horizon_m, HorizonReport* report) {
  if (horizon_m > 0.0) {
    options.validate();
    check_area(map, options);  // the survey's area must meet the map; a window need not
  }
  return replan_within([&](const Area&) -> const map::OccupancyMap& { return map; }, pose, method, options,
                       horizon_m, report);
}

ReplanStep replan_within(const map::MapSet& set, const VehiclePose& pose, Method method,
                         const AdaptiveOptions& options, double horizon_m, HorizonReport* report) {
  options.validate();
  check_area(set, options.area);
  const double reach = step_reach(options, method, set.index().resolution);
  map::OccupancyMap local = set.empty_map();
  std::size_t tiles = 0;
  HorizonReport own;
  HorizonReport& r = report ? *report : own;
  ReplanStep step = replan_within(
      [&](const Area& window) -> const map::OccupancyMap& {
        local = set.empty_map();  // the last window's tiles go first
        local = read_area(set, grown(window, reach), &tiles);
        return local;
      },
      pose, method, options, horizon_m, &r);
  r.tiles_read = tiles;
  return step;
}

PlanningMaps planning_maps(const map::MapSet& set, const AdaptiveOptions& options, std::size_t* tiles_read,
                           SetMapsCache* cache) {
  check_area(set, options.area);
  PlanningMaps m;
  init_maps(options, m);
  const metrics::Lattice& g = m.lattice;
  const std::size_t tnx = tiles_along(g.nx), tny = tiles_along(g.ny);
  // Blocks of planning tiles about two set tiles on a side: each reads the
  // set's tiles its planning tiles reach (a margin of half a rugosity window
  // and a few voxels), so memory holds a few tiles at a time.
  const double tile_m = static_cast<double>(kPlanningTileCells) * g.cell;
  const auto block = static_cast<std::size_t>(std::max(1.0, std::round(2.0 * set.index().tile_edge / tile_m)));
  const double reach = 0.5 * options.rugosity_window_m + 3.0 * set.index().resolution;
  std::vector<std::uint8_t> state;
  std::vector<double> rugosity, top_z;
  for (std::size_t bj = 0; bj < tny; bj += block)
    for (std::size_t bi = 0; bi < tnx; bi += block) {
      const std::size_t i1 = std::min(tnx, bi + block), j1 = std::min(tny, bj + block);
      // The block's cells: columns [c0, c1), rows [r0, r1) of the lattice.
      const std::size_t c0 = bi * kPlanningTileCells, c1 = std::min(g.nx, i1 * kPlanningTileCells);
      const std::size_t r0 = bj * kPlanningTileCells, r1 = std::min(g.ny, j1 * kPlanningTileCells);
      const Area box{{g.x_min + static_cast<double>(c0) * g.cell, g.y_min + static_cast<double>(r0) * g.cell},
                     {g.x_min + static_cast<double>(c1) * g.cell, g.y_min + static_cast<double>(r1) * g.cell}};
      const Area reads = grown(box, reach);
      const std::size_t cells = (c1 - c0) * (r1 - r0);
      BlockKey key;
      if (cache) {
        cache->count_block();
        key = block_key(set, options, MapsBlock{bi, bj, i1, j1}, reads);
        if (cache->lookup(key, cells, state, rugosity, top_z)) {
          for (std::size_t r = r0, q = 0; r < r1; ++r)
            for (std::size_t c = c0; c < c1; ++c, ++q) {
              const std::size_t k = r * g.nx + c;
              m.state[k] = static_cast<metrics::ColumnState>(state[q]);
              m.rugosity[k] = rugosity[q];
              m.top_z[k] = top_z[q];
            }
          continue;
        }
      }
      const map::OccupancyMap local = read_area(set, reads, tiles_read);
      // An empty block's planning tiles stay unknown, as planning_maps leaves them.
      if (!local.empty())
        for (std::size_t tj = bj; tj < j1; ++tj)
          for (std::size_t ti = bi; ti < i1; ++ti) read_tile(local, options, m, tj * tnx + ti);
      if (!cache) continue;
      state.resize(cells);
      rugosity.resize(cells);
      top_z.resize(cells);
      for (std::size_t r = r0, q = 0; r < r1; ++r)
        for (std::size_t c = c0; c < c1; ++c, ++q) {
          const std::size_t k = r * g.nx + c;
          state[q] = static_cast<std::uint8_t>(m.state[k]);
          rugosity[q] = m.rugosity[k];
          top_z[q] = m.top_z[k];
        }
      cache->store(key, state, rugosity, top_z);
    }
  finish_maps(options, m);
  return m;
}

std::vector<double> prior_rugosity(const map::MapSet& prior, const InformedOptions& options, SetMapsCache* cache) {
  options.validate();
  PlanningMaps maps = planning_maps(prior, options.base, nullptr, cache);
  return maps.any_surface ? std::move(maps.rugosity) : std::vector<double>{};
}

InformedStep plan_informed(const map::MapSet& set, const VehiclePose& pose, const InformedOptions& options,
                           const std::vector<double>* prior_rugosity, std::size_t* tiles_read,
                           SetMapsCache* cache) {
  options.validate();
  const auto t0 = Clock::now();
  PlanningMaps maps = planning_maps(set, options.base, tiles_read, cache);
  const double maps_s = seconds_since(t0);
  // The step reads the map only for its 2D maps: a stand-in of the set's
  // frame with them adopted gives the one map's step.
  const map::OccupancyMap stand_in = set.empty_map();
  ReplanCache adopted;
  adopted.adopt(stand_in, options.base, std::move(maps));
  InformedStep step = plan_informed(stand_in, pose, options, prior_rugosity, &adopted);
  step.maps_s += maps_s;
  return step;
}

}  // namespace auvsurvey::planning
