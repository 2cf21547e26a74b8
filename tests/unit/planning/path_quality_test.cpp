#include "auvsurvey/planning/path_quality.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "auvsurvey/planning/patterns.hpp"

using namespace auvsurvey;
using namespace auvsurvey::planning;

namespace {

// Appends an arc of `turn` radians (positive: left) of radius r, sampled every
// `step` metres, to a path that holds its first waypoint.
void arc(Path& path, double r, double turn, double step = 0.25) {
  const Waypoint start = path.back();
  const double side = turn >= 0.0 ? 1.0 : -1.0;
  const Eigen::Vector2d centre =
      start.position.head<2>() + side * r * Eigen::Vector2d(-std::sin(start.yaw), std::cos(start.yaw));
  const auto n = static_cast<int>(std::ceil(std::abs(turn) * r / step));
  for (int k = 1; k <= n; ++k) {
    const double yaw = start.yaw + turn * k / n;
    Waypoint w;
    w.position.head<2>() = centre - side * r * Eigen::Vector2d(-std::sin(yaw), std::cos(yaw));
    w.yaw = std::remainder(yaw, 2.0 * M_PI);
    w.s = start.s + std::abs(turn) * r * k / n;
    path.push_back(w);
  }
}

void straight(Path& path, double length, double step = 0.25) {
  const Waypoint start = path.back();
  const auto n = static_cast<int>(std::ceil(length / step));
  for (int k = 1; k <= n; ++k) {
    Waypoint w = start;
    w.position.head<2>() += length * k / n * Eigen::Vector2d(std::cos(start.yaw), std::sin(start.yaw));
    w.s = start.s + length * k / n;
    path.push_back(w);
  }
}

Path from_origin() { return Path{Waypoint{}}; }

// 40 m east, a lane 6 m north and 30 m back west, then turned south: on
// south, the path crosses its first lane some 80 m after it.
Path lanes_back(double r) {
  Path p = from_origin();
  straight(p, 40.0);
  arc(p, r, M_PI / 2.0);
  straight(p, 6.0);
  arc(p, r, M_PI / 2.0);
  straight(p, 30.0);
  arc(p, r, M_PI / 2.0);
  return p;
}

}  // namespace

TEST(ShortLoops, ATeardropCountsButTurnsThatDoNotCrossDoNot) {
  const double r = 1.5;
  // In along y = 0, three quarters of a circle left, out south across the way in.
  Path teardrop = from_origin();
  straight(teardrop, 5.0);
  arc(teardrop, r, 1.5 * M_PI);
  straight(teardrop, 5.0);
  EXPECT_EQ(short_loops(teardrop, r), 1u);
  // Two of them, 40 m apart: counted apart.
  Path two = teardrop;
  straight(two, 40.0);
  arc(two, r, -1.5 * M_PI);
  two.back().yaw = std::remainder(two.back().yaw, 2.0 * M_PI);
  straight(two, 5.0);
  EXPECT_EQ(short_loops(two, r), 2u);
  // The same crossing with 40 m between the passes: a transit, no loop.
  Path transit = lanes_back(r);
  straight(transit, 10.0);
  EXPECT_EQ(short_loops(transit, r), 0u);
  // A U-turn back and forth (a lawnmower's) and two half turns one way with a
  // lane between (a Zamboni's) never cross their track.
  Path weave = from_origin();
  for (int k = 0; k < 4; ++k) {
    arc(weave, r, k % 2 ? -M_PI : M_PI);
    straight(weave, 1.0);
  }
  EXPECT_EQ(short_loops(weave, r), 0u);
  Path racetrack = from_origin();
  arc(racetrack, r, M_PI);
  straight(racetrack, 3.0);
  arc(racetrack, r, M_PI);
  EXPECT_EQ(short_loops(racetrack, r), 0u);
  EXPECT_EQ(short_loops(teardrop, 0.0), 0u);
  EXPECT_EQ(short_loops(Path{}, r), 0u);
}

// Where lanes lie closer than 2 R a turn between them must loop (patterns.hpp:
// PlannedPath::loop_turns); every other turn of a pattern keeps off its track.
TEST(ShortLoops, StaticPatternsLoopOnlyInTheirLoopTurnsFor8To75Metres) {
  for (double side : {8.0, 12.0, 16.0, 24.0, 37.0, 50.0, 75.0})
    for (const auto& [radius, spacing] : {std::pair{1.5, 2.77}, std::pair{5.0, 9.24}})
      for (Pattern pattern : {Pattern::spiral, Pattern::zamboni, Pattern::lawnmower}) {
        PatternOptions o;
        o.area = {{0.0, 0.0}, {side, 1.5 * side}};
        o.spacing = spacing;
        o.turn_radius = radius;
        o.step = 0.25;
        o.start = Eigen::Vector2d(2.0, 3.0);
        const PlannedPath p = plan_pattern(pattern, o);
        EXPECT_LE(short_loops(p.path, radius), p.loop_turns)
            << side << " m, R " << radius << ", spacing " << spacing << ", pattern " << static_cast<int>(pattern);
      }
}

// A step's path against the track flown before it: a loop is one that its
// own segments close, with the track's tail or among themselves; loops the
// track holds alone, and crossings of track farther back than 6 pi R, are not.
TEST(ClosesLoop, TheStepsOwnCrossingsWithTheRecentTrackCount) {
  const double r = 1.5;
  // The track turns right 210 degrees; a step that turns right on another
  // 210 degrees (a metre on) flies round over it, one that goes on straight
  // does not.
  Path track = from_origin();
  straight(track, 5.0);
  arc(track, r, -210.0 * M_PI / 180.0);
  auto step_from = [&](const Path& t) {
    Waypoint w = t.back();
    w.s = 0.0;
    return Path{w};
  };
  Path round = step_from(track);
  straight(round, 1.0);
  arc(round, r, -210.0 * M_PI / 180.0);
  straight(round, 3.0);
  EXPECT_TRUE(closes_loop(track, round, r));
  EXPECT_EQ(short_loops(round, r), 0u);  // the step alone loops nowhere
  Path on = step_from(track);
  straight(on, 10.0);
  EXPECT_FALSE(closes_loop(track, on, r));
  // Without the track, the same step is loop free; a step whose own path is
  // a teardrop loops with any track, the empty one included.
  EXPECT_FALSE(closes_loop(Path{}, round, r));
  Path teardrop = step_from(track);
  straight(teardrop, 2.0);
  arc(teardrop, r, 1.5 * M_PI);
  straight(teardrop, 5.0);
  EXPECT_TRUE(closes_loop(track, teardrop, r));
  EXPECT_TRUE(closes_loop(Path{}, teardrop, r));
  // The track's own loop is not the step's.
  Path looped = from_origin();
  straight(looped, 5.0);
  arc(looped, r, 1.5 * M_PI);
  straight(looped, 5.0);
  ASSERT_EQ(short_loops(looped, r), 1u);
  Path away = step_from(looped);
  straight(away, 5.0);
  EXPECT_FALSE(closes_loop(looped, away, r));
  // Crossing the track 40 m back along it is a transit.
  const Path lane = lanes_back(r);
  Path across = step_from(lane);
  straight(across, 10.0);
  EXPECT_FALSE(closes_loop(lane, across, r));
  EXPECT_FALSE(closes_loop(track, round, 0.0));
}
