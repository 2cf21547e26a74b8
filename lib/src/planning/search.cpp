#include <algorithm>
#include <cstdio>
#include <functional>
#include <queue>
#include <tuple>

#include "adaptive_detail.hpp"
#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"

namespace auvsurvey::planning {

using namespace detail;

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

void GainMemo::follow(const map::OccupancyMap& map, double max_range) {
  const auto changed = changes_.changes(map);
  if (!changed) {
    gains_.clear();
    return;
  }
  // A frame changes bricks one above another: one box a column of them.
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> columns;
  for (const map::Brick& b : *changed) {
    const Eigen::Vector2d min = b.min.head<2>(), max = b.max.head<2>();
    if (columns.empty() || columns.back().first != min) columns.emplace_back(min, max);
  }
  std::sort(columns.begin(), columns.end(), [](const auto& a, const auto& b) {
    return std::make_pair(a.first.x(), a.first.y()) < std::make_pair(b.first.x(), b.first.y());
  });
  columns.erase(std::unique(columns.begin(), columns.end()), columns.end());
  for (const auto& [min, max] : columns) {
    if (gains_.empty()) break;
    invalidate(min, max, max_range);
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

namespace detail {

std::string gain_key(const AdaptiveOptions& o) {
  char buffer[256];
  const sensors::CameraModel& c = o.gain.camera;
  std::snprintf(buffer, sizeof buffer, "%a %a %d %d %a %a %a %a %d", o.altitude, o.surface_radius, c.width, c.height,
                c.fx, c.fy, c.cx, c.cy, o.gain.stride);
  return buffer;
}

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

}  // namespace detail
}  // namespace auvsurvey::planning
