#include "auvsurvey/planning/patterns.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <sstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/path.hpp"
#include "auvsurvey/planning/dubins.hpp"

using namespace auvsurvey;
using namespace auvsurvey::planning;

namespace {

// Curvature of the circle through three consecutive waypoints (Menger).
double max_sampled_curvature(const Path& path) {
  double worst = 0.0;
  for (std::size_t i = 1; i + 1 < path.size(); ++i) {
    const Eigen::Vector2d a = path[i - 1].position.head<2>(), b = path[i].position.head<2>(),
                          c = path[i + 1].position.head<2>();
    const double ab = (b - a).norm(), bc = (c - b).norm(), ca = (a - c).norm();
    const double cross = std::abs((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
    if (ab * bc * ca == 0.0) continue;
    worst = std::max(worst, 2.0 * cross / (ab * bc * ca));
  }
  return worst;
}

double distance_to_path(const Eigen::Vector2d& p, const Path& path) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const Eigen::Vector2d a = path[i].position.head<2>(), b = path[i + 1].position.head<2>();
    const Eigen::Vector2d ab = b - a;
    const double t = ab.squaredNorm() > 0 ? std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
    best = std::min(best, (a + t * ab - p).norm());
  }
  return best;
}

PatternOptions options_for(double w, double h, double spacing, double radius) {
  PatternOptions o;
  o.area = {{0.0, 0.0}, {w, h}};
  o.spacing = spacing;
  o.turn_radius = radius;
  o.step = 0.5;
  return o;
}

}  // namespace

TEST(Dubins, StraightAheadAndUTurnClosedForms) {
  const DubinsPath ahead = shortest_dubins({0, 0, 0}, {10, 0, 0}, 2.0);
  EXPECT_NEAR(ahead.length(), 10.0, 1e-9);
  // A U-turn to a lane 2R away is a half circle: pi R.
  const DubinsPath u = shortest_dubins({0, 0, M_PI / 2}, {-4, 0, -M_PI / 2}, 2.0);
  EXPECT_NEAR(u.length(), M_PI * 2.0, 1e-9);
  // Wider lanes: two quarter circles and the straight between them.
  const DubinsPath wide = shortest_dubins({0, 0, M_PI / 2}, {10, 0, -M_PI / 2}, 2.0);
  EXPECT_NEAR(wide.length(), M_PI * 2.0 + 6.0, 1e-9);
  EXPECT_EQ(wide.name(), "RSR");
}

TEST(Dubins, EveryWordArrivesAtRandomGoals) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> pos(-20, 20), ang(-M_PI, M_PI);
  for (int k = 0; k < 500; ++k) {
    const Pose2 a{pos(rng), pos(rng), ang(rng)}, b{pos(rng), pos(rng), ang(rng)};
    const DubinsPath p = shortest_dubins(a, b, 3.0);
    const Pose2 end = p.at(p.length());
    EXPECT_NEAR(end.x, b.x, 1e-6);
    EXPECT_NEAR(end.y, b.y, 1e-6);
    EXPECT_NEAR(std::remainder(end.yaw - b.yaw, 2 * M_PI), 0.0, 1e-6);
    // Never shorter than the straight line between the two positions.
    EXPECT_GE(p.length(), std::hypot(b.x - a.x, b.y - a.y) - 1e-9);
  }
  EXPECT_THROW(shortest_dubins({0, 0, 0}, {1, 0, 0}, 0.0), auvsurvey::UsageError);
}

