#include "auvsurvey/planning/patterns.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/planning/dubins.hpp"

namespace auvsurvey::planning {

namespace {

// Waypoint budget: a pattern over a 10 km square at 0.5 m steps stays far
// below it; anything above is a typo in the options, not a survey.
constexpr double kMaxWaypoints = 5e7;
constexpr double kMaxArcStepRad = M_PI / 36.0;  // 5 degrees between arc samples

bool finite(double v) { return std::isfinite(v); }

class PathBuilder {
 public:
  PathBuilder(double z, double step) : z_(z), step_(step) {}

  // Appends the poses of a Dubins path (or a straight, its special case),
  // sampled at no more than step metres and 5 degrees apart, each piece's
  // ends included so that lane ends and tangent points are exact.
  void append(const DubinsPath& piece_path) {
    const auto samples = sample_dubins(piece_path, step_);
    if (samples.empty()) return;
    if (path_.empty()) {
      double first = 0.0;  // where the first piece that is not empty starts
      for (int k = 0; k < 3 && piece_path.lengths[k] <= 1e-12; ++k) first += piece_path.lengths[k];
      push(piece_path.at(first), 0.0);
    }
    for (const auto& [advanced, pose] : samples) push(pose, advanced);
  }

  Path take() { return std::move(path_); }

 private:
  void push(const Pose2& pose, double advanced) {
    Waypoint w;
    w.position = Eigen::Vector3d(pose.x, pose.y, z_);
    w.yaw = std::remainder(pose.yaw, 2.0 * M_PI);
    w.s = path_.empty() ? 0.0 : path_.back().s + advanced;
    path_.push_back(w);
  }

