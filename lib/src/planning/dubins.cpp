#include "auvsurvey/planning/dubins.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "auvsurvey/core/error.hpp"

namespace auvsurvey::planning {

namespace {

constexpr double kTwoPi = 2.0 * M_PI;

double mod2pi(double angle) {
  double a = std::fmod(angle, kTwoPi);
  if (a < 0.0) a += kTwoPi;
  // A piece of 2 pi - epsilon is a rounding error of an empty one (a quarter
  // circle whose straight and last arc vanish), not a full extra circle.
  if (a > kTwoPi - 1e-9) a = 0.0;
  return a;
}

Pose2 advance(const Pose2& p, char piece, double length, double radius) {
  Pose2 q = p;
  if (piece == 'S') {
    q.x += length * std::cos(p.yaw);
    q.y += length * std::sin(p.yaw);
    return q;
  }
  const double turn = length / radius * (piece == 'L' ? 1.0 : -1.0);
  const double side = piece == 'L' ? 1.0 : -1.0;
  // Centre of the turning circle, to the left or right of the heading.
  const double cx = p.x - side * radius * std::sin(p.yaw);
  const double cy = p.y + side * radius * std::cos(p.yaw);
  q.yaw = p.yaw + turn;
  q.x = cx + side * radius * std::sin(q.yaw);
  q.y = cy - side * radius * std::cos(q.yaw);
  return q;
}

// Normalised piece lengths (t, p, q) of one word, in the standard frame where
// the goal lies on the +x axis at distance d (Shkel and Lumelsky 2001).
// A squared straight length a rounding error below zero is an empty straight
// (an arc straight into the next one), not a missing word.
double snap_square(double p2) { return (p2 < 0.0 && p2 > -1e-9) ? 0.0 : p2; }

std::optional<std::array<double, 3>> word_lengths(const char* word, double alpha, double beta, double d) {
  const double sa = std::sin(alpha), sb = std::sin(beta), ca = std::cos(alpha), cb = std::cos(beta);
  const double cab = std::cos(alpha - beta);
  const std::string w(word);
  if (w == "LSL") {
    const double p2 = snap_square(2.0 + d * d - 2.0 * cab + 2.0 * d * (sa - sb));
    if (p2 < 0.0) return std::nullopt;
    const double phi = std::atan2(cb - ca, d + sa - sb);
    return std::array<double, 3>{mod2pi(phi - alpha), std::sqrt(p2), mod2pi(beta - phi)};
  }
  if (w == "RSR") {
    const double p2 = snap_square(2.0 + d * d - 2.0 * cab + 2.0 * d * (sb - sa));
    if (p2 < 0.0) return std::nullopt;
    const double phi = std::atan2(ca - cb, d - sa + sb);
    return std::array<double, 3>{mod2pi(alpha - phi), std::sqrt(p2), mod2pi(phi - beta)};
  }
  if (w == "LSR") {
    const double p2 = snap_square(-2.0 + d * d + 2.0 * cab + 2.0 * d * (sa + sb));
    if (p2 < 0.0) return std::nullopt;
    const double p = std::sqrt(p2);
    const double phi = std::atan2(-ca - cb, d + sa + sb) - std::atan2(-2.0, p);
    return std::array<double, 3>{mod2pi(phi - alpha), p, mod2pi(phi - beta)};
  }
  if (w == "RSL") {
    const double p2 = snap_square(-2.0 + d * d + 2.0 * cab - 2.0 * d * (sa + sb));
    if (p2 < 0.0) return std::nullopt;
    const double p = std::sqrt(p2);
    const double phi = std::atan2(ca + cb, d - sa - sb) - std::atan2(2.0, p);
    return std::array<double, 3>{mod2pi(alpha - phi), p, mod2pi(beta - phi)};
  }
  if (w == "RLR") {
    const double c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sa - sb)) / 8.0;
    if (std::abs(c) > 1.0) return std::nullopt;
    const double p = mod2pi(kTwoPi - std::acos(c));
    const double t = mod2pi(alpha - std::atan2(ca - cb, d - sa + sb) + p / 2.0);
    return std::array<double, 3>{t, p, mod2pi(alpha - beta - t + p)};
  }
  if (w == "LRL") {
    const double c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sb - sa)) / 8.0;
    if (std::abs(c) > 1.0) return std::nullopt;
    const double p = mod2pi(kTwoPi - std::acos(c));
    const double t = mod2pi(-alpha - std::atan2(ca - cb, d + sa - sb) + p / 2.0);
    return std::array<double, 3>{t, p, mod2pi(beta - alpha - t + p)};
  }
  return std::nullopt;
}

}  // namespace

Pose2 DubinsPath::at(double s) const {
  s = std::clamp(s, 0.0, length());
  Pose2 p = start;
  for (int k = 0; k < 3; ++k) {
    const double piece = std::min(s, lengths[k]);
    p = advance(p, word[k], piece, radius);
    s -= piece;
    if (s <= 0.0) break;
  }
  return p;
}

DubinsPath shortest_dubins(const Pose2& start, const Pose2& goal, double radius) {
  if (!(radius > 0.0) || !std::isfinite(radius)) throw UsageError("turning radius must be positive and finite");
  const double dx = goal.x - start.x, dy = goal.y - start.y;
  const double d = std::hypot(dx, dy) / radius;
  const double theta = d > 0.0 ? std::atan2(dy, dx) : 0.0;
  const double alpha = mod2pi(start.yaw - theta), beta = mod2pi(goal.yaw - theta);

  DubinsPath best;
  best.start = start;
  best.radius = radius;
  double best_length = std::numeric_limits<double>::infinity();
  const double tolerance = 1e-6 * (1.0 + std::hypot(dx, dy));
  for (const char* word : {"LSL", "RSR", "LSR", "RSL", "RLR", "LRL"}) {
    const auto normalised = word_lengths(word, alpha, beta, d);
    if (!normalised) continue;
    DubinsPath candidate = best;
    for (int k = 0; k < 3; ++k) {
      candidate.word[k] = word[k];
      candidate.lengths[k] = (*normalised)[k] * radius;
    }
    // Keep only words that truly arrive: guards the closed forms' branch cuts.
    const Pose2 end = candidate.at(candidate.length());
    const double heading_error = std::abs(std::remainder(end.yaw - goal.yaw, kTwoPi));
    if (std::hypot(end.x - goal.x, end.y - goal.y) > tolerance || heading_error > 1e-6) continue;
    if (candidate.length() < best_length - 1e-12) {
      best_length = candidate.length();
      best = candidate;
    }
  }
  if (!std::isfinite(best_length)) throw Error("no Dubins path found (numerical failure)");
  return best;
}

std::vector<std::pair<double, Pose2>> sample_dubins(const DubinsPath& path, double step) {
  constexpr double kMaxArcStepRad = M_PI / 36.0;
  std::vector<std::pair<double, Pose2>> samples;
  double offset = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double length = path.lengths[k];
    if (length <= 1e-12) continue;
    double count = std::ceil(length / step);
    if (path.word[k] != 'S') count = std::max(count, std::ceil(length / path.radius / kMaxArcStepRad));
    const auto n = static_cast<std::size_t>(std::max(1.0, count));
    for (std::size_t i = 1; i <= n; ++i) {
      samples.emplace_back(length / static_cast<double>(n), path.at(offset + length * static_cast<double>(i) / static_cast<double>(n)));
    }
    offset += length;
  }
  return samples;
}

}  // namespace auvsurvey::planning
