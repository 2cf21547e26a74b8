#include "auvsurvey/planning/informed.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <sstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/path.hpp"

using namespace auvsurvey;
using namespace auvsurvey::planning;

namespace {

// Scans of z = f(x, y) over [x0, x1) x [y0, y1), one scan a 1 m tile from
// 2 m above it, every voxel column hit once.
void scan(map::OccupancyMap& m, const std::function<double(double, double)>& f, double x0, double y0, double x1,
          double y1, const map::SensorModel& model) {
  const double res = m.resolution();
  for (double ty = y0; ty < y1 - 1e-9; ty += 1.0)
    for (double tx = x0; tx < x1 - 1e-9; tx += 1.0) {
      std::vector<Eigen::Vector3d> pts;
      for (double y = ty + 0.5 * res; y < std::min(ty + 1.0, y1); y += res)
        for (double x = tx + 0.5 * res; x < std::min(tx + 1.0, x1); x += res) pts.emplace_back(x, y, f(x, y));
      m.insert_scan(pts, Eigen::Vector3d(tx + 0.5, ty + 0.5, 2.5), model);
    }
}

double sand(double, double) { return 0.05; }  // off the voxel boundaries
double reef(double x, double y) { return 0.3 * std::sin(6.0 * x) * std::cos(5.0 * y); }

// A 30 x 10 m site: sand, with a reef patch over x in [20, 28), all known from
// a sonar prior only.
map::OccupancyMap prior_site() {
  map::OccupancyMap m(0.1);
  scan(m, sand, 0.0, 0.0, 20.0, 10.0, map::SensorModel::sonar());
  scan(m, reef, 20.0, 0.0, 28.0, 10.0, map::SensorModel::sonar());
  scan(m, sand, 28.0, 0.0, 30.0, 10.0, map::SensorModel::sonar());
  return m;
}

InformedOptions site_options() {
  InformedOptions o;
  o.base.area = {{0.0, 0.0}, {30.0, 10.0}};
  o.base.rugosity_window_m = 1.0;
  o.base.turn_radius = 1.5;
  o.segment_m = 2.0;  // lanes from x = 1.5 to 28.5: segments [1.5, 3.5), [3.5, 5.5), ...
  return o;
}

std::string bytes(const Path& p) {
  std::ostringstream s;
  io::write_path(s, p);
  return s.str();
}

// The largest heading change turned in one direction without a break.
double longest_turn(const Path& p) {
  double longest = 0.0, run = 0.0;
  for (std::size_t k = 1; k < p.size(); ++k) {
    const double t = std::remainder(p[k].yaw - p[k - 1].yaw, 2.0 * M_PI);
    run = (std::abs(t) > 1e-9 && t * run >= 0.0) ? run + t : t;
    longest = std::max(longest, std::abs(run));
  }
  return longest;
}

}  // namespace

TEST(Informed, GoesStraightToTheRoughGroundThePriorShows) {
  const map::OccupancyMap m = prior_site();
  const InformedStep step = plan_informed(m, {2.0, 5.0, 0.0}, site_options());
  ASSERT_FALSE(step.done);
  ASSERT_GE(step.plan.size(), 4u);
  // The first segments are the reef's, although sand lies all around the vehicle.
  for (std::size_t k = 0; k < 4; ++k) {
    const LaneSegment& s = step.segments[step.plan[k].segment];
    EXPECT_GT(std::max(s.a.x(), s.b.x()), 20.0) << "segment " << k;
    EXPECT_LT(std::min(s.a.x(), s.b.x()), 28.0) << "segment " << k;
  }
  // The first update period heads there, and is cut at it.
  EXPECT_NEAR(step.path.back().s, 10.0, 1e-9);
  EXPECT_GT(step.path.back().position.x(), 10.0);
  // Reef segments are worth far more a metre than sand ones.
  double reef_value = 0.0, reef_m = 0.0, sand_value = 0.0, sand_m = 0.0;
  for (const LaneSegment& s : step.segments) {
    const double mid = 0.5 * (s.a.x() + s.b.x());
    if (mid > 21.0 && mid < 27.0) {
      reef_value += s.value_m2;
      reef_m += s.length();
    } else if (mid < 18.0) {
      sand_value += s.value_m2;
      sand_m += s.length();
    }
  }
  EXPECT_GT(reef_value / reef_m, 5.0 * sand_value / sand_m);
}

TEST(Informed, NoLoopsAndTurnsStayNearTheArea) {
  const InformedOptions o = site_options();
  const map::OccupancyMap m = prior_site();
  for (const VehiclePose pose : {VehiclePose{2.0, 5.0, 0.0}, VehiclePose{25.0, 1.0, M_PI}, VehiclePose{29.0, 9.0, 2.0}}) {
    const InformedStep step = plan_informed(m, pose, o);
    ASSERT_FALSE(step.whole.empty());
    EXPECT_LT(longest_turn(step.whole), 1.5 * M_PI + 1e-6);
    // Lanes end a turning radius in, and a turn swings at most two radii off
    // a lane: a turn stays within a radius of the area along the lanes.
    const double r = o.base.turn_radius, across = 2.0 * r - 0.5 * step.lane_spacing_m;
    for (const Waypoint& w : step.whole) {
      EXPECT_GE(w.position.x(), o.base.area.min.x() - r - 1e-6);
      EXPECT_LE(w.position.x(), o.base.area.max.x() + r + 1e-6);
      EXPECT_GE(w.position.y(), o.base.area.min.y() - across - 1e-6);
      EXPECT_LE(w.position.y(), o.base.area.max.y() + across + 1e-6);
    }
    // s is the path length.
    for (std::size_t k = 1; k < step.whole.size(); ++k)
      EXPECT_NEAR(step.whole[k].s - step.whole[k - 1].s,
                  (step.whole[k].position.head<2>() - step.whole[k - 1].position.head<2>()).norm(), 0.02);
    EXPECT_NEAR(step.whole.back().s, step.plan_length_m, 1e-9);
  }
}