TEST(Zamboni, LaneOrderVisitsEachLaneOnceWithWideJumps) {
  for (std::size_t lanes = 1; lanes <= 60; ++lanes)
    for (std::size_t jump = 0; jump <= 6; ++jump) {
      const auto order = zamboni_lane_order(lanes, jump);
      ASSERT_EQ(order.size(), lanes);
      std::set<std::size_t> seen(order.begin(), order.end());
      ASSERT_EQ(seen.size(), lanes);
      EXPECT_EQ(*seen.rbegin(), lanes - 1);
      // Wherever there is room for one racetrack block, every jump is wide;
      // a lone block keeps its jumps at lanes / 2 at least (the best possible).
      const std::size_t floor_jump = lanes >= 2 * (jump + 1) ? std::max<std::size_t>(jump, 1) : lanes / 2;
      if (lanes > 1)
        for (std::size_t i = 1; i < lanes; ++i) {
          const auto d = order[i] > order[i - 1] ? order[i] - order[i - 1] : order[i - 1] - order[i];
          EXPECT_GE(d, std::min(floor_jump, std::max<std::size_t>(jump, 1))) << lanes << " lanes, jump " << jump << ", at " << i;
        }
    }
  const std::vector<std::size_t> classic = {3, 0, 4, 1, 5, 2};
  EXPECT_EQ(zamboni_lane_order(6, 2), classic);
}

TEST(Zamboni, RespectsTurningRadiusAndCoversTheArea) {
  for (const double radius : {2.0, 5.0, 9.0}) {
    const PatternOptions o = options_for(50.0, 75.0, 9.0, radius);
    const PlannedPath planned = plan_pattern(Pattern::zamboni, o);
    ASSERT_GT(planned.path.size(), 10u);
    EXPECT_LE(planned.lane_spacing, o.spacing);
    EXPECT_LE(max_sampled_curvature(planned.path), (1.0 / radius) * (1.0 + 1e-6)) << radius;
    // Six lanes over 50 m leave room for U-turns at every radius tried here.
    EXPECT_EQ(planned.lanes, 6u);
    EXPECT_EQ(planned.loop_turns, 0u) << radius;
    for (double x = 0.0; x <= 50.0; x += 0.7)
      for (double y = 0.0; y <= 75.0; y += 3.1)
        ASSERT_LE(distance_to_path({x, y}, planned.path), o.spacing / 2 + 1e-9) << x << "," << y;
    // s_m is the length along the samples, and steps are at most `step`.
    for (std::size_t i = 1; i < planned.path.size(); ++i) {
      const double ds = planned.path[i].s - planned.path[i - 1].s;
      const double chord = (planned.path[i].position - planned.path[i - 1].position).norm();
      EXPECT_LE(ds, o.step + 1e-9);
      EXPECT_LE(chord, ds + 1e-9);
      EXPECT_GE(chord, ds * 0.999);
    }
  }
}

TEST(Zamboni, PathLengthClosedForm) {
  // 4 lanes 10 m apart, radius 5: order 0,1,2,3 (2R = spacing) with
  // half-circle turns: 4 * 80 + 3 * pi * 5.
  PatternOptions o = options_for(40.0, 80.0, 10.0, 5.0);
  const PlannedPath lm = plan_pattern(Pattern::lawnmower, o);
  EXPECT_NEAR(lm.length(), 4 * 80.0 + 3 * M_PI * 5.0, 1e-6);
  // Radius 8: jumps of 2 lanes are needed; 4 lanes, one block: 2,0,3,1,
  // turns of 20, 30 and 20 m: two quarter arcs and a straight each.
  o.turn_radius = 8.0;
  const PlannedPath z = plan_pattern(Pattern::zamboni, o);
  const std::vector<std::size_t> order = {2, 0, 3, 1};
  EXPECT_EQ(z.lane_order, order);
  EXPECT_EQ(z.loop_turns, 0u);
  EXPECT_NEAR(z.length(), 4 * 80.0 + 3 * M_PI * 8.0 + (20 - 16) + (30 - 16) + (20 - 16), 1e-6);
  EXPECT_LE(max_sampled_curvature(z.path), 1.0 / 8.0 * (1.0 + 1e-6));
  // The lawnmower with radius 8 loops at every turn and is longer.
  const PlannedPath lm8 = plan_pattern(Pattern::lawnmower, o);
  EXPECT_EQ(lm8.loop_turns, 3u);
  EXPECT_GT(lm8.length(), z.length());
}

