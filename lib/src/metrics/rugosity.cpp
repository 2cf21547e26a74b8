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
  // Plus the rounding of the coordinates themselves: a UTM northing of 8e6 m
  // carries 1e-9 m, which is 1e-8 of a 0.1 m column, and would move a window
  // edge that lies on a column centre to the other side of it.
  const double slack = kEdgeSlack + 8.0 * std::numeric_limits<double>::epsilon() *
                                        (std::abs(a) + std::abs(b) + std::abs(c0)) / step;
  r.first = static_cast<long long>(std::ceil((a - c0) / step - slack));
  r.last = static_cast<long long>(std::ceil((b - c0) / step - slack)) - 1;
  r.first = std::max(r.first, 0LL);
  r.last = std::min(r.last, static_cast<long long>(n) - 1);
  return r;
}

long long nearest_index(double x, double c0, double step, std::size_t n) {
  const long long k = std::llround((x - c0) / step);
  return std::clamp(k, 0LL, static_cast<long long>(n) - 1);
}

// Clips a range of the whole grid's columns to a part's own, whose first
// column is `shift` columns further on.
IndexRange shifted(IndexRange r, long long shift, std::size_t n) {
  if (r.empty()) return r;
  r.first = std::max(r.first - shift, 0LL);
  r.last = std::min(r.last - shift, static_cast<long long>(n) - 1);
  return r;
}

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

