#include "auvsurvey/metrics/rugosity.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/io/csv.hpp"

namespace auvsurvey::metrics {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Slack when deciding whether a column centre lies on a window's edge: centres
// and edges are sums of the same resolution and differ only by rounding there.
constexpr double kEdgeSlack = 1e-9;

// Indices k of centres c0 + k step inside [a, b), clipped to [0, n).
struct IndexRange {
  long long first = 0, last = -1;  // inclusive; empty when last < first
  bool empty() const { return last < first; }
};
IndexRange centres_in(double a, double b, double c0, double step, std::size_t n) {
  IndexRange r;
  r.first = static_cast<long long>(std::ceil((a - c0) / step - kEdgeSlack));
  r.last = static_cast<long long>(std::ceil((b - c0) / step - kEdgeSlack)) - 1;
  r.first = std::max(r.first, 0LL);
  r.last = std::min(r.last, static_cast<long long>(n) - 1);
  return r;
}

long long nearest_index(double x, double c0, double step, std::size_t n) {
  const long long k = std::llround((x - c0) / step);
  return std::clamp(k, 0LL, static_cast<long long>(n) - 1);
}

// Summed-area table of a layer, (nx + 1) x (ny + 1), for O(1) window sums.
struct SummedArea {
  std::size_t nx = 0, ny = 0;
  std::vector<double> sum;
  std::vector<double> count;
  SummedArea(const std::vector<double>& values, std::size_t nx_, std::size_t ny_)
      : nx(nx_), ny(ny_), sum((nx_ + 1) * (ny_ + 1), 0.0), count((nx_ + 1) * (ny_ + 1), 0.0) {
    for (std::size_t j = 0; j < ny; ++j)
      for (std::size_t i = 0; i < nx; ++i) {
        const double v = values[j * nx + i];
        const bool has = std::isfinite(v);
        const std::size_t k = (j + 1) * (nx + 1) + (i + 1);
        sum[k] = (has ? v : 0.0) + sum[k - 1] + sum[k - (nx + 1)] - sum[k - (nx + 1) - 1];
        count[k] = (has ? 1.0 : 0.0) + count[k - 1] + count[k - (nx + 1)] - count[k - (nx + 1) - 1];
      }
  }
  // Over columns [i0, i1] x [j0, j1] inclusive.
  void window(const IndexRange& ri, const IndexRange& rj, double& s, double& c) const {
    if (ri.empty() || rj.empty()) {
      s = c = 0.0;
      return;
    }
    const auto at = [&](const std::vector<double>& t, long long i, long long j) {
      return t[static_cast<std::size_t>(j) * (nx + 1) + static_cast<std::size_t>(i)];
    };
    const long long i0 = ri.first, i1 = ri.last + 1, j0 = rj.first, j1 = rj.last + 1;
    s = at(sum, i1, j1) - at(sum, i0, j1) - at(sum, i1, j0) + at(sum, i0, j0);
    c = at(count, i1, j1) - at(count, i0, j1) - at(count, i1, j0) + at(count, i0, j0);
  }
};

// A ratio of areas that is at least 1 by construction, computed with
// rounding (window sums from summed-area tables cancel): values within 1e-12
// below 1 are 1. Anything further below is a fault and stays visible.
double at_least_one(double ratio) { return ratio < 1.0 && ratio > 1.0 - 1e-12 ? 1.0 : ratio; }

// Forward differences of the top heights, as the paper has them; the backward
// one where the forward neighbour has no surface (map edge, unknown or free
// column). r is NaN, and dzu, dzv with it, where a column has neither.
struct ColumnSlopes {
  std::vector<double> r, dzu, dzv;
};
ColumnSlopes column_slopes(const std::vector<double>& heights, std::size_t nx, std::size_t ny, double res) {
  ColumnSlopes s{std::vector<double>(nx * ny, kNaN), std::vector<double>(nx * ny, kNaN),
                 std::vector<double>(nx * ny, kNaN)};
  auto top = [&](long long i, long long j) {
    if (i < 0 || j < 0 || i >= static_cast<long long>(nx) || j >= static_cast<long long>(ny)) return kNaN;
    return heights[static_cast<std::size_t>(j) * nx + static_cast<std::size_t>(i)];
  };
  for (std::size_t j = 0; j < ny; ++j) {
    for (std::size_t i = 0; i < nx; ++i) {
      const long long li = static_cast<long long>(i), lj = static_cast<long long>(j);
      const double z = top(li, lj);
      if (std::isnan(z)) continue;
      double dzu = top(li + 1, lj) - z;
      if (std::isnan(dzu)) dzu = z - top(li - 1, lj);
      double dzv = top(li, lj + 1) - z;
      if (std::isnan(dzv)) dzv = z - top(li, lj - 1);
      if (std::isnan(dzu) || std::isnan(dzv)) continue;
      // |(res, 0, dzu) x (0, res, dzv)| / res^2, in a form that is exactly 1 on flat ground.
      const double gu = dzu / res, gv = dzv / res;
      const std::size_t k = j * nx + i;
      s.r[k] = std::sqrt(1.0 + gu * gu + gv * gv);
      s.dzu[k] = dzu;
      s.dzv[k] = dzv;
    }
  }
  return s;
}

// Least-squares plane z = a x + b y + c of the top heights in a window, from
// summed-area tables of the moments (x, y relative to the lattice origin to
// keep the sums small).
struct PlaneMoments {
  std::vector<SummedArea> tables;  // x, y, z, xx, xy, yy, xz, yz (count from any)
  PlaneMoments(const std::vector<double>& heights, std::size_t nx, std::size_t ny, double res) {
    const std::size_t n = nx * ny;
    std::vector<std::vector<double>> m(8, std::vector<double>(n, kNaN));
    for (std::size_t j = 0; j < ny; ++j)
      for (std::size_t i = 0; i < nx; ++i) {
        const std::size_t k = j * nx + i;
        const double z = heights[k];
        if (std::isnan(z)) continue;
        const double x = static_cast<double>(i) * res, y = static_cast<double>(j) * res;
        const double values[8] = {x, y, z, x * x, x * y, y * y, x * z, y * z};
        for (int c = 0; c < 8; ++c) m[c][k] = values[c];
      }
    for (auto& channel : m) tables.emplace_back(channel, nx, ny);
  }
  // The plane's gradient (a, b); false when fewer than three columns or collinear.
  bool gradient(const IndexRange& ri, const IndexRange& rj, double& a, double& b) const {
    double sum[8], count = 0.0;
    for (int c = 0; c < 8; ++c) tables[c].window(ri, rj, sum[c], count);
    if (count < 3.0) return false;
    const double mx = sum[0] / count, my = sum[1] / count, mz = sum[2] / count;
    const double cxx = sum[3] - count * mx * mx, cxy = sum[4] - count * mx * my, cyy = sum[5] - count * my * my;
    const double cxz = sum[6] - count * mx * mz, cyz = sum[7] - count * my * mz;
    const double det = cxx * cyy - cxy * cxy;
    if (!(det > 1e-12 * (cxx * cyy + 1e-30))) return false;
    a = (cxz * cyy - cyz * cxy) / det;
    b = (cyz * cxx - cxz * cxy) / det;
    return true;
  }
};

// The smoothest heights h with lo <= h <= hi column by column: projected SOR
// on the discrete Laplace equation (Cryer's method for the obstacle problem),
// red and black columns in turn so that the result does not depend on a
// visiting order. Columns where lo is NaN are holes: the Laplacian uses the
// neighbours that have a top. A column with lo == hi is pinned there.
std::vector<double> smoothest_surface(const std::vector<double>& start, const std::vector<double>& lo,
                                      const std::vector<double>& hi, std::size_t nx, std::size_t ny, double res) {
  std::vector<double> h = start;
  // Over-relaxation near the optimum for a few dozen columns between voxel
  // steps (a 5 % slope at 5 cm voxels: 40); the bounds keep it stable.
  constexpr double kOmega = 1.85;
  constexpr int kMaxSweeps = 3000;
  const double tolerance = 1e-6 * res;
  for (int sweep = 0; sweep < kMaxSweeps; ++sweep) {
    double change = 0.0;
    for (std::size_t colour = 0; colour < 2; ++colour)
      for (std::size_t j = 0; j < ny; ++j)
        for (std::size_t i = (j + colour) % 2; i < nx; i += 2) {
          const std::size_t k = j * nx + i;
          if (std::isnan(lo[k]) || lo[k] == hi[k]) continue;
          double sum = 0.0;
          int n = 0;
          auto add = [&](std::size_t kk) {
            if (!std::isnan(lo[kk])) {
              sum += h[kk];
              ++n;
            }
          };
          if (i > 0) add(k - 1);
          if (i + 1 < nx) add(k + 1);
          if (j > 0) add(k - nx);
          if (j + 1 < ny) add(k + nx);
          if (n == 0) continue;
          const double v = std::clamp(h[k] + kOmega * (sum / n - h[k]), lo[k], hi[k]);
          change = std::max(change, std::abs(v - h[k]));
          h[k] = v;
        }
    if (change < tolerance) break;
  }
  return h;
}

}  // namespace

