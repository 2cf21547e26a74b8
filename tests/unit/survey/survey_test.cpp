// The survey stage: path following, the pattern planner, the tiled score
// (seams and incremental rebuilds) and the closed loop.
#include <gtest/gtest.h>

#include <cmath>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/pose.hpp"
#include "auvsurvey/eval/geometry.hpp"
#include "auvsurvey/map/insert.hpp"
#include "auvsurvey/sensors/stereo.hpp"
#include "auvsurvey/sim/camera_sim.hpp"
#include "auvsurvey/survey/path_following.hpp"
#include "auvsurvey/survey/survey.hpp"
#include "auvsurvey/terrain/synthetic.hpp"

#include "../synthetic_terrain.hpp"

using namespace auvsurvey;

namespace {

Path straight(double length, double step) {
  Path p;
  for (double s = 0.0; s <= length + 1e-9; s += step) {
    Waypoint w;
    w.position = Eigen::Vector3d(s, 0.0, 0.0);
    w.s = s;
    p.push_back(w);
  }
  return p;
}

const terrain::Terrain& reef() {
  static const terrain::Terrain t = unit::small_terrain({terrain::SeafloorKind::even, 8.0, 0.05, 0.05, 0.05, 3});
  return t;
}

// A map of the reef as a downward camera sees it on a grid of views.
map::OccupancyMap camera_map(double x0, double x1) {
  sim::CameraSimOptions co;
  const sim::CameraSimulator simulator(reef(), co);
  sim::FastCloudOptions fo;
  fo.pixel_step = 6;
  map::OccupancyMap m(0.1);
  map::InsertReport report;
  std::size_t view = 0;
  for (double x = x0; x <= x1 + 1e-9; x += 2.0)
    for (double y = 1.0; y <= 7.0; y += 2.0) {
      const Pose pose = downward_camera_pose(Eigen::Vector3d(x, y, reef().height_at(x, y) + 3.0), M_PI / 2);
      map::insert_cloud(m, sensors::voxel_downsample(simulator.fast_cloud(pose, view++, fo), 0.05, "view"), "view", {},
                        report);
    }
  return m;
}

survey::ScoreOptions score_options(double tile, double margin) {
  survey::ScoreOptions o;
  o.evaluation.area = Area{{0.0, 0.0}, {8.0, 8.0}};
  o.evaluation.icp = false;
  o.evaluation.samples = 20000;
  o.evaluation.window_sizes = {1.0, 2.0};
  o.tile_m = tile;
  o.margin_m = margin;
  return o;
}

double column(const survey::TiledScorer& scorer, const survey::Score& score, const std::string& name) {
  const auto header = scorer.summary_header();
  const auto values = scorer.summary_values(score);
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return values[i].empty() ? std::nan("") : std::stod(values[i]);
  ADD_FAILURE() << "no column " << name;
  return std::nan("");
}

}  // namespace

TEST(PathFollowing, InterpolatesAndRebases) {
  const Path p = straight(10.0, 2.0);
  EXPECT_NEAR(survey::waypoint_at(p, 3.0).position.x(), 3.0, 1e-12);
  EXPECT_NEAR(survey::waypoint_at(p, 99.0).position.x(), 10.0, 1e-12);
  const Path piece = survey::sub_path(p, 3.0, 7.0);
  ASSERT_EQ(piece.size(), 4u);  // 3, 4, 6, 7
  EXPECT_NEAR(piece.front().position.x(), 3.0, 1e-12);
  EXPECT_NEAR(piece.back().position.x(), 7.0, 1e-12);
  EXPECT_NEAR(piece.front().s, 0.0, 1e-12);
  EXPECT_NEAR(piece.back().s, 4.0, 1e-12);
}

