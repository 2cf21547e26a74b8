#include <algorithm>
#include <cmath>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/io/polygon.hpp"
#include "auvsurvey/planning/dubins.hpp"
#include "auvsurvey/planning/patterns.hpp"

namespace auvsurvey::planning {
namespace {

Eigen::Vector2d xy(const Waypoint& w) { return w.position.head<2>(); }

// The point where the straight step from `in` (inside) to `out` (outside)
// leaves the polygon, to a micrometre or 40 halvings, whichever comes first.
Waypoint boundary(const Waypoint& in, const Waypoint& out, const io::PolygonArea& polygon) {
  double lo = 0.0, hi = 1.0;  // lo inside, hi outside
  for (int k = 0; k < 40 && (hi - lo) * (xy(out) - xy(in)).norm() > 1e-6; ++k) {
    const double mid = 0.5 * (lo + hi);
    if (polygon.contains(xy(in) + mid * (xy(out) - xy(in))))
      lo = mid;
    else
      hi = mid;
  }
  Waypoint w = in;
  w.position = in.position + lo * (out.position - in.position);
  return w;
}

// Appends w, `ds` metres along from the path's last waypoint (the first: s = 0).
void append(Path& path, const Waypoint& w, double ds) {
  Waypoint copy = w;
  copy.s = path.empty() ? 0.0 : path.back().s + ds;
  path.push_back(copy);
}

double chord(const Waypoint& a, const Waypoint& b) { return (xy(b) - xy(a)).norm(); }

}  // namespace

PlannedPath clip_to_polygon(const PlannedPath& planned, const io::PolygonArea& polygon, double turn_radius,
                            double step) {
  PlannedPath clipped = planned;
  clipped.path.clear();
  const Path& p = planned.path;
  std::vector<unsigned char> inside(p.size());
  for (std::size_t k = 0; k < p.size(); ++k) inside[k] = polygon.contains(xy(p[k]));
  std::size_t k = 0;
  while (k < p.size() && !inside[k]) ++k;
  if (k == p.size()) throw UsageError("no part of the pattern crosses the survey polygon (lanes too far apart?)");
  if (k > 0) append(clipped.path, boundary(p[k], p[k - 1], polygon), 0.0);
  while (k < p.size()) {
    // A stretch inside: along the pattern's own steps (arcs by their
    // length), from where it enters.
    for (; k < p.size() && inside[k]; ++k) {
      const bool step_inside = k > 0 && inside[k - 1] && !clipped.path.empty();
      append(clipped.path, p[k], step_inside ? p[k].s - p[k - 1].s : chord(clipped.path.empty() ? p[k] : clipped.path.back(), p[k]));
    }
    if (k == p.size()) break;
    const Waypoint exit = boundary(p[k - 1], p[k], polygon);
    std::size_t next = k;
    while (next < p.size() && !inside[next]) ++next;
    if (next == p.size()) {
      append(clipped.path, exit, chord(clipped.path.back(), exit));  // the rest lies outside: it ends at the edge
      break;
    }
    const Waypoint entry = boundary(p[next], p[next - 1], polygon);
    append(clipped.path, exit, chord(clipped.path.back(), exit));
    // Outside, the shortest turn-limited transit from the exit to the entry
    // (along a lane: the lane itself) replaces the pattern's own way.
    const Pose2 from{exit.position.x(), exit.position.y(), exit.yaw}, to{entry.position.x(), entry.position.y(), entry.yaw};
    if (turn_radius > 0.0) {
      const DubinsPath transit = shortest_dubins(from, to, turn_radius);
      for (const auto& [ds, pose] : sample_dubins(transit, step)) {
        Waypoint w = exit;
        w.position = Eigen::Vector3d(pose.x, pose.y, exit.position.z());
        w.yaw = std::remainder(pose.yaw, 2.0 * M_PI);
        append(clipped.path, w, ds);
      }
    } else {
      const double length = (xy(entry) - xy(exit)).norm();
      const auto n = static_cast<std::size_t>(std::ceil(length / step));
      for (std::size_t i = 1; i < n; ++i) {
        Waypoint w = exit;
        w.position = exit.position + (static_cast<double>(i) / static_cast<double>(n)) * (entry.position - exit.position);
        w.yaw = std::atan2(entry.position.y() - exit.position.y(), entry.position.x() - exit.position.x());
        append(clipped.path, w, chord(clipped.path.back(), w));
      }
    }
    if (chord(clipped.path.back(), entry) > 1e-9) append(clipped.path, entry, chord(clipped.path.back(), entry));
    ++clipped.transits;
    k = next;
  }
  return clipped;
}

Area polygon_bounds(const io::PolygonArea& polygon, const std::optional<Area>& within) {
  Area a{polygon.min, polygon.max};
  if (!within) return a;
  a = {{std::max(a.min.x(), within->min.x()), std::max(a.min.y(), within->min.y())},
       {std::min(a.max.x(), within->max.x()), std::min(a.max.y(), within->max.y())}};
  if (!(a.max.x() > a.min.x()) || !(a.max.y() > a.min.y()))
    throw UsageError("the survey polygon (bounding box " + human_number(polygon.min.x()) + "," +
                     human_number(polygon.min.y()) + "," + human_number(polygon.max.x()) + "," +
                     human_number(polygon.max.y()) + ") does not overlap the area " + human_number(within->min.x()) +
                     "," + human_number(within->min.y()) + "," + human_number(within->max.x()) + "," +
                     human_number(within->max.y()));
  return a;
}

}  // namespace auvsurvey::planning
