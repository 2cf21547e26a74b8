// The gain map of a map set, tile by tile (metrics/tiled.hpp).
#include <algorithm>
#include <cmath>
#include <limits>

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
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  bool any = false;
  for (const map::TileKey key : tiles) {
    const map::OccupancyMap tile = set.read_tile(key);
    if (tile.empty()) continue;
    any = true;
    Eigen::Vector3d a, b;
    tile.bounds(a, b);
    lo = lo.cwiseMin(a.head<2>());
    hi = hi.cwiseMax(b.head<2>());
  }
  if (!any) throw Error(set.dir(), "the map set is empty: it knows no voxel");
  return Area{lo, hi};
}

TiledGridReport infogain_tiles(const map::MapSet& set, const std::optional<Area>& area, double step,
                               const InfoGainOptions& options, const GridRowFn& each_row,
                               std::optional<double> margin_m, const ProgressFn& progress) {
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
  // The one map's area: the given one, checked against the tiles' boxes, or the tiles' bounds.
  const Area a = area ? map_set_area(set, area) : map_set_bounds(set);
  TiledGridReport report;
  report.lattice = lattice_over(a, step, std::size_t{1} << 22);
  report.margin_m = margin;
  const Lattice& g = report.lattice;
  const auto columns = detail::runs(g.nx, [&](std::size_t i) { return g.x_of(i); }, index.frame.origin.x(), index.tile_edge);
  const auto rows = detail::runs(g.ny, [&](std::size_t j) { return g.y_of(j); }, index.frame.origin.y(), index.tile_edge);
  for (const auto& r : rows)
    for (const auto& c : columns)
      if (!set.on_grid(map::TileKey{c.tile, r.tile})) throw Error(set.dir(), "the grid reaches past the map set's grid");

  // Pass 1: every cell's local top surface, and the highest, which holds the
  // cameras of cells with none (as GainCache::ensure_surfaces).
  std::vector<double> surface(g.size(), kNaN);
  const std::size_t total = 2 * rows.size() * columns.size();
  std::size_t done = 0;
  {
    detail::MarginReader reader(set, margin);
    for (const auto& r : rows)
      for (const auto& c : columns) {
        report_progress(progress, "information gain tiles", done++, total);
        const map::OccupancyMap region = reader.region(map::TileKey{c.tile, r.tile});
        const std::size_t w = c.end - c.first;
        parallel_for(
            w * (r.end - r.first),
            [&](std::size_t n) {
              const std::size_t i = c.first + n % w, j = r.first + n / w;
              const std::optional<double> z = local_surface_z(region, g.x_of(i), g.y_of(j), options.surface_radius);
              if (z) surface[j * g.nx + i] = *z;
            },
            options.threads, 64);
      }
  }
  double highest = kNaN;
  for (double z : surface)
    if (!std::isnan(z) && !(z <= highest)) highest = z;
  if (std::isnan(highest))
    throw Error(set.dir(), "the map has no occupied voxel under the grid, so no seafloor to hold the altitude above");

  // Pass 2: each view's gain from its tile and the margin its rays reach.
  const std::vector<Eigen::Vector3d> rays = view_rays(options.camera, options.stride);
  const double ln2 = std::log(2.0);
  detail::MarginReader reader(set, margin);
  for (const auto& r : rows) {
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
      for (std::size_t n = 0; n < w * h; ++n) {
        const std::size_t i = c.first + n % w, j = r.first + n / w;
        const double z = (std::isnan(surface[j * g.nx + i]) ? highest : surface[j * g.nx + i]) + options.altitude;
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
