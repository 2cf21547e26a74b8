#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

#include "adaptive_detail.hpp"
#include "auvsurvey/core/error.hpp"
#include "auvsurvey/planning/dubins.hpp"

namespace auvsurvey::planning {

using namespace detail;
using metrics::ColumnState;

namespace {
constexpr long long kNormalRadius = 4;  // cells around the goal that set the direction beyond it
}  // namespace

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

namespace detail {

double rank_frontiers(std::vector<FrontierCluster>& clusters, const PlanningMaps& maps, std::size_t start,
                    const VehiclePose& pose, Method method, const AdaptiveOptions& options) {
  const metrics::Lattice& g = maps.lattice;
  const std::size_t nx = g.nx, n = g.size();
  // Ranking inputs: rugosity beyond the frontier or at it, grid distance from the vehicle.
  const long long si = static_cast<long long>(start % nx), sj = static_cast<long long>(start / nx);
  std::vector<std::size_t> counted(n, 0);
  for (FrontierCluster& c : clusters) {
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
        if (!maps.target[q] || maps.state[q] == ColumnState::observed || counted[q] == c.id + 1) continue;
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
  auto nearer = [](const FrontierCluster& a, const FrontierCluster& b) {
    if (a.path_length_m != b.path_length_m) return a.path_length_m < b.path_length_m;
    return a.goal_cell < b.goal_cell;
  };
  double tolerance = 0.0;
  if (method == Method::proposed)
    tolerance = options.rank_tolerance ? *options.rank_tolerance : auto_rank_tolerance(maps.rugosity, maps.target);
  const long long band = key(1.0 + tolerance) - key(1.0);
  std::sort(clusters.begin(), clusters.end(), [&](const FrontierCluster& a, const FrontierCluster& b) {
    if (method == Method::proposed) {
      const long long ra = key(score(a)), rb = key(score(b));
      if (ra != rb) return ra > rb;
    }
    return nearer(a, b);
  });
  if (method == Method::proposed && band > 0) {
    // Sorted by score, so the best left is the first left: take the nearest
    // of those within the band below it, and go on with the rest.
    std::vector<FrontierCluster> ranked;
    ranked.reserve(clusters.size());
    std::vector<unsigned char> taken(clusters.size(), 0);
    std::size_t first = 0;
    while (first < clusters.size()) {
      const long long top = key(score(clusters[first]));
      std::size_t pick = first;
      for (std::size_t k = first; k < clusters.size(); ++k) {
        if (taken[k]) continue;
        const long long v = key(score(clusters[k]));
        if (top != std::numeric_limits<long long>::min() && v < top - band) break;
        if (top == std::numeric_limits<long long>::min() && v != top) break;
        if (nearer(clusters[k], clusters[pick])) pick = k;
      }
      taken[pick] = 1;
      ranked.push_back(std::move(clusters[pick]));
      while (first < clusters.size() && taken[first]) ++first;
    }
    clusters = std::move(ranked);
  }
  for (std::size_t r = 0; r < clusters.size(); ++r) clusters[r].rank = r;
  return tolerance;
}

double auto_rank_tolerance(const std::vector<double>& rugosity, const std::vector<unsigned char>& target) {
  std::vector<double> values;
  for (std::size_t k = 0; k < rugosity.size(); ++k)
    if (target[k] && finite(rugosity[k])) values.push_back(rugosity[k]);
  if (values.size() < 8) return 0.0;
  // The lower quartile and the median: the smoother half, flat ground on a
  // site where reef covers less than half; a site all reef gives its own
  // scatter, and the ranking then weighs distance more.
  const auto q1 = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 4);
  const auto q2 = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), q2, values.end());
  std::nth_element(values.begin(), q1, q2);
  const double sigma = (*q2 - *q1) / 0.6745;
  return sigma > 1e-6 ? 3.0 * sigma : 0.0;
}

Eigen::Vector2d outward_normal(const FrontierCluster& target, const PlanningMaps& maps) {
  const metrics::Lattice& g = maps.lattice;
  const std::size_t nx = g.nx;
  Eigen::Vector2d normal = Eigen::Vector2d::Zero();
  const long long gi = static_cast<long long>(target.goal_cell % nx), gj = static_cast<long long>(target.goal_cell / nx);
  for (std::size_t k : target.cells) {
    const long long i = static_cast<long long>(k % nx), j = static_cast<long long>(k / nx);
    if (std::max(std::llabs(i - gi), std::llabs(j - gj)) > kNormalRadius) continue;
    for (int d = 0; d < 4; ++d) {
      const long long a = i + kDi[d], b = j + kDj[d];
      if (a < 0 || b < 0 || a >= static_cast<long long>(nx) || b >= static_cast<long long>(g.ny)) continue;
      const std::size_t q = static_cast<std::size_t>(b) * nx + static_cast<std::size_t>(a);
      if (maps.target[q] && maps.state[q] != ColumnState::observed) normal += Eigen::Vector2d(kDi[d], kDj[d]);
    }
  }
  return normal;
}

}  // namespace detail
}  // namespace auvsurvey::planning
