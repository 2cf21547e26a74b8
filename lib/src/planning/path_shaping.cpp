#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

#include "adaptive_detail.hpp"
#include "auvsurvey/core/error.hpp"
#include "auvsurvey/planning/dubins.hpp"

namespace auvsurvey::planning::detail {
namespace {

constexpr double kMaxArcStepRad = M_PI / 36.0;  // 5 degrees between arc samples, as the patterns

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
  const double slack = 1e-9 * (1.0 + std::abs(area.max.x()) + std::abs(area.max.y()));
  Area grown{{area.min.x() - slack, area.min.y() - slack}, {area.max.x() + slack, area.max.y() + slack}};
  for (std::size_t k = 0; k <= n; ++k) {
    const Pose2 p = piece.at(length * static_cast<double>(k) / static_cast<double>(n));
    if (!in_area(grown, p.x, p.y)) return false;
  }
  return true;
}

}  // namespace

std::vector<Eigen::Vector2d> simplified_corners(const std::vector<Eigen::Vector2d>& pts, double tolerance) {
  if (pts.size() <= 2) return pts;
  std::vector<unsigned char> keep(pts.size(), 0);
  keep.front() = keep.back() = 1;
  simplify(pts, 0, pts.size() - 1, tolerance, keep);
  std::vector<Eigen::Vector2d> corners;
  for (std::size_t k = 0; k < pts.size(); ++k)
    if (keep[k]) corners.push_back(pts[k]);
  return corners;
}

std::vector<Eigen::Vector2d> thin_corners(const std::vector<Eigen::Vector2d>& corners, double radius) {
  if (radius <= 0.0 || corners.size() <= 2) return corners;
  const Eigen::Vector2d last = corners.back();
  std::vector<Eigen::Vector2d> kept{corners.front()};
  for (std::size_t k = 1; k + 1 < corners.size(); ++k)
    if ((corners[k] - kept.back()).norm() >= 2.0 * radius && (corners[k] - last).norm() >= 2.0 * radius)
      kept.push_back(corners[k]);
  kept.push_back(last);
  return kept;
}

double reach_in_area(const Area& a, const Eigen::Vector2d& p, const Eigen::Vector2d& d) {
  double t = kInf;
  if (d.x() > 1e-12) t = std::min(t, (a.max.x() - p.x()) / d.x());
  if (d.x() < -1e-12) t = std::min(t, (a.min.x() - p.x()) / d.x());
  if (d.y() > 1e-12) t = std::min(t, (a.max.y() - p.y()) / d.y());
  if (d.y() < -1e-12) t = std::min(t, (a.min.y() - p.y()) / d.y());
  return std::max(0.0, t);
}

Path fly(const std::vector<Eigen::Vector2d>& corners, const VehiclePose& pose, const AdaptiveOptions& options,
         ReplanStep& step, const WaypointAt& waypoint_at, FirstTurn first_turn) {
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
      std::optional<DubinsPath> piece;
      if (k == 0 && first_turn == FirstTurn::away) {
        piece = turn_then_straight(at, to, options.turn_radius, true);
        if (piece && !piece_inside(*piece, options.area, options.step)) piece.reset();
      } else if (k == 0 && first_turn == FirstTurn::ahead && !turn_then_straight(at, to, options.turn_radius, false)) {
        if (const auto ahead = straight_then_turn(at, to, options.turn_radius);
            ahead && piece_inside(ahead->first, options.area, options.step) &&
            piece_inside(ahead->second, options.area, options.step)) {
          smooth.push_back(ahead->first);
          piece = ahead->second;
        }
      }
      if (!piece) piece = turn_then_straight(at, to, options.turn_radius, false);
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

}  // namespace auvsurvey::planning::detail
