#include <gtest/gtest.h>

#include <cmath>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/polygon.hpp"
#include "auvsurvey/planning/patterns.hpp"

using namespace auvsurvey;
using namespace auvsurvey::planning;

namespace {

// An L: a 40 x 40 m square less its north-east 25 x 25 m.
io::PolygonArea l_shape() {
  io::PolygonArea a;
  a.polygons.push_back({{{0, 0}, {40, 0}, {40, 15}, {15, 15}, {15, 40}, {0, 40}}, {}});
  a.min = {0, 0};
  a.max = {40, 40};
  return a;
}

double menger_curvature(const Path& p, std::size_t i) {
  const Eigen::Vector2d a = p[i - 1].position.head<2>(), b = p[i].position.head<2>(), c = p[i + 1].position.head<2>();
  const double ab = (b - a).norm(), bc = (c - b).norm(), ca = (a - c).norm();
  if (ab * bc * ca == 0.0) return 0.0;
  return 2.0 * std::abs((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x()) / (ab * bc * ca);
}

}  // namespace

// Lanes are flown where they cross the polygon and nowhere else: every
// waypoint of the pattern inside it is kept, each stretch outside is one
// turn-limited transit, and the path is shorter than the pattern.
TEST(ClipToPolygon, LanesInsideTransitsOutside) {
  const auto polygon = std::make_shared<const io::PolygonArea>(l_shape());
  for (const Pattern pattern : {Pattern::lawnmower, Pattern::zamboni}) {
    PatternOptions o;
    o.area = polygon_bounds(*polygon);
    o.spacing = 8.0;
    o.turn_radius = 5.0;
    o.z = 10.0;
    const PlannedPath whole = plan_pattern(pattern, o);
    o.polygon = polygon;
    const PlannedPath clipped = plan_pattern(pattern, o);
    const Path& p = clipped.path;
    ASSERT_GT(p.size(), 10u);
    EXPECT_LT(clipped.length(), whole.length() - 10.0);

    // The pattern's waypoints inside the polygon, in order, are the clipped
    // path's waypoints inside it, less the boundary points added.
    std::vector<Eigen::Vector2d> kept;
    for (const auto& w : whole.path)
      if (polygon->contains(w.position.head<2>())) kept.push_back(w.position.head<2>());
    std::size_t found = 0;
    for (const auto& w : p)
      if (found < kept.size() && (w.position.head<2>() - kept[found]).norm() < 1e-12) ++found;
    EXPECT_EQ(found, kept.size());

    // Stretches outside: one transit each.
    std::size_t outside_runs = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (!polygon->contains(p[i].position.head<2>()) && (i == 0 || polygon->contains(p[i - 1].position.head<2>())))
        ++outside_runs;
    EXPECT_GT(clipped.transits, 0u);
    EXPECT_LE(outside_runs, clipped.transits + 2);  // boundary points may fall either side

    // Path length along the steps, no turn tighter than the radius, and no
    // turn swings more than two radii past the polygon's box.
    for (std::size_t i = 1; i < p.size(); ++i) {
      const double chord = (p[i].position - p[i - 1].position).head<2>().norm();
      EXPECT_GE(p[i].s, p[i - 1].s);
      EXPECT_NEAR(p[i].s - p[i - 1].s, chord, 1e-3 * chord + 1e-9) << i;
      EXPECT_DOUBLE_EQ(p[i].position.z(), 10.0);
      EXPECT_GE(p[i].position.x(), -10.0 - 1e-9);
      EXPECT_LE(p[i].position.x(), 50.0 + 1e-9);
      EXPECT_GE(p[i].position.y(), -10.0 - 1e-9);
      EXPECT_LE(p[i].position.y(), 50.0 + 1e-9);
    }
    for (std::size_t i = 1; i + 1 < p.size(); ++i) EXPECT_LE(menger_curvature(p, i), (1.0 / 5.0) * 1.01) << i;
    // The first waypoint is where the pattern first enters the polygon: on its edge.
    const Eigen::Vector2d first = p.front().position.head<2>();
    const double edge = std::min({first.x(), first.y(), 40.0 - first.x(), 40.0 - first.y()});
    EXPECT_LT(edge, 1e-5);
  }
}

// Through a notch along one lane the transit is the lane itself: a polygon
// that is two squares side by side with a gap between flies the lane across.
TEST(ClipToPolygon, StraightOnThroughAGap) {
  io::PolygonArea two;
  two.polygons.push_back({{{0, 0}, {10, 0}, {10, 4}, {0, 4}}, {}});
  two.polygons.push_back({{{14, 0}, {24, 0}, {24, 4}, {14, 4}}, {}});
  two.min = {0, 0};
  two.max = {24, 4};
  PatternOptions o;
  o.area = polygon_bounds(two);
  o.spacing = 4.0;  // one lane, along x at y = 2
  o.turn_radius = 1.0;
  o.polygon = std::make_shared<const io::PolygonArea>(two);
  const PlannedPath planned = plan_pattern(Pattern::lawnmower, o);
  EXPECT_EQ(planned.transits, 1u);
  for (const auto& w : planned.path) EXPECT_NEAR(w.position.y(), 2.0, 1e-9);
  EXPECT_NEAR(planned.length(), 24.0, 1e-6);
}

TEST(ClipToPolygon, BoundsAndRefusals) {
  const io::PolygonArea l = l_shape();
  const Area inner = polygon_bounds(l, Area{{10, -5}, {60, 30}});
  EXPECT_DOUBLE_EQ(inner.min.x(), 10);
  EXPECT_DOUBLE_EQ(inner.min.y(), 0);
  EXPECT_DOUBLE_EQ(inner.max.x(), 40);
  EXPECT_DOUBLE_EQ(inner.max.y(), 30);
  EXPECT_THROW(polygon_bounds(l, Area{{50, 50}, {60, 60}}), UsageError);
  // A small triangle between two lanes: nothing of the pattern crosses it.
  io::PolygonArea tiny;
  tiny.polygons.push_back({{{1, 9}, {2, 9}, {1.5, 10}}, {}});
  tiny.min = {1, 9};
  tiny.max = {2, 10};
  PatternOptions o;
  o.area = {{0, 0}, {40, 40}};
  o.spacing = 8.0;
  o.turn_radius = 0.0;
  o.axis = LaneAxis::x;  // lanes at y = 4, 12, ...
  o.polygon = std::make_shared<const io::PolygonArea>(tiny);
  EXPECT_THROW(plan_pattern(Pattern::lawnmower, o), UsageError);
}