TEST(PatternPlanner, ChunksThePatternByUpdatePeriod) {
  survey::PlannerOptions o;
  o.area = {{0.0, 0.0}, {12.0, 12.0}};
  o.lane_spacing = 3.0;
  o.update_period_m = 10.0;
  auto planner = survey::make_planner(survey::Method::lawnmower, o, {{0.0, 0.0}, M_PI / 2});
  const map::OccupancyMap empty(0.1);
  double total = 0.0;
  Eigen::Vector2d end(0.0, 0.0);
  int steps = 0;
  for (;; ++steps) {
    ASSERT_LT(steps, 1000);
    const survey::PlanStep step = planner->next(empty, {end, 0.0}, {});
    if (step.done) break;
    ASSERT_GE(step.path.size(), 2u);
    EXPECT_LE(step.path.back().s, 10.0 + 1e-9);
    // Pieces join: each starts where the last ended.
    EXPECT_LT((step.path.front().position.head<2>() - end).norm(), 1e-9);
    end = step.path.back().position.head<2>();
    total += step.path.back().s;
  }
  planning::PatternOptions po;
  po.area = o.area;
  po.spacing = 3.0;
  po.turn_radius = o.turn_radius;
  po.step = o.step;
  const double pattern = planning::plan_pattern(planning::Pattern::lawnmower, po).length();
  EXPECT_GT(total, pattern);  // the transit from the start comes first
  EXPECT_LT(total, pattern + 20.0);
}

TEST(PatternPlanner, EveryMethodPlans) {
  survey::PlannerOptions o;
  o.area = {{0.0, 0.0}, {12.0, 12.0}};
  const map::OccupancyMap empty(0.1);
  for (const char* name : {"proposed", "fb", "zamboni", "spiral", "lawnmower"}) {
    auto planner = survey::make_planner(survey::parse_method(name), o, {{6.0, 6.0}, 0.0});
    const survey::PlanStep step = planner->next(empty, {{6.0, 6.0}, 0.0}, {});
    EXPECT_FALSE(step.done) << name;
    ASSERT_GE(step.path.size(), 2u) << name;
    EXPECT_LE(step.path.back().s, o.update_period_m + 1e-9) << name;
  }
  EXPECT_THROW(survey::parse_method("random"), UsageError);
}

// Tile seams do not change the score: 4 m tiles with a 2 m margin give the
// numbers of one reconstruction of the whole area, to within what the
// sampling itself varies by.
TEST(TiledScorer, SeamsDoNotChangeTheScore) {
  const map::OccupancyMap m = camera_map(1.0, 7.0);
  survey::TiledScorer whole(reef().mesh, score_options(8.0, 0.0));
  survey::TiledScorer tiled(reef().mesh, score_options(4.0, 2.0));
  const survey::Score a = whole.score(m), b = tiled.score(m);
  ASSERT_TRUE(a.valid && b.valid);
  EXPECT_EQ(b.tiles, 4u);
  EXPECT_EQ(b.tiles_scored, 4u);
  const double to_a = column(whole, a, "to_truth_mean_m"), to_b = column(tiled, b, "to_truth_mean_m");
  const double from_a = column(whole, a, "from_truth_mean_m"), from_b = column(tiled, b, "from_truth_mean_m");
  EXPECT_GT(to_a, 0.0);
  EXPECT_NEAR(to_b, to_a, 0.1 * to_a + 0.001);
  EXPECT_NEAR(from_b, from_a, 0.1 * from_a + 0.001);
  for (const char* c : {"rugosity_mse_1m", "rugosity_mse_2m"}) {
    const double ra = column(whole, a, c), rb = column(tiled, b, c);
    EXPECT_NEAR(rb, ra, 0.15 * ra + 1e-5) << c;
  }
  EXPECT_EQ(column(whole, a, "rugosity_windows_2m"), column(tiled, b, "rugosity_windows_2m"));
  EXPECT_NEAR(a.observed_area_m2, b.observed_area_m2, 1e-9);
  EXPECT_GT(a.observed_area_m2, 30.0);
}

// With the sub-voxel top surface and the height-field reconstruction, a
// window's rugosity depends on its own columns alone: tiles give each window
// the very number one reconstruction of the area gives it (to rounding),
// where Poisson's solve and iso-level depend on all the tile holds.
TEST(TiledScorer, SubvoxelHeightfieldTilesMatchTheWholeArea) {
  const map::OccupancyMap m = camera_map(1.0, 7.0);
  auto options = [](double tile) {
    survey::ScoreOptions o = score_options(tile, 1.0);
    o.evaluation.reconstruction.method = eval::ReconstructionMethod::heightfield;
    o.top = metrics::TopSurface::subvoxel;
    return o;
  };
  survey::TiledScorer whole(reef().mesh, options(8.0)), tiled(reef().mesh, options(2.0));
  const survey::Score a = whole.score(m), b = tiled.score(m);
  ASSERT_TRUE(a.valid && b.valid);
  EXPECT_EQ(a.tiles, 1u);
  EXPECT_EQ(b.tiles, 16u);
  for (const char* c : {"rugosity_windows_1m", "rugosity_windows_2m"}) {
    EXPECT_EQ(column(whole, a, c), column(tiled, b, c)) << c;
    EXPECT_GT(column(whole, a, c), 0.0) << c;
  }
  for (const char* c : {"rugosity_mse_1m", "rugosity_mse_2m", "rugosity_site_mse_1m"}) {
    const double ra = column(whole, a, c), rb = column(tiled, b, c);
    EXPECT_GT(ra, 0.0) << c;
    EXPECT_NEAR(rb, ra, 1e-9 * ra) << c;
  }
}