const std::vector<std::string>& column_state_names() {
  static const std::vector<std::string> names = {"unknown", "uncertain", "observed"};
  return names;
}

void ObservedRule::validate() const {
  if (!(observed_p > 0.5 && observed_p < 1.0)) throw UsageError("observed-p must lie between 0.5 and 1");
  if (!(free_p > 0.0 && free_p <= 0.5)) throw UsageError("free-p must lie in (0, 0.5]");
  if (!(std::isfinite(clearance_m) && clearance_m >= 0.0 && clearance_m <= 100.0))
    throw UsageError("clearance must be between 0 and 100 m");
}

TopSurface parse_top_surface(const std::string& name) {
  if (name == "voxel") return TopSurface::voxel;
  if (name == "subvoxel") return TopSurface::subvoxel;
  throw UsageError("unknown top surface '" + name + "' (voxel or subvoxel)");
}

double min_window_m(double res) { return kMinWindowColumns * res; }

std::vector<double> column_rugosity(const map::ColumnGrid& columns) {
  std::vector<double> heights(columns.cells.size());
  for (std::size_t k = 0; k < heights.size(); ++k) heights[k] = columns.cells[k].top_occupied_z;
  return column_slopes(heights, columns.nx, columns.ny, columns.resolution).r;
}

std::vector<double> top_heights(const map::ColumnGrid& columns, TopSurface top) {
  const std::size_t n = columns.cells.size();
  std::vector<double> heights(n);
  for (std::size_t k = 0; k < n; ++k) heights[k] = columns.cells[k].top_occupied_z;
  if (top == TopSurface::voxel) return heights;
  // Pinned at the mean height of the hits around the top voxel where the map
  // recorded them (ColumnSummary::top_hit_z); free within the top voxel
  // elsewhere.
  const double half = 0.5 * columns.resolution;
  std::vector<double> lo(n), hi(n), start(n);
  bool free_columns = false;
  for (std::size_t k = 0; k < n; ++k) {
    const map::ColumnSummary& c = columns.cells[k];
    if (std::isnan(c.top_occupied_z)) {
      lo[k] = hi[k] = start[k] = kNaN;
    } else if (std::isfinite(c.top_hit_z)) {
      lo[k] = hi[k] = start[k] = c.top_hit_z;
    } else {
      lo[k] = c.top_occupied_z - half;
      hi[k] = c.top_occupied_z + half;
      start[k] = c.top_occupied_z;
      free_columns = true;
    }
  }
  if (!free_columns) return start;
  return smoothest_surface(start, lo, hi, columns.nx, columns.ny, columns.resolution);
}

