#include "auvsurvey/planning/path_quality.hpp"

#include <cmath>

#include <Eigen/Core>

namespace auvsurvey::planning {

namespace {

int side(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p) {
  const double c = (b - a).x() * (p - a).y() - (b - a).y() * (p - a).x();
  return (c > 0.0) - (c < 0.0);
}

// Segment pq crosses segment rs, each taken half open (its start in, its
// end out), so that a track through a waypoint of the other is one crossing
// of the chain, not two or none; collinear pieces (a straight flown twice)
// and touching without crossing are none.
bool segments_cross(const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& r,
                    const Eigen::Vector2d& s) {
  auto straddles = [](int start, int end) { return start * end < 0 || (start == 0 && end != 0); };
  const int r_side = side(p, q, r), s_side = side(p, q, s), p_side = side(r, s, p), q_side = side(r, s, q);
  if (r_side == 0 && s_side == 0) return false;
  return straddles(r_side, s_side) && straddles(p_side, q_side);
}

}  // namespace

std::size_t short_loops(const Path& path, double turn_radius) {
  if (!(turn_radius > 0.0) || path.size() < 4) return 0;
  const double reach = 6.0 * M_PI * turn_radius;
  auto xy = [&](std::size_t k) { return Eigen::Vector2d(path[k].position.x(), path[k].position.y()); };
  std::size_t loops = 0;
  std::size_t from = 0;  // segments before this one belong to a loop counted already
  for (std::size_t j = 2; j + 1 < path.size(); ++j) {
    // Segment j (waypoints j, j+1) against the earlier ones but its
    // neighbour, back to the first that ends farther than reach before it.
    for (std::size_t k = j - 1; k-- > from;) {
      if (path[j].s - path[k + 1].s > reach) break;
      if (segments_cross(xy(k), xy(k + 1), xy(j), xy(j + 1))) {
        ++loops;
        from = j + 1;
        break;
      }
    }
  }
  return loops;
}

bool closes_loop(const Path& track, const Path& next, double turn_radius) {
  if (!(turn_radius > 0.0) || next.size() < 2) return false;
  const double reach = 6.0 * M_PI * turn_radius;
  // One chain: the track's tail within reach of next's start, then next,
  // its s continuing the track's.
  Path chain;
  const double end_s = track.empty() ? 0.0 : track.back().s;
  std::size_t first = track.size();
  while (first > 0 && end_s - track[first - 1].s <= reach) --first;
  if (first > 0) --first;  // the segment that reaches back past reach
  for (std::size_t k = first; k < track.size(); ++k) chain.push_back(track[k]);
  const std::size_t from_next = chain.empty() ? 0 : chain.size() - 1;  // next's first segment
  for (std::size_t k = chain.empty() ? 0 : 1; k < next.size(); ++k) {
    Waypoint w = next[k];
    w.s += end_s;
    chain.push_back(w);
  }
  if (chain.size() < 4) return false;
  auto xy = [&](std::size_t k) { return Eigen::Vector2d(chain[k].position.x(), chain[k].position.y()); };
  for (std::size_t j = std::max<std::size_t>(2, from_next); j + 1 < chain.size(); ++j)
    for (std::size_t k = j - 1; k-- > 0;) {
      if (chain[j].s - chain[k + 1].s > reach) break;
      if (segments_cross(xy(k), xy(k + 1), xy(j), xy(j + 1))) return true;
    }
  return false;
}

}  // namespace auvsurvey::planning