// Rebuilding only the tiles whose voxels changed gives exactly the numbers of
// a fresh score of the whole map; the scorer learns what changed from the map.
TEST(TiledScorer, IncrementalEqualsFresh) {
  // The west half first; 1 m margins, so views over the east edge touch only the east tiles.
  map::OccupancyMap m = camera_map(1.0, 3.0);
  survey::TiledScorer scorer(reef().mesh, score_options(4.0, 1.0));
  const survey::Score first = scorer.score(m);
  EXPECT_EQ(first.tiles_rebuilt, 4u);
  // Another column of views, on the east side.
  sim::CameraSimOptions co;
  const sim::CameraSimulator simulator(reef(), co);
  sim::FastCloudOptions fo;
  fo.pixel_step = 6;
  map::InsertReport report;
  auto add_east = [&](map::OccupancyMap& to) {
    for (double y = 1.0; y <= 7.0; y += 2.0) {
      const Pose pose = downward_camera_pose(Eigen::Vector3d(7.0, y, reef().height_at(7.0, y) + 3.0), M_PI / 2);
      const io::PointCloud cloud = sensors::voxel_downsample(simulator.fast_cloud(pose, 100, fo), 0.05, "view");
      map::insert_cloud(to, cloud, "view", {}, report);
    }
  };
  add_east(m);
  const survey::Score second = scorer.score(m);
  EXPECT_EQ(second.tiles_rebuilt, 2u);
  // A changed brick (0.8 m) may reach into a west tile's margin: that tile is
  // looked at and kept, its input unchanged.
  EXPECT_LE(second.tiles_reused, 2u);
  survey::TiledScorer fresh(reef().mesh, score_options(4.0, 1.0));
  const survey::Score all = fresh.score(m);
  EXPECT_EQ(scorer.summary_values(second), fresh.summary_values(all));
  EXPECT_EQ(second.observed_area_m2, all.observed_area_m2);
  EXPECT_NE(scorer.summary_values(second), scorer.summary_values(first));
  // Nothing changed: nothing is rebuilt, and the numbers stay.
  const survey::Score third = scorer.score(m);
  EXPECT_EQ(third.tiles_rebuilt, 0u);
  EXPECT_EQ(third.tiles_reused, 0u);
  EXPECT_EQ(scorer.summary_values(third), scorer.summary_values(second));
  // A map moved into another object is the same map: nothing to rebuild.
  map::OccupancyMap moved = std::move(m);
  const survey::Score fourth = scorer.score(moved);
  EXPECT_EQ(fourth.tiles_rebuilt + fourth.tiles_reused, 0u);
  EXPECT_EQ(scorer.summary_values(fourth), scorer.summary_values(second));
  // Another map is new everywhere, even one at the same version: every tile
  // is looked at again (here the same points: all reused), and the score is
  // that map's.
  map::OccupancyMap again = camera_map(1.0, 3.0);
  add_east(again);
  ASSERT_EQ(again.version(), moved.version());
  const survey::Score fifth = scorer.score(again);
  EXPECT_EQ(fifth.tiles_rebuilt, 0u);
  EXPECT_EQ(fifth.tiles_reused, 4u);
  EXPECT_EQ(scorer.summary_values(fifth), scorer.summary_values(second));
  const map::OccupancyMap west = camera_map(1.0, 3.0);
  const survey::Score sixth = scorer.score(west);
  EXPECT_EQ(sixth.tiles_rebuilt, 2u);
  EXPECT_EQ(scorer.summary_values(sixth), scorer.summary_values(first));
}