ColumnState column_state(const map::OccupancyMap& map, const map::ColumnSummary& summary, double x, double y,
                         const ObservedRule& rule) {
  if (summary.known_voxels == 0) return ColumnState::unknown;
  if (std::isnan(summary.top_occupied_z)) return ColumnState::uncertain;
  // Seen by the camera, or not observed however often the sonar hit it: its
  // pings push voxels past any probability a single camera view reaches.
  if (map.camera_hits(x, y) == 0) return ColumnState::uncertain;
  // The column's most confident voxel, not its top one: where views overlap,
  // stereo noise puts the top hit of one view a voxel above another's, whose
  // ray then lowers it, so the top voxel of a well-seen column can sit below
  // observed_p while the surface voxel under it is confident.
  if (summary.max_probability < rule.observed_p) return ColumnState::uncertain;
  const double res = map.resolution();
  const auto above = static_cast<long long>(std::ceil(rule.clearance_m / res - kEdgeSlack));
  for (long long k = 1; k <= above; ++k) {
    const std::optional<double> p =
        map.probability(Eigen::Vector3d(x, y, summary.top_occupied_z + static_cast<double>(k) * res));
    if (!p || *p >= rule.free_p) return ColumnState::uncertain;
  }
  return ColumnState::observed;
}

Area grid_area(const map::OccupancyMap& map, const std::optional<Area>& requested) {
  if (map.empty()) throw Error("the map is empty: it knows no voxel");
  Eigen::Vector3d bmin, bmax;
  map.bounds(bmin, bmax);
  if (!requested) return Area{bmin.head<2>(), bmax.head<2>()};
  const Area& a = *requested;
  if (!a.min.allFinite() || !a.max.allFinite() || (a.max.array() <= a.min.array()).any())
    throw UsageError("area must have finite corners with xmin < xmax and ymin < ymax");
  if (a.max.x() <= bmin.x() || a.min.x() >= bmax.x() || a.max.y() <= bmin.y() || a.min.y() >= bmax.y())
    throw Error("area " + human_number(a.min.x()) + "," + human_number(a.min.y()) + "," +
                human_number(a.max.x()) + "," + human_number(a.max.y()) +
                " lies outside the map, whose XY bounds are " + human_number(bmin.x()) + "," +
                human_number(bmin.y()) + "," + human_number(bmax.x()) + "," + human_number(bmax.y()));
  return a;
}

