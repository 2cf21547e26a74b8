#include "auvsurvey/survey/path_following.hpp"

#include <algorithm>

namespace auvsurvey::survey {

Waypoint waypoint_at(const Path& path, double s) {
  if (path.empty()) return {};
  if (s <= path.front().s) return path.front();
  if (s >= path.back().s) return path.back();
  // A waypoint within 1e-9 m counts as reached, so that the heading at a
  // waypoint does not depend on the rounding of a re-based arc length.
  const auto after = std::upper_bound(path.begin(), path.end(), s + 1e-9,
                                      [](double value, const Waypoint& w) { return value < w.s; });
  if (after == path.end()) return path.back();
  const Waypoint& b = *after;
  const Waypoint& a = *(after - 1);
  const double span = b.s - a.s;
  const double t = span > 0.0 ? (s - a.s) / span : 0.0;
  Waypoint w = a;
  w.position = a.position + t * (b.position - a.position);
  w.s = s;
  return w;
}

Path sub_path(const Path& path, double s0, double s1) {
  Path out;
  if (path.empty() || !(s1 > s0)) return out;
  out.push_back(waypoint_at(path, s0));
  for (const auto& w : path)
    if (w.s > s0 && w.s < s1) out.push_back(w);
  out.push_back(waypoint_at(path, s1));
  for (auto& w : out) w.s -= s0;
  return out;
}

}  // namespace auvsurvey::survey