  double z_, step_;
  Path path_;
};

DubinsPath straight(const Pose2& start, double length) {
  DubinsPath p;
  p.start = start;
  p.lengths = {length, 0.0, 0.0};
  return p;
}

// One leg of the spiral: from a to b, straight.
struct Leg {
  Eigen::Vector2d a, b;
  double length() const { return (b - a).norm(); }
  double yaw() const { return std::atan2(b.y() - a.y(), b.x() - a.x()); }
};

// The legs of the outward square spiral, clamped as patterns.hpp describes.
std::vector<Leg> spiral_legs(const PatternOptions& o) {
  const Area& a = o.area;
  const double s = o.spacing;
  const auto inner = [&](double lo, double hi) {
    return lo + 0.5 * s <= hi - 0.5 * s ? std::pair{lo + 0.5 * s, hi - 0.5 * s}
                                        : std::pair{0.5 * (lo + hi), 0.5 * (lo + hi)};
  };
  // Plain variables, not structured bindings: C++17 lets no lambda capture
  // those (clang refuses it).
  const std::pair<double, double> xs = inner(a.min.x(), a.max.x()), ys = inner(a.min.y(), a.max.y());
  const double lo_x = xs.first, hi_x = xs.second, lo_y = ys.first, hi_y = ys.second;
  const Eigen::Vector2d centre = o.start.value_or(Eigen::Vector2d(0.5 * (a.min.x() + a.max.x()), 0.5 * (a.min.y() + a.max.y())));
  const auto clamp = [&](const Eigen::Vector2d& p) {
    return Eigen::Vector2d(std::clamp(p.x(), lo_x, hi_x), std::clamp(p.y(), lo_y, hi_y));
  };
  // Leg k runs east, north, west, south (k mod 4) for s (k / 2 + 1) metres
  // from the spiral's virtual corner; ring m = k / 4 puts the bottom line at
  // c_y - m s, the right one at c_x + (m + 1) s, the top one at c_y + (m + 1) s
  // and the left one at c_x - (m + 1) s. A line of ring m >= 1 is flown (at
  // its clamped position) only while the previous line on its side lay
  // strictly inside the clamped range; the spiral ends with the first ring
  // that flies nothing.
  const Eigen::Vector2d dirs[4] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
  std::vector<Leg> legs;
  const Eigen::Vector2d c = clamp(centre);
  Eigen::Vector2d v = c;
  for (long long m = 0;; ++m) {
    bool any = false;
    for (int side = 0; side < 4; ++side) {
      const long long k = 4 * m + side;
      const Eigen::Vector2d next = v + s * static_cast<double>(k / 2 + 1) * dirs[side];
      const double md = static_cast<double>(m);
      bool fly = m == 0;
      if (side == 0 && m > 0) fly = c.y() - (md - 1.0) * s > lo_y + 1e-9;
      if (side == 1 && m > 0) fly = c.x() + md * s < hi_x - 1e-9;
      if (side == 2 && m > 0) fly = c.y() + md * s < hi_y - 1e-9;
      if (side == 3 && m > 0) fly = c.x() - md * s > lo_x + 1e-9;
      if (fly) {
        any = true;
        const Leg leg{clamp(v), clamp(next)};
        if (leg.length() > 1e-9) legs.push_back(leg);
      }
      v = next;
    }
    if (!any) break;
    if (legs.size() > 4000000) throw UsageError("the spiral would need more than 4e6 legs; use a larger spacing");
  }
  return legs;
}

}  // namespace

void PatternOptions::validate() const {
  const Area& a = area;
  if (!finite(a.min.x()) || !finite(a.max.x()) || !finite(a.min.y()) || !finite(a.max.y()))
    throw UsageError("area: coordinates must be finite");
  if (!(a.max.x() > a.min.x()) || !(a.max.y() > a.min.y())) throw UsageError("area: needs x_min < x_max and y_min < y_max");
  if (!(spacing > 0.0) || !finite(spacing)) throw UsageError("line spacing must be positive and finite");
  if (!(turn_radius > 0.0) || !finite(turn_radius)) throw UsageError("turning radius must be positive and finite");
  if (!(step > 0.0) || !finite(step)) throw UsageError("waypoint step must be positive and finite");
  if (!finite(z)) throw UsageError("waypoint z must be finite");
  if (start && (!start->allFinite() || start->x() < a.min.x() || start->x() > a.max.x() || start->y() < a.min.y() ||
                start->y() > a.max.y()))
    throw UsageError("start " + human_number(start->x()) + "," + human_number(start->y()) +
                     " lies outside the area");
  const double width = std::max(a.max.x() - a.min.x(), a.max.y() - a.min.y());
  const double lanes = std::ceil(width / spacing);
  const double per_lane = width / step + M_PI * std::max(turn_radius, width) / std::min(step, turn_radius * kMaxArcStepRad);
  if (lanes * per_lane > kMaxWaypoints)
    throw UsageError("the pattern would need about " + std::to_string(static_cast<long long>(lanes * per_lane)) +
                     " waypoints; use a larger step or spacing");
}

double swath_line_spacing(double altitude, double swath_deg, double overlap) {
  if (!(altitude > 0.0) || !finite(altitude)) throw UsageError("altitude must be positive and finite");
  if (!(swath_deg > 0.0 && swath_deg < 180.0)) throw UsageError("swath must be between 0 and 180 degrees");
  if (!(overlap >= 0.0 && overlap < 1.0)) throw UsageError("overlap must be in [0, 1)");
  return 2.0 * altitude * std::tan(swath_deg * M_PI / 360.0) * (1.0 - overlap);
}

std::vector<std::size_t> zamboni_lane_order(std::size_t lanes, std::size_t min_jump) {
  std::vector<std::size_t> order;
  order.reserve(lanes);
  if (min_jump <= 1) {
    for (std::size_t i = 0; i < lanes; ++i) order.push_back(i);
    return order;
  }
  // Within a block the jumps are k and k + 1 (or k and k - 1 in the
  // mirrored block), so k = min_jump + 1 keeps every jump at least min_jump.
  const std::size_t k = min_jump + 1, block = 2 * k;
  const std::size_t blocks = std::max<std::size_t>(1, lanes / block);
  std::size_t first = 0;
  for (std::size_t b = 0; b < blocks; ++b) {
    const std::size_t size = (b + 1 == blocks) ? lanes - first : block;
    if (b % 2 == 1) {
      // lo0, hi0, lo1, hi1, ...: jumps low and low - 1, entered from the
      // previous block's low half with a jump of k + 1.
      const std::size_t low = (size + 1) / 2;
      for (std::size_t j = 0; j < low; ++j) {
        order.push_back(first + j);
        if (j < size - low) order.push_back(first + low + j);
      }
    } else {
      // hi0, lo0, hi1, lo1, ...: jumps low and low + 1, the widest a block
      // allows (so a lone block of n lanes keeps every jump at n / 2); it
      // ends on its low half, k + 1 lanes before the next block starts.
      const std::size_t low = size / 2;
      for (std::size_t j = 0; j < size - low; ++j) {
        order.push_back(first + low + j);
        if (j < low) order.push_back(first + j);
      }
    }
    first += size;
  }
  return order;
}

namespace {

PlannedPath plan_spiral(const PatternOptions& options) {
  // A leg shorter than two turning radii cannot hold the quarter circles at
  // its ends: flying it anyway takes a loop that swings up to two radii
  // outside the spiral (or the area). Such legs (the innermost rings, and
  // legs the area's edges cut short) are left out, and the legs around them
  // joined by Dubins paths.
  std::vector<Leg> legs;
  for (const Leg& leg : spiral_legs(options))
    if (leg.length() >= 2.0 * options.turn_radius - 1e-9) legs.push_back(leg);
  PlannedPath planned;
  planned.lanes = legs.size();
  planned.lane_spacing = options.spacing;
  const double r = options.turn_radius;
  // Trim where consecutive legs share a corner, so the corner becomes an arc.
  std::vector<Leg> flown = legs;
  for (std::size_t i = 0; i + 1 < legs.size(); ++i) {
    if ((legs[i].b - legs[i + 1].a).norm() > 1e-9) continue;
    const double t_end = std::min(r, 0.5 * legs[i].length()), t_start = std::min(r, 0.5 * legs[i + 1].length());
    const Eigen::Vector2d d0 = (legs[i].b - legs[i].a).normalized(), d1 = (legs[i + 1].b - legs[i + 1].a).normalized();
    flown[i].b = legs[i].b - t_end * d0;
    flown[i + 1].a = legs[i + 1].a + t_start * d1;
  }
  PathBuilder builder(options.z, options.step);
  for (std::size_t i = 0; i < flown.size(); ++i) {
    planned.lane_order.push_back(i);
    const Pose2 start{flown[i].a.x(), flown[i].a.y(), legs[i].yaw()};
    if (i > 0) {
      const Pose2 from{flown[i - 1].b.x(), flown[i - 1].b.y(), legs[i - 1].yaw()};
      const DubinsPath turn = shortest_dubins(from, start, r);
      if (turn.turned_rad() > M_PI + 1e-6) ++planned.loop_turns;
      builder.append(turn);
    }
    builder.append(straight(start, flown[i].length()));
  }
  planned.path = builder.take();
  if (planned.path.empty()) {  // an area within one spacing: one point
    Waypoint w;
    const Eigen::Vector2d c = legs.empty() ? Eigen::Vector2d(0.5 * (options.area.min.x() + options.area.max.x()),
                                                             0.5 * (options.area.min.y() + options.area.max.y()))
                                           : legs.front().a;
    w.position = Eigen::Vector3d(c.x(), c.y(), options.z);
    planned.path.push_back(w);
  }
  if (options.inward) {
    Path& p = planned.path;
    std::reverse(p.begin(), p.end());
    const double total = p.front().s;
    for (auto& w : p) {
      w.s = total - w.s;
      w.yaw = std::remainder(w.yaw + M_PI, 2.0 * M_PI);
    }
    std::reverse(planned.lane_order.begin(), planned.lane_order.end());
  }
  return planned;
}

}  // namespace

PlannedPath plan_pattern(Pattern pattern, const PatternOptions& options) {
  options.validate();
  if (options.polygon) {
    PatternOptions box = options;
    box.polygon.reset();
    return clip_to_polygon(plan_pattern(pattern, box), *options.polygon, options.turn_radius, options.step);
  }
  if (pattern == Pattern::spiral) return plan_spiral(options);
  const Area& a = options.area;
  bool along_y = (a.max.y() - a.min.y()) >= (a.max.x() - a.min.x());
  if (options.axis == LaneAxis::x) along_y = false;
  if (options.axis == LaneAxis::y) along_y = true;

  // u along the lanes, v across them.
  const double u_min = along_y ? a.min.y() : a.min.x(), u_max = along_y ? a.max.y() : a.max.x();
  const double v_min = along_y ? a.min.x() : a.min.y(), v_max = along_y ? a.max.x() : a.max.y();
  const double width = v_max - v_min;
  const auto lanes = static_cast<std::size_t>(std::max(1.0, std::ceil(width / options.spacing - 1e-9)));
  const double spacing = width / static_cast<double>(lanes);

  PlannedPath planned;
  planned.lanes = lanes;
  planned.lane_spacing = spacing;
  const auto min_jump = static_cast<std::size_t>(std::ceil(2.0 * options.turn_radius / spacing - 1e-9));
  planned.lane_order = pattern == Pattern::zamboni ? zamboni_lane_order(lanes, min_jump)
                                                   : zamboni_lane_order(lanes, 1);

  auto lane_pose = [&](std::size_t lane, bool forward, bool at_start) {
    const double v = v_min + (static_cast<double>(lane) + 0.5) * spacing;
    const double u = (forward == at_start) ? u_min : u_max;
    Pose2 p;
    p.x = along_y ? v : u;
    p.y = along_y ? u : v;
    const double heading_u = along_y ? M_PI / 2.0 : 0.0;
    p.yaw = forward ? heading_u : heading_u + M_PI;
    return p;
  };

  PathBuilder builder(options.z, options.step);
  for (std::size_t i = 0; i < planned.lane_order.size(); ++i) {
    const bool forward = (i % 2 == 0);
    const std::size_t lane = planned.lane_order[i];
    if (i > 0) {
      const std::size_t previous = planned.lane_order[i - 1];
      const Pose2 from = lane_pose(previous, !forward, false);
      const Pose2 to = lane_pose(lane, forward, true);
      const DubinsPath turn = shortest_dubins(from, to, options.turn_radius);
      if (turn.turned_rad() > M_PI + 1e-6) ++planned.loop_turns;
      builder.append(turn);
    }
    builder.append(straight(lane_pose(lane, forward, true), u_max - u_min));
  }
  planned.path = builder.take();
  return planned;
}

}  // namespace auvsurvey::planning