// The plane z = a x + b y + c fitted by least squares to `count` heights,
// from their sums x, y, z, xx, xy, yy, xz, yz (x, y from the window's first
// column); false when fewer than three or collinear.
bool plane_gradient(const double* sum, double count, double& a, double& b) {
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

// The whole grid's columns (those rugosity_grid reads from one map for a
// lattice: under it and half a window and a column around it), as
// OccupancyMap::columns would place them: a part of the grid computes its
// windows on these, so that they hold the same columns as the whole's.
struct ColumnFrame {
  double x0 = 0.0, y0 = 0.0;
  std::size_t nx = 0, ny = 0;
};
void column_box(const Lattice& g, std::size_t i0, std::size_t i1, std::size_t j0, std::size_t j1, double window_m,
                double res, Eigen::Vector2d& cmin, Eigen::Vector2d& cmax) {
  const double margin = 0.5 * window_m + res;
  cmin = Eigen::Vector2d(g.x_min + static_cast<double>(i0) * g.cell, g.y_min + static_cast<double>(j0) * g.cell).array() - margin;
  cmax = Eigen::Vector2d(g.x_min + static_cast<double>(i1) * g.cell, g.y_min + static_cast<double>(j1) * g.cell).array() + margin;
}
ColumnFrame column_frame(const Lattice& g, double window_m, double res, const Eigen::Vector3d& origin) {
  Eigen::Vector2d cmin, cmax;
  column_box(g, 0, g.nx, 0, g.ny, window_m, res, cmin, cmax);
  // As OccupancyMap::columns snaps its box.
  const double kx0 = std::floor((cmin.x() - origin.x()) / res), kx1 = std::floor((cmax.x() - origin.x()) / res);
  const double ky0 = std::floor((cmin.y() - origin.y()) / res), ky1 = std::floor((cmax.y() - origin.y()) / res);
  ColumnFrame f;
  f.x0 = origin.x() + (kx0 + 0.5) * res;
  f.y0 = origin.y() + (ky0 + 0.5) * res;
  f.nx = static_cast<std::size_t>(kx1 - kx0 + 1);
  f.ny = static_cast<std::size_t>(ky1 - ky0 + 1);
  return f;
}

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

namespace {

void check_window(const RugosityOptions& options, double res) {
  options.observed.validate();
  if (!std::isfinite(options.window_m) || options.window_m <= 0.0)
    throw UsageError("window must be a positive number of metres");
  if (options.window_m > 1e4) throw UsageError("window must be at most 10 km");
  if (options.window_m < min_window_m(res) - kEdgeSlack)
    throw UsageError("window " + human_number(options.window_m) + " m is under " +
                     human_number(kMinWindowColumns) + " columns of the map's " + human_number(res) +
                     " m: use a window of at least " + human_number(min_window_m(res)) + " m");
}

// Cells [i0, i1) x [j0, j1) of the lattice g, from the map's columns around
// them. Every window sum runs over the window's own columns in one order
// (rows of columns west to east, then the rows south to north), with x and y
// counted from the window's first column, so a cell's values depend on the
// columns of its window alone, not on how far the part reaches: a map-set
// tile with its margin gives the one map's values bit for bit.
Grid rugosity_cells(const map::OccupancyMap& map, const RugosityOptions& options, const Lattice& g, std::size_t i0,
                    std::size_t i1, std::size_t j0, std::size_t j1, const ProgressFn& progress) {
  const double res = map.resolution();
  const double cell = g.cell;
  const ColumnFrame whole = column_frame(g, options.window_m, res, map.frame().origin);

  Grid grid;
  grid.lattice = Lattice{g.x_min + static_cast<double>(i0) * cell, g.y_min + static_cast<double>(j0) * cell, cell,
                         i1 - i0, j1 - j0};
  grid.crs = map.frame().crs;
  const std::size_t nxp = i1 - i0, nyp = j1 - j0;

  // Columns under the part and half a window around it, so that windows near
  // its edge still see what the map knows beyond it.
  Eigen::Vector2d cmin, cmax;
  column_box(g, i0, i1, j0, j1, options.window_m, res, cmin, cmax);
  report_progress(progress, "reading columns", 0, nyp);
  map::ColumnGrid columns = map.columns(cmin, cmax, options.max_cells);
  // Where the part's columns start among the whole grid's (0 for the whole).
  const long long shift_x = std::llround((columns.x0 - whole.x0) / res);
  const long long shift_y = std::llround((columns.y0 - whole.y0) / res);
  // OctoMap hands out voxel centres in float; put them back on the lattice
  // (local z = (k + 0.5) res) so heights, and the rugosity of flat ground, are exact.
  const double z0 = map.frame().origin.z();
  for (auto& c : columns.cells)
    if (!std::isnan(c.top_occupied_z))
      c.top_occupied_z = z0 + (std::round((c.top_occupied_z - z0) / res - 0.5) + 0.5) * res;
  const std::vector<double> heights = top_heights(columns, options.top);
  const ColumnSlopes slopes = column_slopes(heights, columns.nx, columns.ny, res);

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

  // Each cell's own columns (ci, cj) and window (wi, wj), found among the
  // whole grid's columns, then in the part's.
  const double half_window = 0.5 * options.window_m;
  std::vector<IndexRange> ci(nxp), wi(nxp), cj(nyp), wj(nyp);
  for (std::size_t i = 0; i < nxp; ++i) {
    const double x = g.x_of(i0 + i);
    IndexRange c = centres_in(x - 0.5 * cell, x + 0.5 * cell, whole.x0, res, whole.nx);
    if (c.empty()) c.first = c.last = nearest_index(x, whole.x0, res, whole.nx);
    ci[i] = shifted(c, shift_x, columns.nx);
    wi[i] = shifted(centres_in(x - half_window, x + half_window, whole.x0, res, whole.nx), shift_x, columns.nx);
  }
  long long v_lo = std::numeric_limits<long long>::max(), v_hi = -1;
  for (std::size_t j = 0; j < nyp; ++j) {
    const double y = g.y_of(j0 + j);
    IndexRange c = centres_in(y - 0.5 * cell, y + 0.5 * cell, whole.y0, res, whole.ny);
    if (c.empty()) c.first = c.last = nearest_index(y, whole.y0, res, whole.ny);
    cj[j] = shifted(c, shift_y, columns.ny);
    wj[j] = shifted(centres_in(y - half_window, y + half_window, whole.y0, res, whole.ny), shift_y, columns.ny);
    if (!wj[j].empty()) v_lo = std::min(v_lo, wj[j].first), v_hi = std::max(v_hi, wj[j].last);
  }

  // Per output column, the sums along each row of columns over its window's
  // width: fast rugosity (sum, count), the slopes, and the plane's moments
  // (count, x, xx, z, xz).
  enum { kR, kN, kU, kV, kPn, kPx, kPxx, kPz, kPxz, kChannels };
  const std::size_t rows = v_hi >= v_lo ? static_cast<std::size_t>(v_hi - v_lo + 1) : 0;
  std::vector<double> row_sums(rows * kChannels);
  for (std::size_t i = 0; i < nxp; ++i) {
    report_progress(progress, "rugosity", i, nxp);
    std::fill(row_sums.begin(), row_sums.end(), 0.0);
    if (!wi[i].empty())
      for (std::size_t r = 0; r < rows; ++r) {
        const std::size_t v = static_cast<std::size_t>(v_lo) + r;
        double* h = &row_sums[r * kChannels];
        for (long long u = wi[i].first; u <= wi[i].last; ++u) {
          const std::size_t k = v * columns.nx + static_cast<std::size_t>(u);
          if (!std::isnan(slopes.r[k])) {
            h[kR] += slopes.r[k];
            h[kN] += 1.0;
            h[kU] += slopes.dzu[k];
            h[kV] += slopes.dzv[k];
          }
          const double z = heights[k];
          if (!std::isnan(z)) {
            const double x = static_cast<double>(u - wi[i].first) * res;
            h[kPn] += 1.0;
            h[kPx] += x;
            h[kPxx] += x * x;
            h[kPz] += z;
            h[kPxz] += x * z;
          }
        }
      }
    const double x = g.x_of(i0 + i);
    for (std::size_t j = 0; j < nyp; ++j) {
      const double y = g.y_of(j0 + j);
      double p_max = kNaN, z_max = kNaN;
      double n_columns = 0.0, n_observed = 0.0, n_unknown = 0.0;
      for (long long v = cj[j].first; v <= cj[j].last; ++v) {
        for (long long u = ci[i].first; u <= ci[i].last; ++u) {
          const map::ColumnSummary& c = columns.at(static_cast<std::size_t>(u), static_cast<std::size_t>(v));
          if (c.known_voxels > 0 && !(c.max_probability <= p_max)) p_max = c.max_probability;
          if (!std::isnan(c.top_occupied_z) && !(c.top_occupied_z <= z_max)) z_max = c.top_occupied_z;
          const ColumnState st = column_state(map, c, columns.x0 + static_cast<double>(u) * res,
                                              columns.y0 + static_cast<double>(v) * res, options.observed);
          n_columns += 1.0;
          if (st == ColumnState::observed) n_observed += 1.0;
          if (st == ColumnState::unknown) n_unknown += 1.0;
        }
      }
      const std::size_t k = j * nxp + i;
      occupancy.values[k] = p_max;
      // Halves decide, so that one unknown column no longer hides a cell the
      // camera saw almost whole (and one observed column does not claim it).
      const double f_observed = n_columns > 0.0 ? n_observed / n_columns : kNaN;
      const double f_unknown = n_columns > 0.0 ? n_unknown / n_columns : kNaN;
      observed_fraction.values[k] = f_observed;
      unknown_fraction.values[k] = f_unknown;
      const ColumnState cell_state = f_observed >= 0.5  ? ColumnState::observed
                                     : f_unknown > 0.5 ? ColumnState::unknown
                                                       : ColumnState::uncertain;
      state.values[k] = static_cast<double>(cell_state);
      top_z.values[k] = z_max;
      double s = 0.0, n = 0.0, su = 0.0, sv = 0.0, count = 0.0;
      double sums[8] = {0, 0, 0, 0, 0, 0, 0, 0};  // x, y, z, xx, xy, yy, xz, yz
      if (!wi[i].empty() && !wj[j].empty())
        for (long long v = wj[j].first; v <= wj[j].last; ++v) {
          const double* h = &row_sums[static_cast<std::size_t>(v - v_lo) * kChannels];
          const double yy = static_cast<double>(v - wj[j].first) * res;
          s += h[kR];
          n += h[kN];
          su += h[kU];
          sv += h[kV];
          count += h[kPn];
          sums[0] += h[kPx];
          sums[1] += yy * h[kPn];
          sums[2] += h[kPz];
          sums[3] += h[kPxx];
          sums[4] += yy * h[kPx];
          sums[5] += yy * yy * h[kPn];
          sums[6] += h[kPxz];
          sums[7] += yy * h[kPz];
        }
      (void)x;
      (void)y;
      rugosity_n.values[k] = n;
      rugosity_mean.values[k] = n > 0.0 ? at_least_one(s / n) : kNaN;
      // The window's surface over its projection on the least-squares plane
      // (see the header): sum |s| over |n . sum s|, s = (-res dzu, -res dzv, res^2).
      double a = 0.0, b = 0.0;
      rugosity_plane.values[k] = kNaN;
      if (n > 0.0 && plane_gradient(sums, count, a, b)) {
        const double projected = std::abs(res * n + a * su + b * sv) / std::sqrt(1.0 + a * a + b * b);
        if (projected > 0.0) rugosity_plane.values[k] = at_least_one(res * s / projected);
      }
    }
  }
  report_progress(progress, "rugosity", nxp, nxp);
  return grid;
}

}  // namespace

Grid rugosity_grid(const map::OccupancyMap& map, const RugosityOptions& options, const ProgressFn& progress) {
  const double res = map.resolution();
  check_window(options, res);
  const double cell = options.cell.value_or(res);
  const Area area = options.area ? grid_area(map, options.area) : surface_area(map);
  const Lattice g = lattice_over(area, cell, options.max_cells);
  return rugosity_cells(map, options, g, 0, g.nx, 0, g.ny, progress);
}

double rugosity_margin_m(const RugosityOptions& options, double res) {
  const double cell = options.cell.value_or(res);
  return 0.5 * options.window_m + res + 0.5 * cell;
}

Grid rugosity_grid_part(const map::OccupancyMap& map, const RugosityOptions& options, const Lattice& lattice,
                        std::size_t i0, std::size_t i1, std::size_t j0, std::size_t j1, const ProgressFn& progress) {
  check_window(options, map.resolution());
  if (!(i0 < i1 && i1 <= lattice.nx && j0 < j1 && j1 <= lattice.ny))
    throw UsageError("grid part outside its lattice");
  if ((i1 - i0) * (j1 - j0) > options.max_cells) throw Error("grid part of more cells than the limit");
  return rugosity_cells(map, options, lattice, i0, i1, j0, j1, progress);
}

}  // namespace auvsurvey::metrics
