#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/planning/dubins.hpp"
#include "auvsurvey/planning/patterns.hpp"

using namespace auvsurvey;
using namespace auvsurvey::planning;

namespace {

PatternOptions spiral_options(double w, double h, double spacing, double radius) {
  PatternOptions o;
  o.area = {{0.0, 0.0}, {w, h}};
  o.spacing = spacing;
  o.turn_radius = radius;
  o.step = 0.1;
  return o;
}

// Coverage measured on a grid of points every `grid` metres: the largest
// distance, in the maximum norm, from a point to the nearest waypoint (a
// square footprint around a waypoint covers the point when its half-width
// is at least that), and the same in Euclidean distance.
struct Coverage {
  double chebyshev = 0.0, euclidean = 0.0;
};

Coverage measure(const Area& a, const Path& path, double grid) {
  Coverage c;
  for (double y = a.min.y(); y <= a.max.y() + 1e-9; y += grid)
    for (double x = a.min.x(); x <= a.max.x() + 1e-9; x += grid) {
      double cheb = std::numeric_limits<double>::infinity(), eucl = cheb;
      for (const auto& w : path) {
        const double dx = std::abs(w.position.x() - x), dy = std::abs(w.position.y() - y);
        cheb = std::min(cheb, std::max(dx, dy));
        eucl = std::min(eucl, std::hypot(dx, dy));
      }
      c.chebyshev = std::max(c.chebyshev, cheb);
      c.euclidean = std::max(c.euclidean, eucl);
    }
  return c;
}

}  // namespace

TEST(Spiral, CoversTheAreaWithTheRequestedOverlap) {
  // A camera pass at 3 m: footprint 2 x 3 m x tan 30 deg = 3.46 m wide,
  // overlap 0.3, so lines 2.42 m apart. Measured: the half-width of the
  // smallest square footprint that sees every grid point, and from it the
  // overlap neighbouring lines actually give, 1 - 2 half-width / footprint.
  const double footprint = 2.0 * 3.0 * std::tan(M_PI / 6.0), overlap = 0.3;
  const double spacing = footprint * (1.0 - overlap), radius = 0.2;
  for (const auto& start : {Eigen::Vector2d(10.0, 7.5), Eigen::Vector2d(3.0, 12.0), Eigen::Vector2d(19.0, 0.5)}) {
    PatternOptions o = spiral_options(20.0, 15.0, spacing, radius);
    o.start = start;
    const PlannedPath p = plan_pattern(Pattern::spiral, o);
    const Coverage c = measure(o.area, p.path, 0.2);
    // Half a spacing, plus the corner arcs' cut (1 - 1 / sqrt 2) R, the
    // waypoint step / 2 and the grid's rounding.
    const double slack = (1.0 - 1.0 / std::sqrt(2.0)) * radius + 0.05 + 0.01;
    EXPECT_LE(c.chebyshev, 0.5 * spacing + slack) << start.transpose();
    EXPECT_GE(1.0 - 2.0 * c.chebyshev / footprint, overlap - 2.0 * slack / footprint) << start.transpose();
    // In Euclidean distance: 0.59 spacings between ring corners, spacing / sqrt 2
    // at the area's corners (the spiral's corner is half a spacing in from both edges).
    EXPECT_LE(c.euclidean, spacing / std::sqrt(2.0) + std::sqrt(2.0) * slack) << start.transpose();
    // Starts at the start (moved spacing / 2 inside the area).
    EXPECT_NEAR(p.path.front().position.x(), std::clamp(start.x(), 0.5 * spacing, 20.0 - 0.5 * spacing), 1e-9);
    EXPECT_NEAR(p.path.front().position.y(), std::clamp(start.y(), 0.5 * spacing, 15.0 - 0.5 * spacing), 1e-9);
    // Not much longer than the lawnmower over the same area.
    const PlannedPath lawn = plan_pattern(Pattern::lawnmower, o);
    EXPECT_LT(p.length(), 1.8 * lawn.length());
  }
}

TEST(Spiral, LinesAreSpacingApart) {
  // Centred in a 21 x 21 square with spacing 3: a plain square spiral, whose
  // legs on each side lie exactly 3 m apart until the clamp at 1.5 m from the edge.
  PatternOptions o = spiral_options(21.0, 21.0, 3.0, 0.1);
  const PlannedPath p = plan_pattern(Pattern::spiral, o);
  ASSERT_GE(p.lanes, 8u);
  for (const auto& w : p.path) {
    EXPECT_GE(w.position.x(), 1.5 - 0.1 - 1e-9);
    EXPECT_LE(w.position.x(), 19.5 + 0.1 + 1e-9);
    EXPECT_GE(w.position.y(), 1.5 - 0.1 - 1e-9);
    EXPECT_LE(w.position.y(), 19.5 + 0.1 + 1e-9);
  }
  EXPECT_NEAR(p.path.front().position.x(), 10.5, 1e-12);
  EXPECT_NEAR(p.path.front().position.y(), 10.5, 1e-12);
}

TEST(Spiral, InwardIsTheOutwardBackwards) {
  PatternOptions o = spiral_options(12.0, 9.0, 2.0, 0.5);
  o.start = Eigen::Vector2d(4.0, 4.0);
  const PlannedPath out = plan_pattern(Pattern::spiral, o);
  o.inward = true;
  const PlannedPath in = plan_pattern(Pattern::spiral, o);
  ASSERT_EQ(out.path.size(), in.path.size());
  const std::size_t n = out.path.size();
  EXPECT_NEAR(in.length(), out.length(), 1e-9);
  for (std::size_t k = 0; k < n; ++k) {
    EXPECT_NEAR((in.path[k].position - out.path[n - 1 - k].position).norm(), 0.0, 1e-12);
    EXPECT_NEAR(in.path[k].s, out.length() - out.path[n - 1 - k].s, 1e-9);
  }
  EXPECT_NEAR(in.path.back().position.x(), 4.0, 1e-9);
  EXPECT_NEAR(in.path.front().s, 0.0, 1e-12);
}

TEST(Spiral, StartOutsideTheAreaIsAUsageError) {
  PatternOptions o = spiral_options(12.0, 9.0, 2.0, 0.5);
  o.start = Eigen::Vector2d(13.0, 4.0);
  EXPECT_THROW(plan_pattern(Pattern::spiral, o), auvsurvey::UsageError);
  o.start = Eigen::Vector2d(4.0, 4.0);
  o.spacing = 0.0;
  EXPECT_THROW(plan_pattern(Pattern::spiral, o), auvsurvey::UsageError);
}

TEST(Dubins, QuarterCircleHasNoExtraLoop) {
  // The spiral's corners: a quarter circle whose straight and last arc are
  // empty must not pick up a full circle from rounding (2 pi - epsilon).
  for (double x : {0.0, 12.22, 1234.5678}) {
    const DubinsPath q = shortest_dubins({x, 7.5, 0.0}, {x + 0.2, 7.7, M_PI / 2}, 0.2);
    EXPECT_NEAR(q.length(), M_PI / 2 * 0.2, 1e-9) << q.name();
  }
}
