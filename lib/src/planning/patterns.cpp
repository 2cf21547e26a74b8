#include "auvsurvey/planning/patterns.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "auvsurvey/core/error.hpp"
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
    double offset = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double length = piece_path.lengths[k];
      if (length <= 1e-12) continue;
      double count = std::ceil(length / step_);
      if (piece_path.word[k] != 'S') count = std::max(count, std::ceil(length / piece_path.radius / kMaxArcStepRad));
      const auto n = static_cast<std::size_t>(std::max(1.0, count));
      if (path_.empty()) push(piece_path.at(offset), 0.0);
      for (std::size_t i = 1; i <= n; ++i) {
        const double along = length * static_cast<double>(i) / static_cast<double>(n);
        push(piece_path.at(offset + along), length / static_cast<double>(n));
      }
      offset += length;
    }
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

}  // namespace

void PatternOptions::validate() const {
  const Area& a = area;
  if (!finite(a.x_min) || !finite(a.x_max) || !finite(a.y_min) || !finite(a.y_max))
    throw UsageError("area: coordinates must be finite");
  if (!(a.x_max > a.x_min) || !(a.y_max > a.y_min)) throw UsageError("area: needs x_min < x_max and y_min < y_max");
  if (!(spacing > 0.0) || !finite(spacing)) throw UsageError("line spacing must be positive and finite");
  if (!(turn_radius > 0.0) || !finite(turn_radius)) throw UsageError("turning radius must be positive and finite");
  if (!(step > 0.0) || !finite(step)) throw UsageError("waypoint step must be positive and finite");
  if (!finite(z)) throw UsageError("waypoint z must be finite");
  const double width = std::max(a.x_max - a.x_min, a.y_max - a.y_min);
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

PlannedPath plan_pattern(Pattern pattern, const PatternOptions& options) {
  options.validate();
  const Area& a = options.area;
  bool along_y = (a.y_max - a.y_min) >= (a.x_max - a.x_min);
  if (options.axis == LaneAxis::x) along_y = false;
  if (options.axis == LaneAxis::y) along_y = true;

  // u along the lanes, v across them.
  const double u_min = along_y ? a.y_min : a.x_min, u_max = along_y ? a.y_max : a.x_max;
  const double v_min = along_y ? a.x_min : a.y_min, v_max = along_y ? a.x_max : a.y_max;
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
      double turned = 0.0;
      for (int k = 0; k < 3; ++k)
        if (turn.word[k] != 'S') turned += turn.lengths[k] / options.turn_radius;
      if (turned > M_PI + 1e-6) ++planned.loop_turns;
      builder.append(turn);
    }
    builder.append(straight(lane_pose(lane, forward, true), u_max - u_min));
  }
  planned.path = builder.take();
  return planned;
}

}  // namespace auvsurvey::planning