TEST(Informed, DeterministicAndTwoOptNeverLengthensThePlan) {
  const map::OccupancyMap m = prior_site();
  InformedOptions o = site_options();
  const InformedStep a = plan_informed(m, {2.0, 5.0, 0.0}, o), b = plan_informed(m, {2.0, 5.0, 0.0}, o);
  EXPECT_EQ(bytes(a.whole), bytes(b.whole));
  o.two_opt_span_m = 0.0;
  const InformedStep greedy = plan_informed(m, {2.0, 5.0, 0.0}, o);
  EXPECT_EQ(greedy.two_opt_moves, 0u);
  EXPECT_EQ(greedy.plan.size(), a.plan.size());
  EXPECT_LE(a.plan_length_m, greedy.plan_length_m + 1e-9);
}

TEST(Informed, ObservedGroundIsNeverPlannedAgain) {
  map::OccupancyMap m = prior_site();
  scan(m, reef, 20.0, 0.0, 28.0, 10.0, map::SensorModel::camera());
  const InformedStep step = plan_informed(m, {2.0, 5.0, 0.0}, site_options());
  for (const PlannedSegment& p : step.plan) {
    const LaneSegment& s = step.segments[p.segment];
    EXPECT_GE(s.unobserved, 0.25);
    EXPECT_FALSE(s.a.x() >= 20.5 && s.b.x() <= 27.5) << "a segment inside the observed reef";
  }
  scan(m, sand, 0.0, 0.0, 20.0, 10.0, map::SensorModel::camera());
  scan(m, sand, 28.0, 0.0, 30.0, 10.0, map::SensorModel::camera());
  const InformedStep done = plan_informed(m, {2.0, 5.0, 0.0}, site_options());
  EXPECT_TRUE(done.done);
  EXPECT_TRUE(done.path.empty());
}

TEST(Informed, TheCameraOverrulesAWrongPrior) {
  // The camera has looked at the reef over x in [20, 26). A prior that
  // predicted a hundred times the rugosity excess the camera found at
  // [24, 26) (and the camera's own at [20, 24)) is wrong in that 8 m block
  // (from x = 24), relative to the block before it: the rest of the block is
  // worth less than it says.
  map::OccupancyMap m = prior_site();
  scan(m, reef, 20.0, 0.0, 26.0, 10.0, map::SensorModel::camera());
  const InformedOptions o = site_options();
  const PlanningMaps maps = planning_maps(m, o.base);
  std::vector<double> prior = maps.rugosity;
  for (std::size_t k = 0; k < prior.size(); ++k) {
    const double x = maps.lattice.x_of(k % maps.lattice.nx);
    if (x > 24.0 && x < 26.0 && std::isfinite(prior[k])) prior[k] = 1.0 + 100.0 * (prior[k] - 1.0);
  }
  const InformedStep plain = plan_informed(m, {2.0, 5.0, 0.0}, o);
  const InformedStep corrected = plan_informed(m, {2.0, 5.0, 0.0}, o, &prior);
  EXPECT_GT(corrected.corrected_blocks, 0u) << corrected.camera_to_prior;
  double plain_reef = 0.0, corrected_reef = 0.0;
  for (std::size_t s = 0; s < plain.segments.size(); ++s)
    if (plain.segments[s].a.x() >= 25.5 && plain.segments[s].b.x() <= 27.5) {
      plain_reef += plain.segments[s].value_m2;
      corrected_reef += corrected.segments[s].value_m2;
    }
  EXPECT_GT(plain_reef, 0.0);
  EXPECT_LT(corrected_reef, 0.5 * plain_reef);
  // The same prior as the map's: nothing to correct.
  const InformedStep agreeing = plan_informed(m, {2.0, 5.0, 0.0}, o, &maps.rugosity);
  double agreeing_reef = 0.0;
  for (std::size_t s = 0; s < plain.segments.size(); ++s)
    if (plain.segments[s].a.x() >= 25.5 && plain.segments[s].b.x() <= 27.5) agreeing_reef += agreeing.segments[s].value_m2;
  EXPECT_NEAR(agreeing_reef, plain_reef, 1e-9 * plain_reef);
}

TEST(Informed, WithoutAPriorItCoversNearestFirst) {
  const map::OccupancyMap empty(0.1);
  const InformedStep step = plan_informed(empty, {2.0, 1.0, 0.0}, site_options());
  ASSERT_FALSE(step.done);
  const LaneSegment& first = step.segments[step.plan.front().segment];
  EXPECT_EQ(first.lane, 0u);
  EXPECT_LT(step.plan.front().transit_m, 4.0);
}

TEST(Informed, ClearErrors) {
  const map::OccupancyMap m = prior_site();
  InformedOptions o = site_options();
  EXPECT_THROW(plan_informed(m, {40.0, 5.0, 0.0}, o), UsageError);
  // Where a turn swings out, a step plans from there.
  EXPECT_FALSE(plan_informed(m, {31.0, 5.0, 0.0}, o).done);
  o.segment_m = 0.0;
  EXPECT_THROW(plan_informed(m, {2.0, 5.0, 0.0}, o), UsageError);
  o = site_options();
  o.min_unobserved = 1.5;
  EXPECT_THROW(plan_informed(m, {2.0, 5.0, 0.0}, o), UsageError);
}