Area surface_area(const map::OccupancyMap& map) {
  if (map.empty()) throw Error("the map is empty: it knows no voxel");
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  map.for_each_leaf([&](const map::Leaf& leaf) {
    if (!(leaf.log_odds > 0.0f)) return;
    const Eigen::Vector2d half = Eigen::Vector2d::Constant(0.5 * leaf.size);
    lo = lo.cwiseMin(leaf.center.head<2>() - half);
    hi = hi.cwiseMax(leaf.center.head<2>() + half);
  });
  if (!(lo.array() < hi.array()).all()) {
    Eigen::Vector3d bmin, bmax;
    map.bounds(bmin, bmax);
    return Area{bmin.head<2>(), bmax.head<2>()};
  }
  return Area{lo, hi};
}

Area snap_to_columns(const Area& area, const map::OccupancyMap& map) {
  const double res = map.resolution();
  const Eigen::Vector2d origin = map.frame().origin.head<2>();
  Area out;
  for (int a = 0; a < 2; ++a) {
    out.min[a] = origin[a] + std::floor((area.min[a] - origin[a]) / res + 1e-9) * res;
    out.max[a] = origin[a] + std::ceil((area.max[a] - origin[a]) / res - 1e-9) * res;
  }
  return out;
}

Area polygon_grid_area(const io::PolygonArea& polygons, const map::OccupancyMap& map) {
  if (map.empty()) throw Error("the map is empty: it knows no voxel");
  Eigen::Vector3d bmin, bmax;
  map.bounds(bmin, bmax);
  const Eigen::Vector2d lo = polygons.min.cwiseMax(bmin.head<2>()), hi = polygons.max.cwiseMin(bmax.head<2>());
  if (!(lo.array() < hi.array()).all())
    throw Error("the polygons (" + human_number(polygons.min.x()) + "," + human_number(polygons.min.y()) + " to " +
                human_number(polygons.max.x()) + "," + human_number(polygons.max.y()) +
                ") lie outside the map, whose XY bounds are " + human_number(bmin.x()) + "," +
                human_number(bmin.y()) + " to " + human_number(bmax.x()) + "," + human_number(bmax.y()));
  return snap_to_columns(Area{lo, hi}, map);
}