// A saved state scores a map like a rebuild, tile by tile: the tiles whose
// input matches come from it, the changed ones are rebuilt, and the numbers
// are the very bytes of a scorer without it.
TEST(TiledScorer, SavedStateGivesTheSameScore) {
  const map::OccupancyMap west = camera_map(1.0, 3.0), both = camera_map(1.0, 7.0);
  survey::TiledScorer first(reef().mesh, score_options(4.0, 1.0));
  const survey::Score a = first.score(west);
  const std::string state = first.save_state();

  survey::TiledScorer same(reef().mesh, score_options(4.0, 1.0));
  EXPECT_EQ(same.load_state(state), 4u);
  const survey::Score b = same.score(west);
  EXPECT_EQ(b.tiles_rebuilt, 0u);
  EXPECT_EQ(b.tiles_reused, 4u);
  EXPECT_EQ(same.summary_values(b), first.summary_values(a));

  // Another map: the tiles whose points differ are rebuilt, and the score is a fresh one's.
  survey::TiledScorer other(reef().mesh, score_options(4.0, 1.0));
  other.load_state(state);
  const survey::Score c = other.score(both);
  EXPECT_GT(c.tiles_rebuilt, 0u);
  survey::TiledScorer fresh(reef().mesh, score_options(4.0, 1.0));
  EXPECT_EQ(other.summary_values(c), fresh.summary_values(fresh.score(both)));

  // Other options: nothing usable. A damaged state: an error, never a crash.
  auto changed = score_options(4.0, 1.0);
  changed.evaluation.samples = 20001;
  survey::TiledScorer unrelated(reef().mesh, changed);
  EXPECT_EQ(unrelated.load_state(state), 0u);
  for (std::size_t cut : {std::size_t{0}, std::size_t{10}, state.size() / 2, state.size() - 1})
    EXPECT_THROW(same.load_state(state.substr(0, cut)), Error) << cut;
  EXPECT_THROW(same.load_state(state + "x"), Error);
  // The framing of every cache file, the same bytes each time; a cache of an
  // earlier format (the binary one, whose first line was
  // "auvsurvey-score-cache 2") or of another version is a miss, not an error.
  EXPECT_EQ(state.rfind("# auvsurvey score cache 3\n", 0), 0u);
  EXPECT_EQ(first.save_state(), state);
  EXPECT_EQ(same.load_state("auvsurvey-score-cache 2\n" + state.substr(26, state.size() - 52) + "12345678"), 0u);
  EXPECT_EQ(same.load_state("# auvsurvey score cache 4\n" + state.substr(26)), 0u);
  EXPECT_EQ(same.load_state(state), 4u);
}

TEST(TiledScorer, TilesMustHoldWholeWindows) {
  auto o = score_options(3.0, 1.0);  // 2 m windows do not divide 3 m tiles
  EXPECT_THROW(survey::TiledScorer(reef().mesh, o), UsageError);
}

survey::SurveyOptions loop_options() {
  survey::SurveyOptions o;
  o.method = survey::Method::lawnmower;
  o.prior = false;
  o.start = Eigen::Vector2d(2.0, 2.0);
  o.area = Area{{0.0, 0.0}, {8.0, 8.0}};
  o.budget_m = 25.0;
  o.frame_spacing_m = 2.0;
  o.fast.pixel_step = 8;
  o.score_every_m = 10.0;
  o.scoring = score_options(4.0, 2.0);
  o.log_times = false;
  return o;
}

