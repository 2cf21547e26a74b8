// Planning on a map set (issue 28 item 4): the horizon's window, its growth
// where it holds no frontier, and the set's step, 2D maps and informed plan
// against the one map's.
#include "auvsurvey/planning/map_set_step.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <sstream>

#include "../scratch_dir.hpp"
#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/path.hpp"

using namespace auvsurvey;
using namespace auvsurvey::planning;
using auvsurvey::test_support::ScratchDirTest;

namespace {

// Scans of z = f(x, y) over [x0, x1) x [y0, y1), one a 1 m square from 2 m
// above it (as adaptive_test's add_surface).
void add_surface(map::OccupancyMap& m, const std::function<double(double, double)>& f, double x0, double y0,
                 double x1, double y1, const map::SensorModel& model) {
  const double res = m.resolution();
  for (double ty = y0; ty < y1 - 1e-9; ty += 1.0)
    for (double tx = x0; tx < x1 - 1e-9; tx += 1.0) {
      std::vector<Eigen::Vector3d> pts;
      double top = -1e9;
      for (double y = ty + 0.5 * res; y < std::min(ty + 1.0, y1); y += res)
        for (double x = tx + 0.5 * res; x < std::min(tx + 1.0, x1); x += res) {
          pts.emplace_back(x, y, f(x, y));
          top = std::max(top, f(x, y));
        }
      m.insert_scan(pts, Eigen::Vector3d(tx + 0.5, ty + 0.5, top + 2.0), model);
    }
}

double rough(double x, double y) { return 0.05 + 0.3 * std::sin(7.0 * x) * std::cos(5.0 * y); }

// A 30 x 8 m site at 0.1 m seen by the sonar, whose camera has seen x in
// [0, 20): the one frontier runs along x = 20.
map::OccupancyMap strip_site() {
  map::OccupancyMap m(0.1);
  add_surface(m, rough, 20.0, 0.0, 30.0, 8.0, map::SensorModel::sonar());
  add_surface(m, rough, 0.0, 0.0, 20.0, 8.0, map::SensorModel::camera());
  return m;
}

AdaptiveOptions options() {
  AdaptiveOptions o;
  o.area = {{0.0, 0.0}, {30.0, 8.0}};
  o.cell = 0.25;  // planning tiles of 6 m
  o.rugosity_window_m = 1.0;
  o.gain.stride = 32;
  o.turn_radius = 0.0;
  return o;
}

std::string bytes(const Path& p) {
  std::ostringstream s;
  io::write_path(s, p);
  return s.str();
}

bool same(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

void expect_same_maps(const PlanningMaps& a, const PlanningMaps& b) {
  ASSERT_EQ(a.lattice.size(), b.lattice.size());
  std::size_t differ = 0;
  for (std::size_t k = 0; k < a.lattice.size(); ++k)
    differ += a.state[k] != b.state[k] || !same(a.rugosity[k], b.rugosity[k]) || !same(a.top_z[k], b.top_z[k]);
  EXPECT_EQ(differ, 0u);
  EXPECT_EQ(a.highest_top_z, b.highest_top_z);
  EXPECT_EQ(a.any_surface, b.any_surface);
}

// The map cut into a set of tiles of `edge` metres.
map::MapSet write_set(const map::OccupancyMap& m, const std::string& dir, double edge) {
  map::MapSetIndex index;
  index.resolution = m.resolution();
  index.tile_edge = edge;
  index.margin = edge;
  index.frame = m.frame();
  const map::MapSet set = map::MapSet::create(dir, index);
  for (int ty = 0; ty * edge < 8.0; ++ty)
    for (int tx = 0; tx * edge < 30.0; ++tx) set.write_tile({tx, ty}, m);
  return set;
}

}  // namespace

TEST(StepWindow, WholePlanningTilesAroundTheVehicleInsideTheArea) {
  const Area area{{1.0, 2.0}, {31.0, 10.0}};
  auto expect_window = [&](double x, double y, double h, double x0, double y0, double x1, double y1) {
    const Area w = step_window(area, 0.25, x, y, h);
    EXPECT_EQ(w.min.x(), x0) << x << "," << y << " h " << h;
    EXPECT_EQ(w.min.y(), y0) << x << "," << y << " h " << h;
    EXPECT_EQ(w.max.x(), x1) << x << "," << y << " h " << h;
    EXPECT_EQ(w.max.y(), y1) << x << "," << y << " h " << h;
  };
  expect_window(10.0, 5.0, 0.0, 1.0, 2.0, 31.0, 10.0);  // no horizon: the area
  expect_window(10.0, 5.0, 1.0, 7.0, 2.0, 13.0, 8.0);   // tiles of 6 m from the area's corner
  expect_window(13.0, 8.0, 0.5, 7.0, 2.0, 19.0, 10.0);  // on a tile corner: the tiles on both sides
  expect_window(31.0, 10.0, 0.5, 25.0, 8.0, 31.0, 10.0);  // the far corner, the last tiles cut by the area
  expect_window(10.0, 5.0, 100.0, 1.0, 2.0, 31.0, 10.0);
}

TEST(ReplanWithin, AWindowWithoutFrontierDoublesUntilOneHolds) {
  const map::OccupancyMap m = strip_site();
  const AdaptiveOptions o = options();
  const VehiclePose pose{2.0, 4.0, 0.0};
  HorizonReport report;
  const ReplanStep step = replan_within(m, pose, Method::fb, o, 1.0, &report);
  ASSERT_FALSE(step.done);
  EXPECT_GT(report.tries, 1u);
  // The frontier lies 18 m away: 1, 2, 4 m give the first 6 m tile, 8 and 16
  // m two and three tiles, all observed; 32 m the whole area.
  EXPECT_EQ(report.tries, 6u);
  EXPECT_EQ(report.window.max.x(), 30.0);
  EXPECT_EQ(report.horizon_m, 32.0);
  EXPECT_EQ(bytes(step.path), bytes(replan(m, pose, Method::fb, AdaptiveOptions(o)).path)) << "same frontier";
  // A vehicle at the frontier plans within its first window.
  const ReplanStep near = replan_within(m, VehiclePose{19.0, 4.0, 0.0}, Method::fb, o, 1.0, &report);
  EXPECT_FALSE(near.done);
  EXPECT_EQ(report.tries, 1u);
  EXPECT_EQ(report.window.min.x(), 18.0);
  EXPECT_EQ(report.window.max.x(), 24.0);
  EXPECT_THROW(replan_within(m, pose, Method::fb, o, 0.1), UsageError);  // under a planning cell
  EXPECT_THROW(replan_within(m, pose, Method::fb, o, -1.0), UsageError);
}

class MapSetStep : public ScratchDirTest {};

TEST_F(MapSetStep, EqualsTheOneMapsStepReadingFewerTiles) {
  const map::OccupancyMap m = strip_site();
  for (const double edge : {1.6, 3.2}) {
    const map::MapSet set = write_set(m, path("set" + std::to_string(int(edge * 10))), edge);
    AdaptiveOptions o = options();
    expect_same_maps(planning_maps(set, o), planning_maps(m, o));
    for (const Method method : {Method::proposed, Method::fb})
      for (const auto gain : {metrics::GainMethod::footprint, metrics::GainMethod::exact})
        for (const double h : {0.0, 1.0}) {
          o.gain.method = gain;
          o.gain.max_range = 4.0;
          // At the frontier, on a corner of the set's tiles (and of the planning tiles at 6 m).
          const VehiclePose pose{19.2, 3.2, 0.3};
          HorizonReport one, tiled;
          const ReplanStep a = replan_within(m, pose, method, o, h, &one);
          const ReplanStep b = replan_within(set, pose, method, o, h, &tiled);
          EXPECT_EQ(bytes(a.path), bytes(b.path)) << "edge " << edge << " horizon " << h;
          ASSERT_FALSE(b.path.empty());
          EXPECT_EQ(one.window.min, tiled.window.min);
          const std::size_t all = set.tiles().size();
          if (h == 1.0) EXPECT_LT(tiled.tiles_read, method == Method::fb ? all / 2 : all) << "edge " << edge;
          if (h == 0.0) EXPECT_EQ(tiled.tiles_read, all);
        }
  }
}

TEST_F(MapSetStep, InformedPlansTheOneMapsPlanFromBlocksOfTiles) {
  const map::OccupancyMap m = strip_site();
  const map::MapSet set = write_set(m, path("set"), 1.6);
  InformedOptions o;
  o.base = options();
  o.base.turn_radius = 1.0;
  const VehiclePose pose{19.2, 3.2, 0.0};
  const std::vector<double> prior = prior_rugosity(m, o);
  EXPECT_EQ(prior_rugosity(set, o).size(), prior.size());
  std::size_t reads = 0;
  const InformedStep a = plan_informed(m, pose, o, &prior);
  const InformedStep b = plan_informed(set, pose, o, &prior, &reads);
  ASSERT_FALSE(a.whole.empty());
  EXPECT_EQ(bytes(a.whole), bytes(b.whole));
  EXPECT_GE(reads, set.tiles().size());
}

TEST_F(MapSetStep, MissingTilesAreUnknownGroundAndAnAreaOffTheSetIsAnError) {
  const map::OccupancyMap m = strip_site();
  const map::MapSet set = write_set(m, path("set"), 3.2);
  std::filesystem::remove(set.tile_path({7, 1}));
  const Area box{{21.0, 3.0}, {25.0, 6.0}};
  std::size_t reads = 0;
  const map::OccupancyMap local = read_area(set, box, &reads);
  EXPECT_EQ(reads, 3u);  // of the 4 tiles the box touches
  EXPECT_FALSE(local.empty());
  AdaptiveOptions o = options();
  o.area = {{40.0, 0.0}, {50.0, 8.0}};
  EXPECT_THROW(replan_within(set, VehiclePose{45.0, 4.0, 0.0}, Method::fb, o, 2.0), Error);
}