Grid rugosity_grid(const map::OccupancyMap& map, const RugosityOptions& options, const ProgressFn& progress) {
  options.observed.validate();
  const double res = map.resolution();
  const double cell = options.cell.value_or(res);
  if (!std::isfinite(options.window_m) || options.window_m <= 0.0)
    throw UsageError("window must be a positive number of metres");
  if (options.window_m > 1e4) throw UsageError("window must be at most 10 km");
  if (options.window_m < min_window_m(res) - kEdgeSlack)
    throw UsageError("window " + human_number(options.window_m) + " m is under " +
                     human_number(kMinWindowColumns) + " columns of the map's " + human_number(res) +
                     " m: use a window of at least " + human_number(min_window_m(res)) + " m");
  const Area area = options.area ? grid_area(map, options.area) : surface_area(map);

  Grid grid;
  grid.lattice = lattice_over(area, cell, options.max_cells);
  grid.crs = map.frame().crs;
  const Lattice& g = grid.lattice;

  // Columns under the grid and half a window around it, so that windows near
  // the grid's edge still see what the map knows beyond it.
  const double margin = 0.5 * options.window_m + res;
  const Eigen::Vector2d cmin = Eigen::Vector2d(g.x_min, g.y_min).array() - margin;
  const Eigen::Vector2d cmax =
      Eigen::Vector2d(g.x_min + g.nx * g.cell, g.y_min + g.ny * g.cell).array() + margin;
  report_progress(progress, "reading columns", 0, g.ny);
  map::ColumnGrid columns = map.columns(cmin, cmax, options.max_cells);
  // OctoMap hands out voxel centres in float; put them back on the lattice
  // (local z = (k + 0.5) res) so heights, and the rugosity of flat ground, are exact.
  const double z0 = map.frame().origin.z();
  for (auto& c : columns.cells)
    if (!std::isnan(c.top_occupied_z))
      c.top_occupied_z = z0 + (std::round((c.top_occupied_z - z0) / res - 0.5) + 0.5) * res;
  const std::vector<double> heights = top_heights(columns, options.top);
  const ColumnSlopes slopes = column_slopes(heights, columns.nx, columns.ny, res);
  const SummedArea rugosity(slopes.r, columns.nx, columns.ny);
  const SummedArea slope_u(slopes.dzu, columns.nx, columns.ny), slope_v(slopes.dzv, columns.nx, columns.ny);
  const PlaneMoments plane(heights, columns.nx, columns.ny, res);

  grid.layers.reserve(8);  // the references below must survive the later add_layer calls
  Layer& occupancy = grid.add_layer("occupancy");
  Layer& state = grid.add_layer("state", column_state_names());
  Layer& top_z = grid.add_layer("top_z_m");
  Layer& rugosity_mean = grid.add_layer("rugosity");
  Layer& rugosity_n = grid.add_layer("rugosity_n");
  Layer& rugosity_plane = grid.add_layer("rugosity_plane");
  Layer& observed_fraction = grid.add_layer("observed_fraction");
  Layer& unknown_fraction = grid.add_layer("unknown_fraction");
  occupancy.unit = "probability";
  rugosity_mean.unit = rugosity_plane.unit = "area ratio";
  rugosity_n.unit = "columns";
  observed_fraction.unit = unknown_fraction.unit = "fraction of columns";
  occupancy.description = "highest occupancy probability of the column's known voxels";
  state.description = "what is known of the column: unknown, uncertain (sonar alone, or no known water above), "
                      "observed (seen by a camera through known water)";
  top_z.description = "height of the centre of the column's highest occupied voxel (z up)";
  rugosity_mean.description = "fast rugosity: mean over the support window of the columns' surface over their "
                              "horizontal area (Li and Johnson-Roberson)";
  rugosity_n.description = "columns of the support window with a fast rugosity";
  rugosity_plane.description = "the window's surface over its area projected on its least-squares plane";
  observed_fraction.description = "fraction of the window's columns observed";
  unknown_fraction.description = "fraction of the window's columns unknown";

  const double half_window = 0.5 * options.window_m;
  for (std::size_t j = 0; j < g.ny; ++j) {
    report_progress(progress, "rugosity", j, g.ny);
    const double y = g.y_of(j);
    IndexRange cj = centres_in(y - 0.5 * cell, y + 0.5 * cell, columns.y0, res, columns.ny);
    if (cj.empty()) cj.first = cj.last = nearest_index(y, columns.y0, res, columns.ny);
    const IndexRange wj = centres_in(y - half_window, y + half_window, columns.y0, res, columns.ny);
    for (std::size_t i = 0; i < g.nx; ++i) {
      const double x = g.x_of(i);
      IndexRange ci = centres_in(x - 0.5 * cell, x + 0.5 * cell, columns.x0, res, columns.nx);
      if (ci.empty()) ci.first = ci.last = nearest_index(x, columns.x0, res, columns.nx);
      double p_max = kNaN, z_max = kNaN;
      double n_columns = 0.0, n_observed = 0.0, n_unknown = 0.0;
      for (long long v = cj.first; v <= cj.last; ++v) {
        for (long long u = ci.first; u <= ci.last; ++u) {
          const map::ColumnSummary& c = columns.at(static_cast<std::size_t>(u), static_cast<std::size_t>(v));
          if (c.known_voxels > 0 && !(c.max_probability <= p_max)) p_max = c.max_probability;
          if (!std::isnan(c.top_occupied_z) && !(c.top_occupied_z <= z_max)) z_max = c.top_occupied_z;
          const ColumnState s = column_state(map, c, columns.x0 + static_cast<double>(u) * res,
                                             columns.y0 + static_cast<double>(v) * res, options.observed);
          n_columns += 1.0;
          if (s == ColumnState::observed) n_observed += 1.0;
          if (s == ColumnState::unknown) n_unknown += 1.0;
        }
      }
      const std::size_t k = j * g.nx + i;
      occupancy.values[k] = p_max;
      // Halves decide, so that one unknown column no longer hides a cell the
      // camera saw almost whole (and one observed column does not claim it).
      const double f_observed = n_observed / n_columns, f_unknown = n_unknown / n_columns;
      observed_fraction.values[k] = f_observed;
      unknown_fraction.values[k] = f_unknown;
      const ColumnState cell_state = f_observed >= 0.5  ? ColumnState::observed
                                     : f_unknown > 0.5 ? ColumnState::unknown
                                                       : ColumnState::uncertain;
      state.values[k] = static_cast<double>(cell_state);
      top_z.values[k] = z_max;
      const IndexRange wi = centres_in(x - half_window, x + half_window, columns.x0, res, columns.nx);
      double s = 0.0, n = 0.0;
      rugosity.window(wi, wj, s, n);
      rugosity_n.values[k] = n;
      rugosity_mean.values[k] = n > 0.0 ? at_least_one(s / n) : kNaN;
      // The window's surface over its projection on the least-squares plane
      // (see the header): sum |s| over |n . sum s|, s = (-res dzu, -res dzv, res^2).
      double a = 0.0, b = 0.0, su = 0.0, sv = 0.0, unused = 0.0;
      rugosity_plane.values[k] = kNaN;
      if (n > 0.0 && plane.gradient(wi, wj, a, b)) {
        slope_u.window(wi, wj, su, unused);
        slope_v.window(wi, wj, sv, unused);
        const double projected = std::abs(res * n + a * su + b * sv) / std::sqrt(1.0 + a * a + b * b);
        if (projected > 0.0) rugosity_plane.values[k] = at_least_one(res * s / projected);
      }
    }
  }
  report_progress(progress, "rugosity", g.ny, g.ny);
  return grid;
}

}  // namespace auvsurvey::metrics
