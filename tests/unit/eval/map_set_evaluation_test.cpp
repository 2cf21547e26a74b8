// Issue 28 item 3: a map set's evaluation runs tile by tile and combines the
// tiles' faces, samples and windows into the one map's result, field for
// field and bit for bit: with and without ICP, over an area that cuts tiles,
// with --observed-only and --whole-mesh, at tiles of 16 and 32 columns.
#include <gtest/gtest.h>

#include <memory>
#include <optional>
#include <string>

#include "../map/scans.hpp"
#include "../scratch_dir.hpp"
#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/warning.hpp"
#include "auvsurvey/eval/evaluate.hpp"
#include "auvsurvey/io/polygon.hpp"
#include "auvsurvey/map/insert.hpp"
#include "auvsurvey/map/map_set.hpp"
#include "synthetic.hpp"

using namespace auvsurvey;
using auvsurvey::test_support::ScratchDirTest;

namespace {

std::vector<map::Scan> site_scans() {
  std::vector<map::Scan> scans;
  for (const double y : {1.5, 3.5})
    for (double x = 0.3; x < 6.0; x += 0.1) {
      const auto ping = synthetic::multibeam_ping(x, y, 3.0, 400);
      scans.push_back({ping.origin, ping.points, {}, map::SensorModel::sonar(), 0.0});
    }
  return scans;
}

void expect_same_stats(const eval::DistanceStats& a, const eval::DistanceStats& b, const std::string& what) {
  EXPECT_EQ(a.samples, b.samples) << what;
  EXPECT_EQ(a.mean, b.mean) << what;
  EXPECT_EQ(a.rms, b.rms) << what;
  EXPECT_EQ(a.max, b.max) << what;
  EXPECT_EQ(a.stddev, b.stddev) << what;
}

// Equal, NaN equal to NaN.
bool same(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

void expect_same(const eval::EvaluationResult& one, const eval::EvaluationResult& set, const std::string& what) {
  EXPECT_EQ(one.input_points, set.input_points) << what;
  EXPECT_EQ(one.recon_vertices, set.recon_vertices) << what;
  EXPECT_EQ(one.recon_faces, set.recon_faces) << what;
  EXPECT_EQ(one.recon_area_m2, set.recon_area_m2) << what;
  EXPECT_EQ(one.outside_area_m2, set.outside_area_m2) << what;
  ASSERT_EQ(one.icp.has_value(), set.icp.has_value()) << what;
  if (one.icp) EXPECT_TRUE(one.icp->transform.matrix() == set.icp->transform.matrix()) << what;
  expect_same_stats(one.to_truth, set.to_truth, what + ", to truth");
  expect_same_stats(one.from_truth, set.from_truth, what + ", from truth");
  EXPECT_EQ(one.hausdorff, set.hausdorff) << what;
  ASSERT_EQ(one.rugosity.size(), set.rugosity.size()) << what;
  for (std::size_t k = 0; k < one.rugosity.size(); ++k) {
    EXPECT_EQ(one.rugosity[k].windows, set.rugosity[k].windows) << what;
    EXPECT_TRUE(same(one.rugosity[k].mse, set.rugosity[k].mse)) << what;
    EXPECT_TRUE(same(one.rugosity[k].site_mse, set.rugosity[k].site_mse)) << what;
  }
  ASSERT_EQ(one.samples.size(), set.samples.size()) << what;
  std::size_t differ = 0;
  for (std::size_t i = 0; i < one.samples.size(); ++i)
    differ += one.samples[i].point != set.samples[i].point || one.samples[i].distance != set.samples[i].distance;
  EXPECT_EQ(differ, 0u) << what;
  ASSERT_EQ(one.windows.size(), set.windows.size()) << what;
  differ = 0;
  for (std::size_t i = 0; i < one.windows.size(); ++i)
    differ += !same(one.windows[i].estimate.rugosity, set.windows[i].estimate.rugosity) ||
              one.windows[i].estimate.surface_area != set.windows[i].estimate.surface_area;
  EXPECT_EQ(differ, 0u) << what;
}

// The scans in one map, as the set's tiles put together would be.
map::OccupancyMap one_map(const std::vector<map::Scan>& scans) {
  map::OccupancyMap one(0.1);
  for (const auto& s : scans) map::apply_scan(one, s);
  return one;
}

// The truth under site_scans(), a little below the survey, so that ICP has
// something to move.
io::TriangleMesh site_truth() {
  return eval::synthetic::grid_mesh(-0.5, -0.5, 70, 60, 0.1,
                                    [](double x, double y) { return synthetic::seafloor(x, y) - 0.03; });
}

class MapSetEvaluation : public ScratchDirTest {
 protected:
  // A new set of `edge` m tiles (margin as large) in `name`, from the scans.
  map::MapSet tiled(const std::string& name, double edge, const std::vector<map::Scan>& scans) {
    map::MapSetIndex index;
    index.resolution = 0.1;
    index.tile_edge = edge;
    index.margin = edge;
    const map::MapSet set = map::MapSet::create(path(name), index);
    map::TiledInserter inserter(set, false);
    for (const auto& s : scans) inserter.add(s, "scan");
    inserter.finish();
    return set;
  }
};

}  // namespace

TEST_F(MapSetEvaluation, EqualsTheOneMapsFieldForField) {
  const auto scans = site_scans();
  const map::OccupancyMap one = one_map(scans);
  const io::TriangleMesh truth = site_truth();
  struct Case {
    std::string name;
    eval::EvaluationOptions options;
  };
  std::vector<Case> cases(4);
  for (auto& c : cases) {
    c.options.samples = 4000;
    c.options.window_sizes = {0.4, 1.0, 3.2};
    c.options.keep_samples = c.options.keep_windows = true;
  }
  cases[0].name = "icp";
  cases[1].name = "no icp, area";
  cases[1].options.icp = false;
  cases[1].options.area = Area{{0.73, 1.02}, {4.37, 3.55}};
  cases[2].name = "observed only";
  cases[2].options.icp = false;
  cases[2].options.observed_only = true;
  cases[3].name = "whole mesh, icp";
  cases[3].options.whole_mesh = true;
  cases[3].options.seed = 5;
  for (const double edge : {1.6, 3.2}) {
    const map::MapSet set = tiled("set-" + std::to_string(static_cast<int>(edge * 10)), edge, scans);
    ASSERT_GE(set.tiles().size(), 4u);
    for (const auto top : {metrics::TopSurface::voxel, metrics::TopSurface::subvoxel})
      for (const auto& c : cases) {
        const std::string what = c.name + ", edge " + std::to_string(edge) +
                                 (top == metrics::TopSurface::voxel ? ", voxel" : ", subvoxel");
        const auto expected = eval::evaluate(eval::surface_points(one, c.options.area, top), 0.1, truth, c.options);
        const auto got = eval::evaluate_map_set(set, top, 0.5, truth, c.options);
        EXPECT_GT(expected.recon_faces, 400u) << what;
        EXPECT_GT(expected.to_truth.samples, 1000u) << what;
        expect_same(expected, got, what);
      }
  }
}

// Far points are left out with the one map's warning: the same count and
// the same first point, in the one map's order, not the tiles'.
TEST_F(MapSetEvaluation, WarnsOfFarPointsAsTheOneMap) {
  auto scans = site_scans();
  // Three glitches 40 m up, in tiles (2, 0), (3, 0) and (0, 1) of 1.6 m: the
  // tiles' order meets (3.55, 0.35) first, the one map's sub-voxel top
  // (row by row) (5.05, 0.15), its voxel top (the octree's Z order, where
  // tile (0, 1) comes before (2, 0)) (0.35, 1.95).
  for (const Eigen::Vector3d p :
       {Eigen::Vector3d(3.55, 0.35, 40.0), Eigen::Vector3d(5.05, 0.15, 40.0), Eigen::Vector3d(0.35, 1.95, 40.0)})
    scans.push_back({p + Eigen::Vector3d(0, 0, 1), {p}, {}, map::SensorModel::camera(), 0.0});
  const map::OccupancyMap one = one_map(scans);
  const io::TriangleMesh truth = site_truth();
  const map::MapSet set = tiled("set", 1.6, scans);
  eval::EvaluationOptions options;
  options.icp = false;
  options.samples = 2000;
  options.window_sizes = {1.0};
  for (const auto top : {metrics::TopSurface::voxel, metrics::TopSurface::subvoxel}) {
    std::vector<std::string> warnings;
    const auto previous = set_warning_handler([&](const std::string& m) { warnings.push_back(m); });
    const auto got = eval::evaluate_map_set(set, top, 0.5, truth, options);
    ASSERT_EQ(warnings.size(), 1u);
    const std::string first = top == metrics::TopSurface::voxel ? "the first at 0.35, 1.95, 40" : "the first at 5.05, 0.15, 40";
    EXPECT_NE(warnings[0].find(first), std::string::npos) << warnings[0];
    // warn() hands a message out once: the one map's is dropped when it is the set's.
    const auto expected = eval::evaluate(eval::surface_points(one, std::nullopt, top), 0.1, truth, options);
    set_warning_handler(previous);
    EXPECT_EQ(warnings.size(), 1u) << warnings.back();
    EXPECT_EQ(expected.far_points, 3u);
    EXPECT_EQ(got.far_points, 3u);
    EXPECT_EQ(expected.to_truth.mean, got.to_truth.mean);
  }
}

// A truth with a base triangle under the whole site (over 300 buckets of
// the 1.6 m tiles, kept out of them) and most of its samples on that base,
// far from the survey (found in rings of tiles): still the one map's result.
TEST_F(MapSetEvaluation, EqualsTheOneMapWithAWideBaseFace) {
  const auto scans = site_scans();
  const map::OccupancyMap one = one_map(scans);
  io::TriangleMesh truth = site_truth();
  const int base = static_cast<int>(truth.vertices.size());
  truth.vertices.insert(truth.vertices.end(), {{-10.0, -10.0, -3.0}, {20.0, -10.0, -3.0}, {5.0, 20.0, -3.0}});
  truth.faces.insert(truth.faces.begin() + static_cast<std::ptrdiff_t>(truth.faces.size() / 2),
                     Eigen::Vector3i(base, base + 1, base + 2));
  eval::EvaluationOptions options;
  options.icp = false;
  options.samples = 3000;
  options.window_sizes = {1.0};
  options.keep_samples = options.keep_windows = true;
  const map::MapSet set = tiled("set", 1.6, scans);
  const auto top = metrics::TopSurface::subvoxel;
  const auto expected = eval::evaluate(eval::surface_points(one, std::nullopt, top), 0.1, truth, options);
  const auto got = eval::evaluate_map_set(set, top, 0.5, truth, options);
  EXPECT_GT(expected.from_truth.max, 2.0);
  expect_same(expected, got, "wide base face");
}

// The windows are held a row of tiles at a time, not the site: with the
// limit on windows held (options.max_windows) lowered below the site's grid,
// the one map refuses, and the set still gives the one map's result (at the
// usual limit) bit for bit, window for window, kept or handed to a sink;
// only a band past the limit is refused.
TEST_F(MapSetEvaluation, HoldsARowOfTilesOfWindowsNotTheSite) {
  const auto scans = site_scans();
  const map::OccupancyMap one = one_map(scans);
  const io::TriangleMesh truth = site_truth();
  const map::MapSet set = tiled("set", 1.6, scans);
  eval::EvaluationOptions options;
  options.icp = false;
  options.samples = 2000;
  // 17 x 15 windows of 0.4 m over the truth's 7 x 6 m; a row of 1.6 m tiles
  // holds at most 4 rows of them, 68 windows. The sonar's height field
  // covers about half of each.
  options.window_sizes = {0.4, 1.0};
  options.min_coverage = 0.3;
  options.keep_windows = true;
  io::PolygonArea l_shape;
  l_shape.polygons.push_back({{{0.2, 0.3}, {6, 0.3}, {6, 2.2}, {2.5, 2.2}, {2.5, 5}, {0.2, 5}}, {}});
  l_shape.min = {0.2, 0.3};
  l_shape.max = {6, 5};
  for (const bool polygon : {false, true}) {
    options.polygon = polygon ? std::make_shared<const io::PolygonArea>(l_shape) : nullptr;
    const std::string what = polygon ? "polygon" : "site";
    options.max_windows = eval::kMaxWindows;
    const auto top = metrics::TopSurface::subvoxel;
    const auto points = eval::surface_points(one, std::nullopt, top);
    const auto expected = eval::evaluate(points, 0.1, truth, options);
    ASSERT_EQ(expected.rugosity.size(), 2u);
    EXPECT_GT(expected.rugosity[0].windows, 40u) << what;
    options.max_windows = 100;
    EXPECT_THROW(eval::evaluate(points, 0.1, truth, options), Error) << what;
    expect_same(expected, eval::evaluate_map_set(set, top, 0.5, truth, options), what);
    // Handed on instead (the second size's spilled meanwhile): the same
    // windows in the same order, none kept.
    std::vector<eval::WindowPair> handed;
    options.window_sink = [&](const eval::WindowPair& w) { handed.push_back(w); };
    const auto sunk = eval::evaluate_map_set(set, top, 0.5, truth, options);
    options.window_sink = nullptr;
    EXPECT_TRUE(sunk.windows.empty()) << what;
    EXPECT_EQ(sunk.rugosity[1].mse, expected.rugosity[1].mse) << what;
    ASSERT_EQ(handed.size(), expected.windows.size()) << what;
    std::size_t differ = 0;
    for (std::size_t i = 0; i < handed.size(); ++i) {
      const auto& a = handed[i];
      const auto& b = expected.windows[i];
      differ += a.truth.size != b.truth.size || a.truth.column != b.truth.column || a.truth.row != b.truth.row ||
                a.truth.center != b.truth.center || !same(a.estimate.rugosity, b.estimate.rugosity) ||
                !same(a.estimate.xy_rugosity, b.estimate.xy_rugosity) ||
                a.estimate.surface_area != b.estimate.surface_area || a.estimate.coverage != b.estimate.coverage ||
                !same(a.truth.rugosity, b.truth.rugosity) || a.truth.coverage != b.truth.coverage;
    }
    EXPECT_EQ(differ, 0u) << what;
    EXPECT_GT(handed.back().truth.size, handed.front().truth.size) << what;
    options.max_windows = 60;
    EXPECT_THROW(eval::evaluate_map_set(set, top, 0.5, truth, options), Error) << what;
  }
}

// A site of more windows than one map may hold (2^21), evaluated as a set:
// 10600 x 200 windows of 1 cm over a flat strip 106 m long, every one of
// them counted, flat in both surfaces.
TEST_F(MapSetEvaluation, EvaluatesMoreWindowsThanOneMapHolds) {
  std::vector<map::Scan> scans;
  for (double x = 0.05; x < 106.0; x += 0.1) {
    map::Scan scan{{x, 1.0, 1.0}, {}, {}, map::SensorModel::sonar(), 0.0};
    for (double y = 0.05; y < 2.0; y += 0.1) scan.points.emplace_back(x, y, 0.0);
    scans.push_back(scan);
  }
  const map::MapSet set = tiled("set", 1.6, scans);
  const io::TriangleMesh truth =
      eval::synthetic::grid_mesh(0.0, 0.0, 1060, 20, 0.1, [](double, double) { return 0.0; });
  eval::EvaluationOptions options;
  options.icp = false;
  options.samples = 2000;
  options.window_sizes = {0.01};
  const Area area{{0.0, 0.0}, {106.0, 2.0}};
  EXPECT_THROW(eval::window_grid(area, 0.01), Error);
  const auto got = eval::evaluate_map_set(set, metrics::TopSurface::voxel, 0.5, truth, options);
  ASSERT_EQ(got.rugosity.size(), 1u);
  EXPECT_EQ(got.rugosity[0].site_windows, 10600u * 200u);
  EXPECT_GT(got.rugosity[0].site_windows, std::size_t{1} << 21);
  EXPECT_GT(got.rugosity[0].windows, std::size_t{1} << 20);
  EXPECT_LT(got.rugosity[0].mse, 1e-20);
  EXPECT_LT(got.rugosity[0].site_mse, 1e-20);
  EXPECT_NEAR(got.rugosity[0].truth_mean, 1.0, 1e-12);
}

TEST_F(MapSetEvaluation, RefusesPoisson) {
  map::MapSetIndex index;
  const map::MapSet set = map::MapSet::create(path("set"), index);
  eval::EvaluationOptions options;
  options.reconstruction.method = eval::ReconstructionMethod::poisson;
  EXPECT_FALSE(eval::tile_local(options));
  const io::TriangleMesh truth = eval::synthetic::grid_mesh(0, 0, 4, 4, 0.5, [](double, double) { return 0.0; });
  EXPECT_THROW(eval::evaluate_map_set(set, metrics::TopSurface::voxel, 0.5, truth, options), UsageError);
}

// A range of the window grid is the whole grid's windows there, bit for bit.
TEST(WindowRange, IsTheWholeGridsWindows) {
  const io::TriangleMesh mesh = eval::synthetic::grid_mesh(0.0, 0.0, 37, 29, 0.13, eval::synthetic::seafloor);
  const Area area{{0.05, 0.11}, {4.6, 3.7}};
  const auto whole = eval::window_rugosity(mesh, area, 0.5);
  const eval::WindowRange grid = eval::window_grid(area, 0.5);
  ASSERT_EQ(whole.size(), grid.c1 * grid.r1);
  const eval::WindowRange part{2, 7, 1, 5};
  const auto got = eval::window_rugosity(mesh, area, 0.5, part);
  ASSERT_EQ(got.size(), 20u);
  std::size_t w = 0;
  for (std::size_t r = part.r0; r < part.r1; ++r)
    for (std::size_t c = part.c0; c < part.c1; ++c, ++w) {
      const auto& e = whole[r * grid.c1 + c];
      EXPECT_EQ(got[w].column, c);
      EXPECT_EQ(got[w].row, r);
      EXPECT_EQ(got[w].surface_area, e.surface_area);
      EXPECT_EQ(got[w].rugosity, e.rugosity);
      EXPECT_EQ(got[w].center, e.center);
    }
}