TEST(Zamboni, WideAreaNeedsNoLoops) {
  const PlannedPath planned = plan_pattern(Pattern::zamboni, options_for(400.0, 100.0, 10.0, 12.0));
  EXPECT_EQ(planned.lanes, 10u);  // lanes along x, the longer side
  EXPECT_EQ(planned.loop_turns, 0u);
  EXPECT_NEAR(std::abs(std::cos(planned.path.front().yaw)), 1.0, 1e-12);
  EXPECT_LE(max_sampled_curvature(planned.path), 1.0 / 12.0 * (1.0 + 1e-6));
}

TEST(Zamboni, Deterministic) {
  const PatternOptions o = options_for(50.0, 75.0, 9.2, 5.0);
  std::ostringstream a, b;
  io::write_path(a, plan_pattern(Pattern::zamboni, o).path);
  io::write_path(b, plan_pattern(Pattern::zamboni, o).path);
  EXPECT_EQ(a.str(), b.str());
}

TEST(Patterns, SwathSpacingAndValidation) {
  EXPECT_NEAR(swath_line_spacing(10.0, 60.0, 0.0), 20.0 * std::tan(M_PI / 6.0), 1e-12);
  EXPECT_NEAR(swath_line_spacing(10.0, 60.0, 0.25), 15.0 * std::tan(M_PI / 6.0), 1e-12);
  EXPECT_THROW(swath_line_spacing(10.0, 60.0, 1.0), auvsurvey::UsageError);
  PatternOptions o = options_for(10, 10, 1, 1);
  o.area.max.x() = -1;
  EXPECT_THROW(plan_pattern(Pattern::zamboni, o), auvsurvey::UsageError);
  o = options_for(1e7, 1e7, 0.01, 1);
  EXPECT_THROW(plan_pattern(Pattern::zamboni, o), auvsurvey::UsageError);
  o = options_for(10, 10, 1, 1);
  o.step = std::nan("");
  EXPECT_THROW(plan_pattern(Pattern::zamboni, o), auvsurvey::UsageError);
}

TEST(PathTable, RoundTripsAndFillsOptionalColumns) {
  const PlannedPath planned = plan_pattern(Pattern::zamboni, options_for(20.0, 30.0, 5.0, 4.0));
  std::ostringstream out;
  io::write_path(out, planned.path);
  const Path back = io::read_path(auvsurvey::io::CsvTable::parse(out.str(), "path.csv"));
  ASSERT_EQ(back.size(), planned.path.size());
  for (std::size_t i = 0; i < back.size(); ++i) {
    EXPECT_EQ(back[i].position, planned.path[i].position);
    EXPECT_EQ(back[i].yaw, planned.path[i].yaw);
    EXPECT_EQ(back[i].s, planned.path[i].s);
  }
  const Path bare = io::read_path(auvsurvey::io::CsvTable::parse("x_m,y_m,z_m\n0,0,1\n3,4,1\n3,4,1\n", "p.csv"));
  EXPECT_DOUBLE_EQ(bare[1].s, 5.0);
  EXPECT_DOUBLE_EQ(bare[0].yaw, std::atan2(4.0, 3.0));
  EXPECT_THROW(io::read_path(auvsurvey::io::CsvTable::parse("x_m,y_m,z_m\n", "p.csv")), auvsurvey::Error);
  EXPECT_THROW(io::read_path(auvsurvey::io::CsvTable::parse("x_m,y_m,z_m,s_m\n0,0,0,1\n0,1,0,0\n", "p.csv")),
               auvsurvey::Error);
  EXPECT_THROW(io::read_path(auvsurvey::io::CsvTable::parse("x_m,y_m,z_m\n0,nan,0\n", "p.csv")), auvsurvey::Error);
}

