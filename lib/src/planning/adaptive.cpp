#include "auvsurvey/planning/adaptive.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <queue>
#include <tuple>
#include <utility>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/core/pose.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/planning/dubins.hpp"

namespace auvsurvey::planning {
namespace {

using Clock = std::chrono::steady_clock;
using metrics::ColumnState;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kSqrt2 = 1.4142135623730951;
constexpr double kMaxArcStepRad = M_PI / 36.0;  // 5 degrees between arc samples, as the patterns
const double kLn2 = std::log(2.0);
constexpr long long kNormalRadius = 4;  // cells around the goal that set the direction beyond it

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

bool finite(double v) { return std::isfinite(v); }

// The 8 neighbours in a fixed order (so ties break the same way every run).
constexpr int kDi[8] = {1, -1, 0, 0, 1, -1, 1, -1};
constexpr int kDj[8] = {0, 0, 1, -1, 1, 1, -1, -1};

// Octile distance in cells between (i0, j0) and (i1, j1).
double octile(long long di, long long dj) {
  const double a = static_cast<double>(std::llabs(di)), b = static_cast<double>(std::llabs(dj));
  return std::max(a, b) + (kSqrt2 - 1.0) * std::min(a, b);
}

bool in_area(const Area& a, double x, double y) {
  return x >= a.x_min && x <= a.x_max && y >= a.y_min && y <= a.y_max;
}

std::size_t cell_of(const metrics::Lattice& g, const std::vector<unsigned char>& inside, double x, double y) {
  auto index = [](double v, double v0, double cell, std::size_t n) {
    const double k = std::floor((v - v0) / cell);
    return static_cast<long long>(std::clamp(k, 0.0, static_cast<double>(n) - 1.0));
  };
  long long i = index(x, g.x_min, g.cell, g.nx), j = index(y, g.y_min, g.cell, g.ny);
  // A cell straddling the area's far edge has its centre outside; its inner
  // neighbour holds the position then.
  while (i > 0 && !inside[static_cast<std::size_t>(j) * g.nx + static_cast<std::size_t>(i)]) --i;
  while (j > 0 && !inside[static_cast<std::size_t>(j) * g.nx + static_cast<std::size_t>(i)]) --j;
  return static_cast<std::size_t>(j) * g.nx + static_cast<std::size_t>(i);
}

// Douglas-Peucker: the points of `pts` to keep so that no dropped point lies
// farther than `tolerance` from the simplified polyline.
void simplify(const std::vector<Eigen::Vector2d>& pts, std::size_t a, std::size_t b, double tolerance,
              std::vector<unsigned char>& keep) {
  if (b <= a + 1) return;
  const Eigen::Vector2d ab = pts[b] - pts[a];
  const double len = ab.norm();
  double worst = -1.0;
  std::size_t at = a;
  for (std::size_t k = a + 1; k < b; ++k) {
    const Eigen::Vector2d ap = pts[k] - pts[a];
    const double d = len > 0.0 ? std::abs(ab.x() * ap.y() - ab.y() * ap.x()) / len : ap.norm();
    if (d > worst + 1e-12) {
      worst = d;
      at = k;
    }
  }
  if (worst <= tolerance) return;
  keep[at] = 1;
  simplify(pts, a, at, tolerance, keep);
  simplify(pts, at, b, tolerance, keep);
}

DubinsPath straight_piece(const Eigen::Vector2d& from, const Eigen::Vector2d& to) {
  DubinsPath p;
  const Eigen::Vector2d d = to - from;
  p.start = {from.x(), from.y(), std::atan2(d.y(), d.x())};
  p.lengths = {d.norm(), 0.0, 0.0};
  return p;
}

// The shortest path from `from` to the point `to` with a free final heading
// that turns first: an arc of the radius towards the point (to the side it
// lies on; with other_side, the other), then straight to it. nullopt when the
// point lies inside that turning circle.
std::optional<DubinsPath> turn_then_straight(const Pose2& from, const Eigen::Vector2d& to, double radius,
                                             bool other_side) {
  const Eigen::Vector2d p(from.x, from.y), h(std::cos(from.yaw), std::sin(from.yaw)), d = to - p;
  DubinsPath path;
  path.start = from;
  path.radius = radius;
  const double cross = h.x() * d.y() - h.y() * d.x();
  if (std::abs(cross) <= 1e-9 * std::max(1.0, d.norm()) && h.dot(d) >= 0.0 && !other_side) {
    path.lengths = {d.norm(), 0.0, 0.0};
    return path;
  }
  double side = cross >= 0.0 ? 1.0 : -1.0;  // +1: left
  if (other_side) side = -side;
  const Eigen::Vector2d centre = p + side * radius * Eigen::Vector2d(-h.y(), h.x());
  const Eigen::Vector2d c = to - centre;
  const double dist = c.norm();
  if (dist < radius * (1.0 + 1e-9)) return std::nullopt;
  const double phi = std::atan2(c.y(), c.x()), beta = std::acos(radius / dist);
  const double a0 = from.yaw - side * 0.5 * M_PI;  // the vehicle's angle on the circle
  const double a1 = side > 0.0 ? phi - beta : phi + beta;
  double arc = side > 0.0 ? a1 - a0 : a0 - a1;
  arc = std::fmod(arc, 2.0 * M_PI);
  if (arc < 0.0) arc += 2.0 * M_PI;
  if (arc > 2.0 * M_PI - 1e-9) arc = 0.0;
  path.word = {side > 0.0 ? 'L' : 'R', 'S', 'S'};
  path.lengths = {arc * radius, std::sqrt(std::max(0.0, dist * dist - radius * radius)), 0.0};
  return path;
}

// For a point inside the turning circle on its side: straight ahead until
// it lies just outside the circle, then turn_then_straight to it.
std::optional<std::pair<DubinsPath, DubinsPath>> straight_then_turn(const Pose2& from, const Eigen::Vector2d& to,
                                                                    double radius) {
  const Eigen::Vector2d p(from.x, from.y), h(std::cos(from.yaw), std::sin(from.yaw)), d = to - p;
  const double side = h.x() * d.y() - h.y() * d.x() >= 0.0 ? 1.0 : -1.0;
  const Eigen::Vector2d rel = to - (p + side * radius * Eigen::Vector2d(-h.y(), h.x()));
  const double along = rel.dot(h), r = radius * (1.0 + 1e-6);
  const double ahead = along + std::sqrt(std::max(0.0, along * along - rel.squaredNorm() + r * r)) + 1e-6;
  const Eigen::Vector2d q = p + ahead * h;
  const Pose2 at{q.x(), q.y(), from.yaw};
  const std::optional<DubinsPath> turn = turn_then_straight(at, to, radius, false);
  if (!turn) return std::nullopt;
  return std::make_pair(straight_piece(p, q), *turn);
}

bool piece_inside(const DubinsPath& piece, const Area& area, double step) {
  const double length = piece.length();
  const auto n = static_cast<std::size_t>(std::ceil(length / std::max(1e-3, 0.25 * step))) + 1;
  const double slack = 1e-9 * (1.0 + std::abs(area.x_max) + std::abs(area.y_max));
  Area grown{area.x_min - slack, area.y_min - slack, area.x_max + slack, area.y_max + slack};
  for (std::size_t k = 0; k <= n; ++k) {
    const Pose2 p = piece.at(length * static_cast<double>(k) / static_cast<double>(n));
    if (!in_area(grown, p.x, p.y)) return false;
  }
  return true;
}

// How far from p (inside the area) one can go along the unit vector d
// before leaving the area.
double reach_in_area(const Area& a, const Eigen::Vector2d& p, const Eigen::Vector2d& d) {
  double t = kInf;
  if (d.x() > 1e-12) t = std::min(t, (a.x_max - p.x()) / d.x());
  if (d.x() < -1e-12) t = std::min(t, (a.x_min - p.x()) / d.x());
  if (d.y() > 1e-12) t = std::min(t, (a.y_max - p.y()) / d.y());
  if (d.y() < -1e-12) t = std::min(t, (a.y_min - p.y()) / d.y());
  return std::max(0.0, t);
}

}  // namespace

const char* method_name(Method method) { return method == Method::proposed ? "proposed" : "fb"; }

RankRugosity parse_rank_rugosity(const std::string& name) {
  if (name == "beyond") return RankRugosity::beyond;
  if (name == "frontier") return RankRugosity::frontier;
  throw UsageError("unknown frontier rugosity '" + name + "' (beyond or frontier)");
}

metrics::InfoGainOptions AdaptiveOptions::default_gain_options() {
  metrics::InfoGainOptions g;
  g.stride = 8;
  g.method = metrics::GainMethod::footprint;
  return g;
}

void AdaptiveOptions::validate() const {
  const Area& a = area;
  if (!finite(a.x_min) || !finite(a.x_max) || !finite(a.y_min) || !finite(a.y_max))
    throw UsageError("area: coordinates must be finite");
  if (!(a.x_max > a.x_min) || !(a.y_max > a.y_min)) throw UsageError("area: needs x_min < x_max and y_min < y_max");
  if (!(cell > 0.0) || !finite(cell)) throw UsageError("planning cell must be positive and finite");
  if (!(gain_cell > 0.0) || !finite(gain_cell)) throw UsageError("gain cell must be positive and finite");
  if (a.x_max - a.x_min < cell || a.y_max - a.y_min < cell)
    throw UsageError("area must be at least one planning cell (" + human_number(cell) + " m) on each side");
  if ((a.x_max - a.x_min) / cell * ((a.y_max - a.y_min) / cell) > 1e8)
    throw UsageError("area holds more than 1e8 planning cells; use a larger cell");
  if (!(alpha > 0.0) || !finite(alpha)) throw UsageError("alpha (weight of length) must be positive and finite");
  if (!(beta >= 0.0) || !finite(beta)) throw UsageError("beta (weight of gain) must be non-negative and finite");
  if (!(update_period_m > 0.0) || !finite(update_period_m))
    throw UsageError("update period must be a positive number of metres");
  if (!(rugosity_window_m > 0.0) || rugosity_window_m > 1e4) throw UsageError("rugosity window must be in (0, 10 km]");
  if (!(altitude > 0.0) || altitude > 1000.0) throw UsageError("altitude must be in (0, 1000] m");
  if (!(surface_radius >= 0.0) || surface_radius > 100.0) throw UsageError("surface radius must be in [0, 100] m");
  if (!finite(unknown_surface_z)) throw UsageError("unknown-surface z must be finite");
  if (!(turn_radius >= 0.0) || !finite(turn_radius)) throw UsageError("turning radius must be non-negative and finite");
  if (!(step > 0.0) || !finite(step)) throw UsageError("waypoint step must be positive and finite");
  if (update_period_m / step > 1e7) throw UsageError("update period / step would need over 1e7 waypoints");
  if (min_cluster_cells < 1) throw UsageError("minimum cluster size must be at least one cell");
  if (!(segment_m >= 0.0) || !finite(segment_m)) throw UsageError("frontier segment must be a non-negative length");
  if (!(rank_distance_m >= 0.0) || !finite(rank_distance_m))
    throw UsageError("rank distance must be a non-negative length");
  if (!(overlap >= 0.0) || !(overlap < 1.0)) throw UsageError("lane overlap must be in [0, 1)");
  observed.validate();
  gain.validate();
}

// ---------------------------------------------------------------- 2D maps

namespace {

// The tiles of the planning lattice, kPlanningTileCells on a side.
std::size_t tiles_along(std::size_t cells) { return (cells + kPlanningTileCells - 1) / kPlanningTileCells; }

// The 2D maps' lattice over the area, every cell unknown.
void init_maps(const AdaptiveOptions& options, PlanningMaps& m) {
  const metrics::Area area{{options.area.x_min, options.area.y_min}, {options.area.x_max, options.area.y_max}};
  m = PlanningMaps{};
  m.lattice = metrics::lattice_over(area, options.cell);
  const metrics::Lattice& g = m.lattice;
  const std::size_t n = g.size();
  m.inside.assign(n, 0);
  for (std::size_t j = 0; j < g.ny; ++j)
    for (std::size_t i = 0; i < g.nx; ++i)
      m.inside[j * g.nx + i] = g.x_of(i) <= options.area.x_max && g.y_of(j) <= options.area.y_max;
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
  ro.area = metrics::Area{min, max};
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

void check_area(const map::OccupancyMap& map, const AdaptiveOptions& options) {
  const Area& a = options.area;
  if (map.empty() || overlaps_bounds(map, {a.x_min, a.y_min}, {a.x_max, a.y_max})) return;
  Eigen::Vector3d bmin, bmax;
  map.bounds(bmin, bmax);
  throw Error("area " + io::format_double(a.x_min) + "," + io::format_double(a.y_min) + "," +
              io::format_double(a.x_max) + "," + io::format_double(a.y_max) + " lies outside the map, whose XY bounds are " +
              io::format_double(bmin.x()) + "," + io::format_double(bmin.y()) + "," + io::format_double(bmax.x()) + "," +
              io::format_double(bmax.y()));
}

}  // namespace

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

// -------------------------------------------------------------- frontiers

std::vector<FrontierCluster> find_frontiers(const metrics::Lattice& g, const std::vector<unsigned char>& inside,
                                            const std::vector<ColumnState>& state, std::size_t min_cluster_cells,
                                            std::size_t segment_cells) {
  const std::size_t nx = g.nx, ny = g.ny, n = g.size();
  if (inside.size() != n || state.size() != n) throw Error("frontiers: layers do not match the lattice");
  auto at = [&](long long i, long long j) -> long long {
    if (i < 0 || j < 0 || i >= static_cast<long long>(nx) || j >= static_cast<long long>(ny)) return -1;
    const std::size_t k = static_cast<std::size_t>(j) * nx + static_cast<std::size_t>(i);
    return inside[k] ? static_cast<long long>(k) : -1;
  };
  std::vector<unsigned char> frontier(n, 0);
  for (std::size_t j = 0; j < ny; ++j)
    for (std::size_t i = 0; i < nx; ++i) {
      const std::size_t k = j * nx + i;
      if (!inside[k] || state[k] != ColumnState::observed) continue;
      for (int d = 0; d < 4; ++d) {
        const long long q = at(static_cast<long long>(i) + kDi[d], static_cast<long long>(j) + kDj[d]);
        if (q >= 0 && state[static_cast<std::size_t>(q)] != ColumnState::observed) {
          frontier[k] = 1;
          break;
        }
      }
    }

  std::vector<FrontierCluster> clusters;
  std::vector<unsigned char> seen(n, 0);
  std::vector<std::size_t> queue;
  for (std::size_t k0 = 0; k0 < n; ++k0) {
    if (!frontier[k0] || seen[k0]) continue;
    FrontierCluster c;
    queue.assign(1, k0);
    seen[k0] = 1;
    for (std::size_t h = 0; h < queue.size(); ++h) {
      const std::size_t k = queue[h];
      c.cells.push_back(k);
      const long long i = static_cast<long long>(k % nx), j = static_cast<long long>(k / nx);
      for (int d = 0; d < 8; ++d) {
        const long long q = at(i + kDi[d], j + kDj[d]);
        if (q >= 0 && frontier[static_cast<std::size_t>(q)] && !seen[static_cast<std::size_t>(q)]) {
          seen[static_cast<std::size_t>(q)] = 1;
          queue.push_back(static_cast<std::size_t>(q));
        }
      }
    }
    if (c.cells.size() < min_cluster_cells) continue;
    std::sort(c.cells.begin(), c.cells.end());
    // Segments: the cluster's cells in each square of segment_cells, in
    // order of the square (row-major); pieces under the minimum are dropped
    // (their cells stay frontier, for the next step), unless that leaves none.
    std::vector<std::vector<std::size_t>> pieces;
    if (segment_cells > 0) {
      std::map<std::pair<std::size_t, std::size_t>, std::vector<std::size_t>> bins;
      for (std::size_t k : c.cells) bins[{(k / nx) / segment_cells, (k % nx) / segment_cells}].push_back(k);
      for (auto& [bin, cells] : bins)
        if (cells.size() >= min_cluster_cells) pieces.push_back(std::move(cells));
    }
    if (pieces.empty()) pieces.push_back(c.cells);
    for (auto& cells : pieces) {
      FrontierCluster piece;
      piece.cells = std::move(cells);
      double si = 0.0, sj = 0.0;
      for (std::size_t k : piece.cells) {
        si += static_cast<double>(k % nx);
        sj += static_cast<double>(k / nx);
      }
      const double ci = si / static_cast<double>(piece.cells.size()), cj = sj / static_cast<double>(piece.cells.size());
      double best = kInf;
      for (std::size_t k : piece.cells) {  // ascending, so ties keep the lowest index
        const double di = static_cast<double>(k % nx) - ci, dj = static_cast<double>(k / nx) - cj;
        if (di * di + dj * dj < best - 1e-12) {
          best = di * di + dj * dj;
          piece.goal_cell = k;
        }
      }
      piece.goal = Eigen::Vector2d(g.x_of(piece.goal_cell % nx), g.y_of(piece.goal_cell / nx));
      piece.id = clusters.size();
      clusters.push_back(std::move(piece));
    }
  }
  return clusters;
}

// ------------------------------------------------------------------- memo

GainMemo::Key GainMemo::key(double x, double y, double z) {
  return {std::llround(x * 1000.0), std::llround(y * 1000.0), std::llround(z * 1000.0)};
}

std::size_t GainMemo::KeyHash::operator()(const Key& k) const {
  std::size_t h = std::hash<long long>()(k.x);
  h ^= std::hash<long long>()(k.y) + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
  h ^= std::hash<long long>()(k.z) + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
  return h;
}

std::optional<double> GainMemo::find(double x, double y, double z) const {
  const auto it = gains_.find(key(x, y, z));
  if (it == gains_.end()) return std::nullopt;
  return it->second;
}

void GainMemo::store(double x, double y, double z, double fraction) { gains_[key(x, y, z)] = fraction; }

void GainMemo::invalidate(const Eigen::Vector2d& min, const Eigen::Vector2d& max, double max_range) {
  const double reach = 1000.0 * max_range;
  for (auto it = gains_.begin(); it != gains_.end();) {
    const double x = static_cast<double>(it->first.x), y = static_cast<double>(it->first.y);
    const bool near = x >= 1000.0 * min.x() - reach && x <= 1000.0 * max.x() + reach &&
                      y >= 1000.0 * min.y() - reach && y <= 1000.0 * max.y() + reach;
    it = near ? gains_.erase(it) : std::next(it);
  }
}

// --------------------------------------------------------------------- A*

GridPath astar(const metrics::Lattice& g, const std::vector<unsigned char>& inside, std::size_t start,
               std::size_t goal, double alpha, double beta, const std::function<double(std::size_t)>& gain_fraction) {
  const std::size_t nx = g.nx, ny = g.ny, n = g.size();
  GridPath result;
  if (start >= n || goal >= n || !inside[start] || !inside[goal]) return result;
  const long long gi = static_cast<long long>(goal % nx), gj = static_cast<long long>(goal / nx);
  auto h = [&](std::size_t k) {
    return alpha * g.cell * octile(static_cast<long long>(k % nx) - gi, static_cast<long long>(k / nx) - gj);
  };
  // Cost factor of entering a cell: alpha + beta (1 - g); before its gain is
  // known the lower bound alpha (as if its view had the full gain).
  std::vector<double> factor(n, alpha), best(n, kInf), fraction(n, kNaN);
  std::vector<unsigned char> evaluated(n, beta == 0.0 ? 1 : 0), closed(n, 0);
  std::vector<std::size_t> parent(n, n);
  // (f, -g, cell): smallest f first, then the deeper node, then the lowest cell.
  using Entry = std::tuple<double, double, std::size_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  best[start] = 0.0;
  evaluated[start] = 1;
  open.emplace(h(start), -0.0, start);
  auto neighbour = [&](std::size_t k, int d) -> long long {
    const long long i = static_cast<long long>(k % nx) + kDi[d], j = static_cast<long long>(k / nx) + kDj[d];
    if (i < 0 || j < 0 || i >= static_cast<long long>(nx) || j >= static_cast<long long>(ny)) return -1;
    const std::size_t q = static_cast<std::size_t>(j) * nx + static_cast<std::size_t>(i);
    return inside[q] ? static_cast<long long>(q) : -1;
  };
  auto step_length = [&](int d) { return d < 4 ? g.cell : g.cell * kSqrt2; };

  while (!open.empty()) {
    const auto [f, neg_g, u] = open.top();
    open.pop();
    if (closed[u] || -neg_g != best[u]) continue;  // stale entry
    if (!evaluated[u]) {
      // Lazy evaluation: the true cost of entering u replaces the lower bound,
      // from the closed neighbours (every one that relaxed u is closed).
      const double gf = std::clamp(gain_fraction(u), 0.0, 1.0);
      ++result.gain_evaluations;
      fraction[u] = gf;
      factor[u] = alpha + beta * (1.0 - gf);
      evaluated[u] = 1;
      best[u] = kInf;
      for (int d = 0; d < 8; ++d) {
        const long long p = neighbour(u, d);
        if (p < 0 || !closed[static_cast<std::size_t>(p)]) continue;
        const double cand = best[static_cast<std::size_t>(p)] + step_length(d) * factor[u];
        if (cand < best[u]) {
          best[u] = cand;
          parent[u] = static_cast<std::size_t>(p);
        }
      }
      open.emplace(best[u] + h(u), -best[u], u);
      continue;
    }
    closed[u] = 1;
    ++result.expanded;
    if (u == goal) break;
    for (int d = 0; d < 8; ++d) {
      const long long q = neighbour(u, d);
      if (q < 0) continue;
      const auto v = static_cast<std::size_t>(q);
      if (closed[v]) continue;
      const double cand = best[u] + step_length(d) * factor[v];
      if (cand < best[v]) {
        best[v] = cand;
        parent[v] = u;
        open.emplace(cand + h(v), -cand, v);
      }
    }
  }
  if (!closed[goal]) return result;
  for (std::size_t k = goal; k != start; k = parent[k]) result.cells.push_back(k);
  result.cells.push_back(start);
  std::reverse(result.cells.begin(), result.cells.end());
  for (std::size_t k : result.cells) result.gain_fractions.push_back(k == start ? kNaN : fraction[k]);
  for (std::size_t s = 1; s < result.cells.size(); ++s) {
    const std::size_t a = result.cells[s - 1], b = result.cells[s];
    const bool diagonal = (a % nx != b % nx) && (a / nx != b / nx);
    const double len = diagonal ? g.cell * kSqrt2 : g.cell;
    result.length_m += len;
    if (beta != 0.0) result.gain_term += len * fraction[b];
  }
  result.cost = best[goal];
  if (beta == 0.0) result.gain_term = kNaN;
  return result;
}

// ----------------------------------------------------------------- replan

namespace {

// The corners (the first one the vehicle's position) joined by Dubins paths
// from the vehicle's heading, cut at the update period and sampled.
template <class WaypointAt>
Path fly(const std::vector<Eigen::Vector2d>& corners, const VehiclePose& pose, const AdaptiveOptions& options,
         ReplanStep& step, const WaypointAt& waypoint_at) {
  Path path;
  for (std::size_t k = 1; k < corners.size(); ++k) step.polyline_length_m += (corners[k] - corners[k - 1]).norm();
  std::vector<DubinsPath> pieces;
  for (std::size_t k = 1; k < corners.size(); ++k) {
    if ((corners[k] - corners[k - 1]).norm() <= 1e-9) continue;
    pieces.push_back(straight_piece(corners[k - 1], corners[k]));
  }
  if (pieces.empty()) {
    path.push_back(waypoint_at(pose.x, pose.y, pose.yaw, 0.0));
    return path;
  }
  if (options.turn_radius > 0.0) {
    // Turn towards each corner at the full rate, then straight to it, from
    // the heading the last piece left: no heading is imposed at a corner, so
    // no piece loops to meet one. A corner inside the turning circle on its
    // side cannot be reached so; it is passed by (but the last one, reached
    // turning the other way).
    std::vector<DubinsPath> smooth;
    Pose2 at{pose.x, pose.y, pose.yaw};
    for (std::size_t k = 0; k < pieces.size(); ++k) {
      const Pose2 end = pieces[k].at(pieces[k].length());
      const Eigen::Vector2d to(end.x, end.y);
      const bool last = k + 1 == pieces.size();
      std::optional<DubinsPath> piece = turn_then_straight(at, to, options.turn_radius, false);
      if (!piece && !last) continue;
      if (!piece) {
        // The last corner lies inside the turning circle: turning the other
        // way first is a loop of nearly a full circle; flying straight on
        // until the corner leaves the circle, then turning, is not.
        piece = turn_then_straight(at, to, options.turn_radius, true);
        if (const auto ahead = straight_then_turn(at, to, options.turn_radius);
            ahead && (!piece || piece->turned_rad() > 1.5 * M_PI) &&
            piece_inside(ahead->first, options.area, options.step) &&
            piece_inside(ahead->second, options.area, options.step)) {
          smooth.push_back(ahead->first);
          piece = ahead->second;
        }
      }
      if (!piece || !piece_inside(*piece, options.area, options.step)) {
        ++step.sharp_turns;  // flown straight: a turn tighter than the radius at its start
        piece = straight_piece(Eigen::Vector2d(at.x, at.y), to);
      }
      if (piece->length() <= 1e-9) continue;
      smooth.push_back(*piece);
      at = piece->at(piece->length());
    }
    if (!smooth.empty()) pieces = std::move(smooth);
  }
  for (const auto& p : pieces) step.smoothed_length_m += p.length();

  // Sample until the update period, each piece's ends included.
  const double cut = std::min(options.update_period_m, step.smoothed_length_m);
  double s0 = 0.0;
  path.push_back(waypoint_at(pose.x, pose.y, pieces.front().start.yaw, 0.0));
  for (const DubinsPath& piece : pieces) {
    if (s0 >= cut - 1e-12) break;
    const double length = std::min(piece.length(), cut - s0);
    if (length > 1e-12) {
      double count = std::ceil(length / options.step);
      for (int k = 0; k < 3; ++k)
        if (piece.word[k] != 'S' && piece.lengths[k] > 0.0)
          count = std::max(count, std::ceil(length / piece.radius / kMaxArcStepRad));
      const auto m = static_cast<std::size_t>(std::max(1.0, count));
      for (std::size_t i = 1; i <= m; ++i) {
        const double along = length * static_cast<double>(i) / static_cast<double>(m);
        const Pose2 p = piece.at(along);
        path.push_back(waypoint_at(p.x, p.y, p.yaw, s0 + along));
      }
    }
    s0 += piece.length();
  }
  return path;
}


// The options the 2D maps depend on, and the map's lattice, as text.
std::string maps_key(const map::OccupancyMap& map, const AdaptiveOptions& o) {
  char buffer[512];
  const Eigen::Vector3d origin = map.frame().origin;
  std::snprintf(buffer, sizeof buffer, "%a %a %a %a %a %a %a %a %a %a %a %a %a %d", o.area.x_min, o.area.y_min,
                o.area.x_max, o.area.y_max, o.cell, o.rugosity_window_m, o.observed.observed_p, o.observed.free_p,
                o.observed.clearance_m, map.resolution(), origin.x(), origin.y(), origin.z(),
                static_cast<int>(o.rugosity_top));
  return buffer;
}

// The options the footprint gain depends on beyond the 2D maps'.
std::string gain_key(const AdaptiveOptions& o) {
  char buffer[256];
  const sensors::CameraModel& c = o.gain.camera;
  std::snprintf(buffer, sizeof buffer, "%a %a %d %d %a %a %a %a %d", o.altitude, o.surface_radius, c.width, c.height,
                c.fx, c.fy, c.cx, c.cy, o.gain.stride);
  return buffer;
}

// Brings the cache's 2D maps up to date with the map: the tiles that a brick
// changed since the last call can reach are read again.
const PlanningMaps& cached_maps(const map::OccupancyMap& map, const AdaptiveOptions& options, PlanningMaps& m,
                                std::vector<unsigned char>& valid, const map::OccupancyMap*& seen,
                                std::uint64_t& version, std::string& key, ReplanCache::Stats& stats) {
  check_area(map, options);
  const std::string now = maps_key(map, options);
  if (seen != &map || key != now || m.lattice.size() == 0) {
    init_maps(options, m);
    valid.assign(tiles_along(m.lattice.nx) * tiles_along(m.lattice.ny), 0);
    seen = &map;
    key = now;
  } else if (map.version() != version) {
    const metrics::Lattice& g = m.lattice;
    const std::size_t tnx = tiles_along(g.nx), tny = tiles_along(g.ny);
    const double tile = static_cast<double>(kPlanningTileCells) * g.cell;
    // rugosity_grid reads the columns within half a window and a voxel of a
    // tile; one more voxel of slack for the voxel lattice's snapping.
    const double reach = 0.5 * options.rugosity_window_m + 2.0 * map.resolution();
    for (const map::Brick& b : map.changed_since(version)) {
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
  version = map.version();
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

// The footprint gain fraction of every planning cell's downward view.
std::vector<double> footprint_fractions(const map::OccupancyMap& map, const AdaptiveOptions& options,
                                        const PlanningMaps& maps) {
  std::vector<double> fraction(maps.lattice.size(), 1.0);  // no surface known: every ray meets nothing
  if (map.empty() || !maps.any_surface) return fraction;
  metrics::InfoGainOptions go = options.gain;
  go.altitude = options.altitude;
  go.surface_radius = options.surface_radius;
  go.yaw = 0.0;
  go.threads = 1;
  const metrics::FootprintGain f = metrics::footprint_gains(map, maps.lattice, go);
  for (std::size_t k = 0; k < fraction.size(); ++k) {
    const metrics::ViewGain& v = f.gains[k];
    if (v.rays > 0) fraction[k] = v.gain_nats / (static_cast<double>(v.rays) * kLn2);
  }
  return fraction;
}

ReplanStep replan_step(const map::OccupancyMap& map, const VehiclePose& pose, Method method,
                       const AdaptiveOptions& options, GainMemo* memo,
                       const std::function<const PlanningMaps&()>& get_maps,
                       const std::function<const std::vector<double>&(const PlanningMaps&)>& get_footprint) {
  options.validate();
  if (!finite(pose.x) || !finite(pose.y) || !finite(pose.yaw)) throw UsageError("start pose must be finite");
  if (!in_area(options.area, pose.x, pose.y))
    throw UsageError("start " + human_number(pose.x) + "," + human_number(pose.y) +
                     " lies outside the area " + human_number(options.area.x_min) + "," +
                     human_number(options.area.y_min) + "," + human_number(options.area.x_max) + "," +
                     human_number(options.area.y_max));
  ReplanStep step;
  step.variant = describe(method, options);
  auto t0 = Clock::now();
  const PlanningMaps& maps = get_maps();
  step.timings.maps_s = seconds_since(t0);
  const metrics::Lattice& g = maps.lattice;
  step.lattice = g;
  const std::size_t nx = g.nx, n = g.size();

  const std::vector<double> surface = local_top_surface(maps, options.surface_radius);

  t0 = Clock::now();
  const std::size_t start = cell_of(g, maps.inside, pose.x, pose.y);
  const auto waypoint_at = [&](double x, double y, double yaw, double s) {
    Waypoint w;
    w.position = Eigen::Vector3d(x, y, surface[cell_of(g, maps.inside, x, y)] + options.altitude);
    w.yaw = std::remainder(yaw, 2.0 * M_PI);
    w.s = s;
    return w;
  };
  bool any_observed = false;
  for (std::size_t k = 0; k < n && !any_observed; ++k)
    any_observed = maps.inside[k] && maps.state[k] == ColumnState::observed;
  if (!any_observed) {
    // Seed: nothing is camera-observed yet, so the vehicle's own cell is the frontier.
    FrontierCluster seed;
    seed.cells = {start};
    seed.goal_cell = start;
    seed.goal = Eigen::Vector2d(g.x_of(start % nx), g.y_of(start / nx));
    seed.rugosity = maps.rugosity[start];
    step.clusters.push_back(seed);
    step.chosen = 0;
    step.seeded = true;
    step.grid_path.cells = {start};
    step.timings.frontiers_s = seconds_since(t0);
    // Explore straight ahead from the start, as far as the period and the area allow.
    const Eigen::Vector2d p(pose.x, pose.y), d(std::cos(pose.yaw), std::sin(pose.yaw));
    const double ahead = std::min(options.update_period_m, 0.999999 * reach_in_area(options.area, p, d));
    step.path = fly({p, p + ahead * d}, pose, options, step, waypoint_at);
    return step;
  }
  const auto segment_cells =
      options.segment_m > 0.0 ? static_cast<std::size_t>(std::max(1.0, std::round(options.segment_m / g.cell))) : 0;
  step.clusters = find_frontiers(g, maps.inside, maps.state, options.min_cluster_cells, segment_cells);

  // Ranking inputs: rugosity beyond the frontier or at it, grid distance from the vehicle.
  const long long si = static_cast<long long>(start % nx), sj = static_cast<long long>(start / nx);
  std::vector<std::size_t> counted(n, 0);
  for (FrontierCluster& c : step.clusters) {
    double beyond = 0.0, own = 0.0;
    std::size_t n_beyond = 0, n_own = 0;
    for (std::size_t k : c.cells) {
      if (finite(maps.rugosity[k])) {
        own += maps.rugosity[k];
        ++n_own;
      }
      const long long i = static_cast<long long>(k % nx), j = static_cast<long long>(k / nx);
      for (int d = 0; d < 4; ++d) {
        const long long a = i + kDi[d], b = j + kDj[d];
        if (a < 0 || b < 0 || a >= static_cast<long long>(nx) || b >= static_cast<long long>(g.ny)) continue;
        const std::size_t q = static_cast<std::size_t>(b) * nx + static_cast<std::size_t>(a);
        if (!maps.inside[q] || maps.state[q] == ColumnState::observed || counted[q] == c.id + 1) continue;
        counted[q] = c.id + 1;
        if (finite(maps.rugosity[q])) {
          beyond += maps.rugosity[q];
          ++n_beyond;
        }
      }
    }
    const double mean_beyond = n_beyond > 0 ? beyond / static_cast<double>(n_beyond) : kNaN;
    const double mean_own = n_own > 0 ? own / static_cast<double>(n_own) : kNaN;
    if (options.rank_rugosity == RankRugosity::frontier)
      c.rugosity = n_own > 0 ? mean_own : mean_beyond;
    else
      c.rugosity = n_beyond > 0 ? mean_beyond : mean_own;
    c.path_length_m = g.cell * octile(static_cast<long long>(c.goal_cell % nx) - si,
                                      static_cast<long long>(c.goal_cell / nx) - sj);
    // The turn: what the shortest Dubins path from the vehicle's pose to the
    // goal (arriving along the line to it) adds to the straight line, so that
    // a goal behind the vehicle costs its U-turn.
    if (options.turn_radius > 0.0) {
      const Eigen::Vector2d d = c.goal - Eigen::Vector2d(pose.x, pose.y);
      if (d.norm() > 1e-9) {
        const double turn =
            shortest_dubins({pose.x, pose.y, pose.yaw}, {c.goal.x(), c.goal.y(), std::atan2(d.y(), d.x())},
                            options.turn_radius)
                .length() -
            d.norm();
        c.path_length_m += std::max(0.0, turn);
      }
    }
  }
  // 1e-6 steps, so that values equal but for rounding tie.
  auto key = [](double v) { return finite(v) ? std::llround(v * 1e6) : std::numeric_limits<long long>::min(); };
  // proposed: the rugosity in excess of flat ground per metre to go, the
  // distance counted from rank_distance_m ahead (0: rugosity alone).
  auto score = [&](const FrontierCluster& c) {
    if (options.rank_distance_m <= 0.0) return c.rugosity;
    return (c.rugosity - 1.0) / (c.path_length_m + options.rank_distance_m) * options.rank_distance_m;
  };
  std::sort(step.clusters.begin(), step.clusters.end(), [&](const FrontierCluster& a, const FrontierCluster& b) {
    if (method == Method::proposed) {
      const long long ra = key(score(a)), rb = key(score(b));
      if (ra != rb) return ra > rb;
    }
    if (a.path_length_m != b.path_length_m) return a.path_length_m < b.path_length_m;
    return a.goal_cell < b.goal_cell;
  });
  for (std::size_t r = 0; r < step.clusters.size(); ++r) step.clusters[r].rank = r;
  step.timings.frontiers_s = seconds_since(t0);
  if (step.clusters.empty()) {
    step.done = true;
    step.reason = "no frontier left in the area";
    return step;
  }
  step.chosen = 0;

  // A* with lazily evaluated gain.
  const FrontierCluster& target = step.clusters[*step.chosen];
  const std::vector<Eigen::Vector3d> rays = metrics::view_rays(options.gain.camera, options.gain.stride);
  step.gain_max_nats = static_cast<double>(rays.size()) * kLn2;
  const double beta = method == Method::fb ? 0.0 : options.beta;
  // Views every gain_cell metres: a planning cell takes the gain of the view
  // at the centre of the gain cell that holds its centre.
  GainMemo local;
  GainMemo& gains = memo ? *memo : local;
  double gain_seconds = 0.0;
  const bool exact = options.gain.method == metrics::GainMethod::exact;
  const std::vector<double>* footprint = nullptr;
  if (!exact && beta != 0.0) {
    const auto tg = Clock::now();
    footprint = &get_footprint(maps);
    step.timings.gain_s = seconds_since(tg);
  }
  auto gain_fraction = [&](std::size_t k) {
    if (footprint) return (*footprint)[k];
    const auto tg = Clock::now();
    const double gc = options.gain_cell;
    const double vx = options.area.x_min + (std::floor((g.x_of(k % nx) - options.area.x_min) / gc) + 0.5) * gc;
    const double vy = options.area.y_min + (std::floor((g.y_of(k / nx) - options.area.y_min) / gc) + 0.5) * gc;
    const Eigen::Vector3d position(vx, vy, surface[cell_of(g, maps.inside, vx, vy)] + options.altitude);
    double fraction = 1.0;  // an empty map: every ray meets nothing
    if (const auto cached = gains.find(position.x(), position.y(), position.z())) {
      fraction = *cached;
    } else if (!map.empty()) {
      if (!map.addressable(position)) throw Error("gain view at " + human_number(position.x()) + "," +
                                                  human_number(position.y()) +
                                                  " lies outside the map's addressable cube");
      const metrics::ViewGain v =
          metrics::view_gain(map, downward_camera_pose(position, 0.0), rays, options.gain.max_range);
      fraction = v.gain_nats / step.gain_max_nats;
      gains.store(position.x(), position.y(), position.z(), fraction);
      ++step.views_cast;
    }
    gain_seconds += seconds_since(tg);
    return fraction;
  };
  t0 = Clock::now();
  step.grid_path = astar(g, maps.inside, start, target.goal_cell, options.alpha, beta, gain_fraction);
  step.timings.gain_s += gain_seconds;
  step.timings.astar_s = seconds_since(t0) - gain_seconds;
  const GridPath& gp = step.grid_path;
  if (gp.cells.empty()) throw Error("no path inside the area to the chosen frontier (internal error)");
  if (beta != 0.0) {
    double fractions = 0.0;
    for (std::size_t s = 1; s < gp.cells.size(); ++s) fractions += gp.gain_fractions[s];
    step.gain_sum_nats = fractions * step.gain_max_nats;
    step.paper_cost = (options.alpha + beta) * gp.length_m - beta * g.cell * fractions;
  } else {
    step.gain_sum_nats = kNaN;
    step.paper_cost = options.alpha * gp.length_m;
  }

  // Polyline from the vehicle's exact position through the cell centres.
  std::vector<Eigen::Vector2d> pts{{pose.x, pose.y}};
  for (std::size_t s = 1; s < gp.cells.size(); ++s)
    pts.emplace_back(g.x_of(gp.cells[s] % nx), g.y_of(gp.cells[s] / nx));
  std::vector<unsigned char> keep(pts.size(), 0);
  keep.front() = keep.back() = 1;
  simplify(pts, 0, pts.size() - 1, 0.5 * g.cell, keep);
  std::vector<Eigen::Vector2d> corners;
  for (std::size_t k = 0; k < pts.size(); ++k)
    if (keep[k]) corners.push_back(pts[k]);
  double to_goal = 0.0;
  for (std::size_t k = 1; k < corners.size(); ++k) to_goal += (corners[k] - corners[k - 1]).norm();

  // Across the frontier: on from the goal along the frontier's outward normal
  // near the goal (the mean direction from the cluster's cells within
  // kNormalRadius cells of the goal to their unobserved 4-neighbours), for
  // what is left of the update period, so the camera sees what lies beyond.
  Eigen::Vector2d normal = Eigen::Vector2d::Zero();
  const long long gi = static_cast<long long>(target.goal_cell % nx), gj = static_cast<long long>(target.goal_cell / nx);
  for (std::size_t k : target.cells) {
    const long long i = static_cast<long long>(k % nx), j = static_cast<long long>(k / nx);
    if (std::max(std::llabs(i - gi), std::llabs(j - gj)) > kNormalRadius) continue;
    for (int d = 0; d < 4; ++d) {
      const long long a = i + kDi[d], b = j + kDj[d];
      if (a < 0 || b < 0 || a >= static_cast<long long>(nx) || b >= static_cast<long long>(g.ny)) continue;
      const std::size_t q = static_cast<std::size_t>(b) * nx + static_cast<std::size_t>(a);
      if (maps.inside[q] && maps.state[q] != ColumnState::observed) normal += Eigen::Vector2d(kDi[d], kDj[d]);
    }
  }
  if (normal.norm() < 1e-9) normal = corners.back() - corners.front();
  if (normal.norm() < 1e-9) normal = Eigen::Vector2d(std::cos(pose.yaw), std::sin(pose.yaw));
  normal.normalize();
  // On along the frontier, one lane over, or straight across it: whichever
  // turns least from the heading the vehicle arrives with (the last leg's,
  // or the vehicle's own when it is at the goal). Along the frontier the
  // lane's centre lies lane_spacing - half a footprint beyond the frontier's
  // edge (half a cell beyond the goal's centre), so the footprint overlaps the
  // ground seen by `overlap` of its width, as the lawnmower's lanes do.
  Eigen::Vector2d arrive(std::cos(pose.yaw), std::sin(pose.yaw));
  if (corners.size() >= 2 && (corners.back() - corners[corners.size() - 2]).norm() > 0.5 * g.cell)
    arrive = (corners.back() - corners[corners.size() - 2]).normalized();
  Eigen::Vector2d direction = normal;
  Eigen::Vector2d entry = corners.back();
  if (options.lanes) {
    const Eigen::Vector2d tangent(-normal.y(), normal.x());
    const Eigen::Vector2d along = tangent.dot(arrive) >= 0.0 ? tangent : Eigen::Vector2d(-tangent);
    if (along.dot(arrive) > normal.dot(arrive) + 1e-9) {
      const sensors::CameraModel& cam = options.gain.camera;
      const double half = options.altitude * 0.5 * static_cast<double>(cam.width) / cam.fx;
      const double offset = std::max(0.0, 0.5 * g.cell + 2.0 * half * (1.0 - options.overlap) - half);
      const Eigen::Vector2d p = corners.back() + offset * normal;
      if (in_area(options.area, p.x(), p.y())) {
        direction = along;
        entry = p;
      }
    }
  }
  step.beyond_direction = direction;
  const double beyond = std::min(std::max(0.0, options.update_period_m - to_goal - (entry - corners.back()).norm()),
                                 0.999999 * reach_in_area(options.area, entry, direction));
  // Corners closer than 2 R to their neighbours would make Dubins loops:
  // keep the vehicle, the goal and the end, and the corners between the
  // vehicle and the goal that lie 2 R from the last kept one and from the goal.
  if (options.turn_radius > 0.0 && corners.size() > 2) {
    const Eigen::Vector2d goal = corners.back();
    std::vector<Eigen::Vector2d> kept{corners.front()};
    for (std::size_t k = 1; k + 1 < corners.size(); ++k)
      if ((corners[k] - kept.back()).norm() >= 2.0 * options.turn_radius &&
          (corners[k] - goal).norm() >= 2.0 * options.turn_radius)
        kept.push_back(corners[k]);
    kept.push_back(goal);
    corners = std::move(kept);
  }
  if ((entry - corners.back()).norm() > 1e-9) corners.push_back(entry);
  if (beyond > 1e-9) corners.push_back(corners.back() + beyond * direction);
  step.path = fly(corners, pose, options, step, waypoint_at);
  return step;
}

}  // namespace

ReplanStep replan(const map::OccupancyMap& map, const VehiclePose& pose, Method method,
                  const AdaptiveOptions& options, GainMemo* memo) {
  PlanningMaps maps;
  std::vector<double> footprint;
  return replan_step(
      map, pose, method, options, memo,
      [&]() -> const PlanningMaps& { return maps = planning_maps(map, options); },
      [&](const PlanningMaps& m) -> const std::vector<double>& { return footprint = footprint_fractions(map, options, m); });
}

ReplanStep replan(const map::OccupancyMap& map, const VehiclePose& pose, Method method,
                  const AdaptiveOptions& options, ReplanCache& cache) {
  return replan_step(
      map, pose, method, options, &cache.memo_,
      [&]() -> const PlanningMaps& {
        return cached_maps(map, options, cache.maps_, cache.tile_valid_, cache.map_, cache.version_, cache.key_,
                           cache.stats_);
      },
      [&](const PlanningMaps& m) -> const std::vector<double>& {
        const std::string key = cache.key_ + " " + gain_key(options);
        if (!cache.gain_valid_ || cache.gain_version_ != map.version() || cache.gain_key_ != key) {
          cache.gain_key_ = key;
          cache.gain_fraction_ = footprint_fractions(map, options, m);
          cache.gain_version_ = map.version();
          cache.gain_valid_ = true;
          ++cache.stats_.gain_maps;
        }
        return cache.gain_fraction_;
      });
}

void ReplanCache::clear() { *this = ReplanCache{}; }

const PlanningMaps& ReplanCache::maps(const map::OccupancyMap& map, const AdaptiveOptions& options) {
  return cached_maps(map, options, maps_, tile_valid_, map_, version_, key_, stats_);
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

// ---------------------------------------------------------------- explain

std::string describe(Method method, const AdaptiveOptions& o) {
  auto num = [](double v) { return human_number(v); };
  std::string text = std::string(method_name(method));
  if (method == Method::proposed)
    text += " rank=" + std::string(o.rank_rugosity == RankRugosity::frontier ? "frontier" : "beyond") +
            " rank_distance_m=" + num(o.rank_distance_m) + " alpha=" + num(o.alpha) + " beta=" + num(o.beta) +
            " gain=" + (o.gain.method == metrics::GainMethod::exact ? "exact" : "footprint") +
            " stride=" + std::to_string(o.gain.stride);
  text += " cell_m=" + num(o.cell) + " rugosity_window_m=" + num(o.rugosity_window_m) +
          " top=" + (o.rugosity_top == metrics::TopSurface::subvoxel ? "subvoxel" : "voxel") +
          " segment_m=" + num(o.segment_m) + " min_cluster=" + std::to_string(o.min_cluster_cells) +
          " lanes=" + (o.lanes ? "on" : "off") + " update_period_m=" + num(o.update_period_m) +
          " turn_radius_m=" + num(o.turn_radius) + " altitude_m=" + num(o.altitude);
  return text;
}

void write_explain(std::ostream& out, const ReplanStep& step, const VehiclePose& pose) {
  io::CsvWriter csv(out, {"x_m", "y_m", "kind", "cluster", "rank", "rugosity", "path_length_m", "cells",
                          "astar_length_m", "gain_term_m", "gain_sum_nats", "cost", "paper_cost", "variant"});
  auto blanks = [&](int count) {
    for (int i = 0; i < count; ++i) csv << kNaN;
  };
  csv << pose.x << pose.y << "vehicle";
  blanks(10);
  csv << step.variant;
  csv.end_row();
  const metrics::Lattice& g = step.lattice;
  for (const FrontierCluster& c : step.clusters)
    for (std::size_t k : c.cells) {
      csv << g.x_of(k % g.nx) << g.y_of(k / g.nx) << "frontier" << c.id << c.rank << c.rugosity << c.path_length_m
          << c.cells.size();
      blanks(6);
      csv.end_row();
    }
  for (std::size_t r = 0; r < step.clusters.size(); ++r) {
    const FrontierCluster& c = step.clusters[r];
    const bool chosen = step.chosen && *step.chosen == r;
    csv << c.goal.x() << c.goal.y() << (chosen ? "chosen_goal" : "goal") << c.id << c.rank << c.rugosity
        << c.path_length_m << c.cells.size();
    if (chosen && !step.seeded) {
      csv << step.grid_path.length_m << step.grid_path.gain_term << step.gain_sum_nats << step.grid_path.cost
          << step.paper_cost;
    } else {
      blanks(5);
    }
    csv << "";
    csv.end_row();
  }
}

}  // namespace auvsurvey::planning