TEST(RunSurvey, LogsFromPathZeroToTheBudget) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> header;
  survey::SurveyCallbacks cb;
  cb.row = [&](const survey::LogRow&, const std::vector<std::string>& h, const std::vector<std::string>& v) {
    header = h;
    rows.push_back(v);
  };
  const survey::SurveyResult r = survey::run_survey(reef(), loop_options(), cb);
  ASSERT_EQ(rows.size(), 4u);  // 0, 10, 20, 25
  EXPECT_EQ(header.front(), "path_m");
  EXPECT_EQ(rows[0][0], "0");
  EXPECT_EQ(rows[1][0], "10");
  EXPECT_EQ(rows[3][0], "25");
  EXPECT_EQ(r.end, "budget");
  ASSERT_FALSE(r.flown.empty());
  EXPECT_NEAR(r.flown.back().s, 25.0, 1e-9);
  // One every 2 m from 0 to 24, less those over turns beyond the terrain's edge.
  EXPECT_LE(r.frames, 13u);
  EXPECT_GE(r.frames, 6u);
  for (const auto& row : rows) EXPECT_EQ(row.size(), header.size());
  // No prior: the first row has no surface to score, and observed area grows.
  auto col = [&](const std::vector<std::string>& row, const std::string& name) {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return row[i];
    return std::string("missing");
  };
  EXPECT_EQ(col(rows[0], "to_truth_mean_m"), "");
  EXPECT_EQ(col(rows[0], "observed_area_m2"), "0");
  EXPECT_LT(std::stod(col(rows[1], "observed_area_m2")), std::stod(col(rows[3], "observed_area_m2")));
  EXPECT_NE(col(rows[3], "rugosity_mse_1m"), "");
  EXPECT_EQ(col(rows[3], "sense_s"), "");  // times left out
  // New ground per metre and the transit share: empty at path 0, then the
  // observed area gained over the path, and a share.
  EXPECT_EQ(col(rows[0], "new_ground_m2_per_m"), "");
  EXPECT_EQ(col(rows[0], "transit_share"), "");
  for (std::size_t r = 1; r < rows.size(); ++r) {
    EXPECT_NEAR(std::stod(col(rows[r], "new_ground_m2_per_m")),
                std::stod(col(rows[r], "observed_area_m2")) / std::stod(col(rows[r], "path_m")), 1e-9);
    const double transit = std::stod(col(rows[r], "transit_share"));
    EXPECT_GE(transit, 0.0);
    EXPECT_LE(transit, 1.0);
  }
  EXPECT_EQ(col(rows[0], "planner").rfind(col(rows[0], "method") + " ", 0), 0u) << col(rows[0], "planner");
  // Same options and seed: the same log.
  std::vector<std::vector<std::string>> again;
  cb.row = [&](const survey::LogRow&, const std::vector<std::string>&, const std::vector<std::string>& v) {
    again.push_back(v);
  };
  survey::run_survey(reef(), loop_options(), cb);
  EXPECT_EQ(again, rows);
}

TEST(RunSurvey, StopsWhenAskedAndRefusesBadStarts) {
  survey::SurveyCallbacks cb;
  int polls = 0;
  cb.stop = [&] { return ++polls > 3; };
  const survey::SurveyResult r = survey::run_survey(reef(), loop_options(), cb);
  EXPECT_EQ(r.end, "stopped");
  EXPECT_EQ(r.rows, 1u);
  auto o = loop_options();
  o.start = Eigen::Vector2d(10.0, 2.0);
  EXPECT_THROW(survey::run_survey(reef(), o, {}), UsageError);
  o = loop_options();
  o.area = Area{{0.0, 0.0}, {30.0, 8.0}};
  EXPECT_THROW(survey::run_survey(reef(), o, {}), UsageError);
}

TEST(RunSurvey, StereoSensorModelReachesTheMap) {
  auto leaves = [](const survey::SurveyOptions& o) {
    std::vector<std::pair<double, float>> l;
    survey::run_survey(reef(), o, {}).map.for_each_leaf(
        [&](const map::Leaf& leaf) { l.emplace_back(leaf.center.sum(), leaf.log_odds); });
    return l;
  };
  auto o = loop_options();
  o.budget_m = 8.0;
  o.score_every_m = 100.0;
  const auto constant = leaves(o);
  o.camera_evidence = map::EvidenceModel::stereo;
  o.evidence_disparity_sigma_px = 0.0;
  EXPECT_EQ(leaves(o), constant);  // no disparity error: the constant model
  o.evidence_disparity_sigma_px = 2.0;
  const auto weak = leaves(o);
  EXPECT_NE(weak, constant);
  float strongest = 0.0f, strongest_constant = 0.0f;
  for (const auto& [c, l] : weak) strongest = std::max(strongest, l);
  for (const auto& [c, l] : constant) strongest_constant = std::max(strongest_constant, l);
  EXPECT_LT(strongest, strongest_constant);
  // Without a sigma of its own the model takes the fast camera's noise.
  o.fast.disparity_sigma = 1.0;
  o.evidence_disparity_sigma_px = 1.0;
  const auto own = leaves(o);
  o.evidence_disparity_sigma_px.reset();
  EXPECT_EQ(leaves(o), own);
}
