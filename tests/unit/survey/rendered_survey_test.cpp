// survey with the rendered camera (cam-sim's pairs, SGBM, the cloud's
// filters) against the fast camera on the same path, and frames that fail.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/survey/survey.hpp"
#include "auvsurvey/terrain/synthetic.hpp"

#include "../synthetic_terrain.hpp"

using namespace auvsurvey;

namespace {

const terrain::Terrain& reef() {
  static const terrain::Terrain t = unit::small_terrain({terrain::SeafloorKind::uneven, 8.0, 0.02, 0.05, 0.01, 4});
  return t;
}

survey::SurveyOptions options(survey::CameraMode camera) {
  survey::SurveyOptions o;
  o.method = survey::Method::lawnmower;
  o.prior = false;
  o.start = Eigen::Vector2d(4.0, 1.0);
  o.area = Area{{0.0, 0.0}, {8.0, 8.0}};
  o.budget_m = 4.0;
  o.frame_spacing_m = 1.0;
  o.fast.pixel_step = 4;
  o.score_every_m = 4.0;
  o.camera_mode = camera;
  o.scoring.evaluation.area = Area{{0.0, 0.0}, {8.0, 8.0}};
  o.scoring.evaluation.icp = false;
  o.scoring.evaluation.samples = 20000;
  o.scoring.evaluation.window_sizes = {1.0};
  o.scoring.evaluation.reconstruction.method = eval::ReconstructionMethod::heightfield;
  o.scoring.top = metrics::TopSurface::subvoxel;
  o.scoring.tile_m = 0.0;
  o.log_times = false;
  return o;
}

struct Flown {
  std::vector<survey::LogRow> rows;
  std::vector<std::string> notes;
  std::string end;
  std::size_t frames = 0, failed_frames = 0;
};

Flown fly(const survey::SurveyOptions& o) {
  Flown run;
  survey::SurveyCallbacks cb;
  cb.row = [&](const survey::LogRow& row, const std::vector<std::string>&, const std::vector<std::string>&) {
    run.rows.push_back(row);
  };
  cb.note = [&](const std::string& text) { run.notes.push_back(text); };
  const survey::SurveyResult result = survey::run_survey(reef(), o, cb);
  run.end = result.end;
  run.frames = result.frames;
  run.failed_frames = result.failed_frames;
  return run;
}

double site_mse(const survey::LogRow& row) { return row.score.result.rugosity.front().site_mse; }

}  // namespace

// A view that cannot be downsampled (a leaf of 0.1 mm over metres of
// seafloor overflows VoxelGrid's index) used to end the run; now each such
// frame is noted, counted and skipped.
TEST(RenderedSurvey, FramesThatFailAreCountedAndSkipped) {
  survey::SurveyOptions o = options(survey::CameraMode::fast);
  o.voxel = 1e-4;
  const Flown run = fly(o);
  EXPECT_EQ(run.end, "budget");
  ASSERT_GT(run.frames, 3u);
  EXPECT_EQ(run.failed_frames, run.frames);
  EXPECT_EQ(run.rows.back().failed_frames, run.frames);
  EXPECT_EQ(run.rows.back().observed_area_m2, 0.0);
  ASSERT_EQ(run.notes.size(), run.frames);
  EXPECT_NE(run.notes.front().find("frame 0: "), std::string::npos) << run.notes.front();
  EXPECT_NE(run.notes.front().find("frame skipped"), std::string::npos) << run.notes.front();
}

// The paper's camera, rendered and matched, near the site's edge: the
// filters keep SGBM's mismatches in the blank water out of the map, so the
// site's rugosity MSE and the mesh error stay near the fast camera's.
TEST(RenderedSurvey, RenderedMapIsCloseToTheFastMapOnTheSamePath) {
  const Flown fast = fly(options(survey::CameraMode::fast));
  const Flown rendered = fly(options(survey::CameraMode::rendered));
  survey::SurveyOptions unfiltered_options = options(survey::CameraMode::rendered);
  unfiltered_options.matcher = sensors::MatcherOptions{};
  unfiltered_options.range_gate_m = 0.0;
  unfiltered_options.outlier_neighbours = 0;
  const Flown unfiltered = fly(unfiltered_options);
  ASSERT_EQ(fast.rows.size(), rendered.rows.size());
  EXPECT_EQ(rendered.failed_frames, 0u);
  ASSERT_EQ(fast.rows.size(), 2u);
  EXPECT_EQ(rendered.frames, 5u);
  const auto& f = fast.rows.back().score.result;
  const auto& r = rendered.rows.back().score.result;
  const auto& u = unfiltered.rows.back().score.result;
  // Measured: site MSE 0.0583, 0.0572 and 0.0562; mesh error 10.4, 13.8 and
  // 16.4 mm, the largest 7, 12 and 22 cm (fast, rendered, unfiltered).
  EXPECT_LT(site_mse(rendered.rows.back()), 1.5 * site_mse(fast.rows.back()));
  EXPECT_LT(r.to_truth.mean, 1.5 * f.to_truth.mean);
  EXPECT_GT(u.to_truth.mean, 1.5 * f.to_truth.mean);  // what the filters buy
  EXPECT_GT(u.to_truth.max, 1.5 * r.to_truth.max);
}