TEST(Zamboni, RandomAreasKeepRadiusCoverageAndEachLaneOnce) {
  std::mt19937_64 rng(2026);
  std::uniform_real_distribution<double> size(5.0, 120.0), spacing(1.0, 15.0), radius(0.5, 20.0);
  for (int k = 0; k < 40; ++k) {
    PatternOptions o = options_for(size(rng), size(rng), spacing(rng), radius(rng));
    o.area.min.x() -= 30.0;  // away from the origin
    o.area.max.x() -= 30.0;
    o.step = 1.0;
    for (const Pattern pattern : {Pattern::zamboni, Pattern::lawnmower}) {
      const PlannedPath planned = plan_pattern(pattern, o);
      EXPECT_LE(max_sampled_curvature(planned.path), (1.0 / o.turn_radius) * (1.0 + 1e-6)) << k;
      std::set<std::size_t> lanes(planned.lane_order.begin(), planned.lane_order.end());
      EXPECT_EQ(lanes.size(), planned.lanes);
      // The outer lanes are half a spacing in: every edge point is covered.
      for (const double f : {0.0, 0.37, 1.0}) {
        const double x = o.area.min.x() + f * (o.area.max.x() - o.area.min.x());
        const double y = o.area.min.y() + (1.0 - f) * (o.area.max.y() - o.area.min.y());
        EXPECT_LE(distance_to_path({x, y}, planned.path), o.spacing / 2 + 1e-9) << k;
      }
      // Lanes at least 2R apart wherever a block fits: no loops then.
      const auto min_jump = static_cast<std::size_t>(std::ceil(2.0 * o.turn_radius / planned.lane_spacing - 1e-9));
      if (pattern == Pattern::zamboni && planned.lanes >= 2 * (min_jump + 1)) EXPECT_EQ(planned.loop_turns, 0u) << k;
    }
  }
}

// Every pattern's turns stay within a bound of the area for areas from 8 to
// 75 m, for the camera pass (radius 1.5 m, lanes 2.77 m apart) and the sonar
// pass (5 m, 9.24 m): one turning radius where consecutive lanes are at
// least two radii apart (a spiral flies no leg too short for its turns),
// three where a turn must loop (loop_turns > 0: lanes closer than two radii,
// a Zamboni block too narrow for its jumps, spiral rings joined across a
// left-out leg).
TEST(Patterns, TurnsStayNearTheAreaFor8To75Metres) {
  for (double side : {8.0, 12.0, 16.0, 24.0, 37.0, 50.0, 75.0})
    for (const auto& [radius, spacing] : {std::pair{1.5, 2.77}, std::pair{5.0, 9.24}, std::pair{5.0, 2.77}})
      for (Pattern pattern : {Pattern::spiral, Pattern::zamboni, Pattern::lawnmower}) {
        PatternOptions o;
        o.area = {{0.0, 0.0}, {side, 1.5 * side}};
        o.spacing = spacing;
        o.turn_radius = radius;
        o.step = 0.25;
        o.start = Eigen::Vector2d(2.0, 3.0);
        const PlannedPath p = plan_pattern(pattern, o);
        const double bound = (p.loop_turns > 0 ? 3.0 : 1.0) * radius + 1e-6;
        for (const Waypoint& w : p.path) {
          ASSERT_GE(w.position.x(), o.area.min.x() - bound) << side << " " << radius << " " << static_cast<int>(pattern);
          ASSERT_LE(w.position.x(), o.area.max.x() + bound) << side << " " << radius << " " << static_cast<int>(pattern);
          ASSERT_GE(w.position.y(), o.area.min.y() - bound) << side << " " << radius << " " << static_cast<int>(pattern);
          ASSERT_LE(w.position.y(), o.area.max.y() + bound) << side << " " << radius << " " << static_cast<int>(pattern);
        }
      }
}
