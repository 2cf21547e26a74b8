// The gain map of a map set, tile by tile (metrics/tiled.hpp).
#include <algorithm>
#include <cmath>
#include <functional>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <utility>
#include <vector>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/quantity_error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/core/parallel.hpp"
#include "auvsurvey/core/pose.hpp"
#include "auvsurvey/metrics/tiled.hpp"
#include "margin_reader.hpp"

namespace auvsurvey::metrics {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

double gain_margin_m(const InfoGainOptions& options, double resolution) {
  options.validate();
  // A ray meets nothing past max_range: its XY reach is max_range times the
  // sine of its angle from straight down (the camera looks down, any heading).
  double sine = 0.0;
  for (const Eigen::Vector3d& ray : view_rays(options.camera, options.stride))
    sine = std::max(sine, std::hypot(ray.x(), ray.y()) / ray.norm());
  // The surface window, and a voxel more than either: columns snap outward.
  return std::max(options.max_range * sine, options.surface_radius) + 2.0 * resolution;
}

Area map_set_bounds(const map::MapSet& set) {
  const auto tiles = set.tiles();
  if (tiles.empty()) throw Error(set.dir(), "the map set has no tile: it knows no voxel");
  // A tile's voxels lie in its box, so each side's bound is that of the
  // outermost column (row) of tiles that holds a voxel: only those tiles are
  // read (a square site's perimeter), not the inner ones.
  std::map<map::TileKey, std::optional<std::pair<Eigen::Vector2d, Eigen::Vector2d>>> read;
  const auto bounds_of = [&](map::TileKey key) -> const std::optional<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& {
    auto it = read.find(key);
    if (it != read.end()) return it->second;
    std::optional<std::pair<Eigen::Vector2d, Eigen::Vector2d>> box;
    const map::OccupancyMap tile = set.read_tile(key);
    if (!tile.empty()) {
      Eigen::Vector3d a, b;
      tile.bounds(a, b);
      box.emplace(a.head<2>(), b.head<2>());
    }
    return read.emplace(key, box).first->second;
  };
  std::map<int, std::vector<map::TileKey>> by_x, by_y;
  for (const map::TileKey key : tiles) {
    by_x[key.x].push_back(key);
    by_y[key.y].push_back(key);
  }
  // The bound of one side: the first line of tiles, from outside in, that holds a voxel.
  const auto side = [&](auto begin, auto end, int axis, bool low) -> std::optional<double> {
    for (auto it = begin; it != end; ++it) {
      std::optional<double> v;
      for (const map::TileKey key : it->second)
        if (const auto& box = bounds_of(key)) {
          const double b = low ? box->first(axis) : box->second(axis);
          v = v ? (low ? std::min(*v, b) : std::max(*v, b)) : b;
        }
      if (v) return v;
    }
    return std::nullopt;
  };
  const std::optional<double> x0 = side(by_x.begin(), by_x.end(), 0, true);
  if (!x0) throw Error(set.dir(), "the map set is empty: it knows no voxel");
  // Some tile holds a voxel, so every side finds one.
  const double x1 = *side(by_x.rbegin(), by_x.rend(), 0, false);
  const double y0 = *side(by_y.begin(), by_y.end(), 1, true);
  const double y1 = *side(by_y.rbegin(), by_y.rend(), 1, false);
  return Area{Eigen::Vector2d(*x0, y0), Eigen::Vector2d(x1, y1)};
}

namespace {

// Column keys, in order, that some cell's surface window reaches along one
// axis: as local_surface_z's column box, [floor((c - r - o) / res),
// floor((c + r - o) / res)] about each cell centre c. The windows are a
// product (one x range a column of cells, one y range a row), so a column is
// in some cell's window exactly when its x key is in one of these ranges and
// its y key in one of the other axis's.
std::vector<std::pair<double, double>> window_keys(std::size_t n, const std::function<double(std::size_t)>& centre,
                                                   double radius, double origin, double res) {
  std::vector<std::pair<double, double>> out;
  for (std::size_t i = 0; i < n; ++i) {
    const double c = centre(i);
    const double k0 = std::floor((c - radius - origin) / res), k1 = std::floor((c + radius - origin) / res);
    if (!out.empty() && k0 <= out.back().second + 1.0) out.back().second = std::max(out.back().second, k1);
    else out.emplace_back(k0, k1);
  }
  return out;
}

bool in_keys(const std::vector<std::pair<double, double>>& keys, double k) {
  const auto it = std::upper_bound(keys.begin(), keys.end(), k,
                                   [](double v, const std::pair<double, double>& r) { return v < r.first; });
  return it != keys.begin() && k <= std::prev(it)->second;
}

}  // namespace

std::optional<double> highest_surface_z(const map::MapSet& set, const Lattice& g, double surface_radius,
                                        std::size_t band_columns) {
  const map::MapSetIndex& index = set.index();
  const double res = index.resolution;
  const Eigen::Vector3d& o = index.frame.origin;
  const auto xs = window_keys(g.nx, [&](std::size_t i) { return g.x_of(i); }, surface_radius, o.x(), res);
  const auto ys = window_keys(g.ny, [&](std::size_t j) { return g.y_of(j); }, surface_radius, o.y(), res);
  if (xs.empty() || ys.empty()) return std::nullopt;
  std::optional<double> highest;
  for (const map::TileKey key : set.tiles()) {
    // A tile no window reaches is not read.
    Eigen::Vector2d lo, hi;
    set.box_of(key, lo, hi);
    if (std::floor((hi.x() - o.x()) / res) < xs.front().first || std::floor((lo.x() - o.x()) / res) > xs.back().second ||
        std::floor((hi.y() - o.y()) / res) < ys.front().first || std::floor((lo.y() - o.y()) / res) > ys.back().second)
      continue;
    const map::OccupancyMap tile = set.read_tile(key);
    if (tile.empty()) continue;
    // A column lies whole in one tile, so its top is the merged map's.
    Eigen::Vector3d a, b;
    tile.bounds(a, b);
    const double kx0 = std::floor((a.x() - o.x()) / res), kx1 = std::floor((b.x() - o.x()) / res);
    const double ky0 = std::floor((a.y() - o.y()) / res), ky1 = std::floor((b.y() - o.y()) / res);
    const auto nx = static_cast<std::size_t>(kx1 - kx0 + 1);
    std::vector<char> in_x(nx);
    for (std::size_t ix = 0; ix < nx; ++ix) in_x[ix] = in_keys(xs, kx0 + static_cast<double>(ix));
    // In bands of rows: a tile may be 2^15 voxels a side, past what one
    // column grid holds (2^28 cells, gigabytes).
    const double band = std::max(1.0, std::floor(static_cast<double>(band_columns) / static_cast<double>(nx)));
    for (double k0 = ky0; k0 <= ky1; k0 += band) {
      const double k1 = std::min(ky1, k0 + band - 1.0);
      // The bands' boxes on column centres, which snap back to their own keys.
      const map::ColumnGrid columns =
          tile.columns(Eigen::Vector2d(o.x() + (kx0 + 0.5) * res, o.y() + (k0 + 0.5) * res),
                       Eigen::Vector2d(o.x() + (kx1 + 0.5) * res, o.y() + (k1 + 0.5) * res));
      for (std::size_t iy = 0; iy < columns.ny; ++iy) {
        if (!in_keys(ys, k0 + static_cast<double>(iy))) continue;
        for (std::size_t ix = 0; ix < columns.nx; ++ix) {
          const double top = columns.at(ix, iy).top_occupied_z;
          if (in_x[ix] && !std::isnan(top) && (!highest || top > *highest)) highest = top;
        }
      }
    }
  }
  if (!highest) return highest;
  // As local_surface_z, back onto the voxel lattice (monotone: the highest's snap is the highest snap).
  return o.z() + (std::round((*highest - o.z()) / res - 0.5) + 0.5) * res;
}

Lattice gain_lattice(const map::MapSet& set, const std::optional<Area>& area, double step) {
  // The one map's area: the given one, checked against the tiles' boxes, or the tiles' bounds.
  const Area a = area ? map_set_area(set, area) : map_set_bounds(set);
  return lattice_over(a, step, std::size_t{1} << 22);
}

double hold_surface_z(const map::MapSet& set, const Lattice& lattice, double surface_radius) {
  const std::optional<double> highest = highest_surface_z(set, lattice, surface_radius);
  if (!highest)
    throw Error(set.dir(), "the map has no occupied voxel under the grid, so no seafloor to hold the altitude above");
  return *highest;
}

double hold_surface_z(const map::MapSet& set, const std::optional<Area>& area, double step,
                      const InfoGainOptions& options) {
  options.validate();
  if (options.hold_z) return *options.hold_z;
  return hold_surface_z(set, gain_lattice(set, area, step), options.surface_radius);
}

TiledGridReport infogain_tiles(const map::MapSet& set, const std::optional<Area>& area, double step,
                               const InfoGainOptions& options, const GridRowFn& each_row,
                               std::optional<double> margin_m, const ProgressFn& progress,
                               std::optional<int> tile_row) {
  options.validate();
  if (options.method != GainMethod::exact)
    throw QuantityError("method", " must be exact for a map set's gain map: the footprint's sums are the one map's");
  const map::MapSetIndex& index = set.index();
  const double res = index.resolution;
  const double need = gain_margin_m(options, res);
  double margin = need;
  if (margin_m) {
    margin = *margin_m;
  } else if (need > index.margin + 1e-9) {
    throw UsageError("views of " + human_number(options.max_range) + " m rays need a margin of " + human_number(need) +
                     " m; the map set " + set.dir() + " has " + human_number(index.margin) +
                     " m (make it with a larger --margin, or lower --max-range)");
  }
  margin = std::min(margin, index.margin);
  TiledGridReport report;
  report.lattice = gain_lattice(set, area, step);
  report.margin_m = margin;
  const Lattice& g = report.lattice;
  const auto columns = detail::runs(g.nx, [&](std::size_t i) { return g.x_of(i); }, index.frame.origin.x(), index.tile_edge);
  const auto rows = detail::runs(g.ny, [&](std::size_t j) { return g.y_of(j); }, index.frame.origin.y(), index.tile_edge);
  for (const auto& r : rows)
    for (const auto& c : columns)
      if (!set.on_grid(map::TileKey{c.tile, r.tile})) throw Error(set.dir(), "the grid reaches past the map set's grid");

  // The cameras of cells with no local top surface are held above the
  // highest surface of the whole grid (as GainCache::ensure_surfaces), or
  // above options.hold_z when given: found once, from the tiles' column tops
  // (highest_surface_z), the first time a cell needs it, so a job of one row
  // reads every tile only when its row holds such a cell and no height is
  // given.
  std::optional<double> highest = options.hold_z;
  const auto hold_z = [&]() {
    if (!highest) highest = hold_surface_z(set, g, options.surface_radius);
    return *highest;
  };

  // Each tile read once with the margin its rays reach (more than the
  // surface window): its cells' local top surfaces, then their views' gains.
  const std::vector<Eigen::Vector3d> rays = view_rays(options.camera, options.stride);
  const double ln2 = std::log(2.0);
  const std::size_t total = (tile_row ? 1 : rows.size()) * columns.size();
  std::size_t done = 0;
  // Strips are cut only for the tiles whose cells are computed.
  const int first_tile = columns.front().tile, last_tile = columns.back().tile;
  detail::MarginReader reader(set, margin, [&](map::TileKey k) {
    return k.x >= first_tile && k.x <= last_tile &&
           (tile_row ? k.y == *tile_row : k.y >= rows.front().tile && k.y <= rows.back().tile);
  });
  for (const auto& r : rows) {
    if (tile_row && r.tile != *tile_row) continue;
    std::vector<GridPart> row;
    row.reserve(columns.size());
    for (const auto& c : columns) {
      report_progress(progress, "information gain tiles", done++, total);
      GridPart part;
      part.key = map::TileKey{c.tile, r.tile};
      part.i0 = c.first;
      part.j0 = r.first;
      const map::OccupancyMap region = reader.region(part.key);
      part.no_data = region.empty();
      const std::size_t w = c.end - c.first, h = r.end - r.first;
      Grid& grid = part.grid;
      grid.layers.reserve(3);  // the references below stay valid
      grid.lattice = Lattice{g.x_min + static_cast<double>(c.first) * g.cell,
                             g.y_min + static_cast<double>(r.first) * g.cell, g.cell, w, h};
      grid.crs = index.frame.crs;
      Layer& gain = grid.add_layer("gain_nats");
      Layer& fraction = grid.add_layer("gain_fraction");
      Layer& camera_z = grid.add_layer("camera_z_m");
      fraction.unit = "fraction of the maximum";
      parallel_for(
          w * h,
          [&](std::size_t n) {
            const std::size_t i = c.first + n % w, j = r.first + n / w;
            const std::optional<double> z = local_surface_z(region, g.x_of(i), g.y_of(j), options.surface_radius);
            camera_z.values[n] = z ? *z : kNaN;
          },
          options.threads, 64);
      for (std::size_t n = 0; n < w * h; ++n) {
        const std::size_t i = c.first + n % w, j = r.first + n / w;
        const double z = (std::isnan(camera_z.values[n]) ? hold_z() : camera_z.values[n]) + options.altitude;
        const Eigen::Vector3d p(g.x_of(i), g.y_of(j), z);
        if (!region.addressable(p))
          throw Error("camera position " + human_number(p.x()) + "," + human_number(p.y()) + "," +
                      human_number(p.z()) + " lies outside the map's addressable cube");
        camera_z.values[n] = z;
      }
      parallel_for(
          w * h,
          [&](std::size_t n) {
            const std::size_t i = c.first + n % w, j = r.first + n / w;
            const Eigen::Vector3d p(g.x_of(i), g.y_of(j), camera_z.values[n]);
            const ViewGain v = view_gain(region, downward_camera_pose(p, options.yaw), rays, options.max_range);
            gain.values[n] = v.gain_nats;
            fraction.values[n] = v.rays ? v.gain_nats / (v.rays * ln2) : kNaN;
          },
          options.threads, 1);
      row.push_back(std::move(part));
      ++report.tiles;
    }
    each_row(g, row);
  }
  report_progress(progress, "information gain tiles", total, total);
  return report;
}

}  // namespace auvsurvey::metrics
