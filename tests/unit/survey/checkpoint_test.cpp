// Survey checkpoints: a run resumed from any of its checkpoints gives the
// rows, map and path of the run that never stopped, for every kind of
// planner state (a pattern's position, the adaptive planners' caches, the
// informed planner's prior); the checkpoint's files are checked; a resumed
// command line keeps the run's options.
#include <gtest/gtest.h>

#include <filesystem>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/path.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/survey/checkpoint.hpp"
#include "auvsurvey/survey/survey.hpp"

#include "../synthetic_terrain.hpp"

using namespace auvsurvey;
namespace fs = std::filesystem;

namespace {

const terrain::Terrain& reef() {
  static const terrain::Terrain t = unit::small_terrain({terrain::SeafloorKind::even, 8.0, 0.05, 0.05, 0.05, 3});
  return t;
}

survey::SurveyOptions options(survey::Method method) {
  survey::SurveyOptions o;
  o.method = method;
  o.prior = method == survey::Method::informed;  // its prior is the sonar pass's rugosity
  o.start = Eigen::Vector2d(2.0, 2.0);
  o.area = Area{{0.0, 0.0}, {8.0, 8.0}};
  o.budget_m = 24.0;
  o.frame_spacing_m = 2.0;
  o.fast.pixel_step = 8;
  o.score_every_m = 5.0;
  o.planner.update_period_m = 4.0;
  o.planner.adaptive.cell = 0.5;
  o.scoring.evaluation.area = Area{{0.0, 0.0}, {8.0, 8.0}};
  o.scoring.evaluation.icp = false;
  o.scoring.evaluation.samples = 5000;
  o.scoring.evaluation.window_sizes = {1.0, 2.0};
  o.scoring.tile_m = 4.0;
  o.scoring.margin_m = 1.0;
  o.scoring.evaluation.reconstruction.method = eval::ReconstructionMethod::heightfield;
  o.log_times = false;
  return o;
}

std::string map_bytes(const map::OccupancyMap& m, const fs::path& file) {
  m.write(file.string());
  return io::read_file(file.string());
}

struct Run {
  std::vector<std::vector<std::string>> rows;
  std::string map, path;
};

class Scratch {
 public:
  Scratch() : dir_(fs::temp_directory_path() / ("checkpoint-test-" + std::to_string(::getpid()))) {
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  ~Scratch() { fs::remove_all(dir_); }
  fs::path operator/(const std::string& name) const { return dir_ / name; }

 private:
  fs::path dir_;
};

std::string path_text(const Path& p) {
  std::ostringstream out;
  io::write_path(out, p);
  return out.str();
}

void resumes_exactly(survey::Method method) {
  Scratch scratch;
  const auto o = options(method);
  Run whole;
  std::vector<std::size_t> rows_at;  // rows logged when each checkpoint was taken
  survey::SurveyCallbacks cb;
  cb.row = [&](const survey::LogRow&, const std::vector<std::string>&, const std::vector<std::string>& v) {
    whole.rows.push_back(v);
  };
  cb.checkpoint_every_m = 6.0;
  cb.checkpoint = [&](const map::OccupancyMap& m, const Path& p, const survey::SurveyState& s) {
    survey::Checkpoint c;
    c.state = s;
    // One folder each, to resume from every one of them below.
    survey::write_checkpoint((scratch / ("ck" + std::to_string(rows_at.size()))).string(), c, m, p);
    rows_at.push_back(whole.rows.size());
  };
  const survey::SurveyResult r = survey::run_survey(reef(), o, cb);
  whole.map = map_bytes(r.map, scratch / "whole.ot");
  whole.path = path_text(r.flown);
  // At path 0 and at the steps at or past 6, 12 and 18 m.
  ASSERT_GE(rows_at.size(), 4u) << survey::method_name(method);

  for (std::size_t k = 0; k < rows_at.size(); ++k) {
    SCOPED_TRACE(std::string(survey::method_name(method)) + ", checkpoint " + std::to_string(k));
    survey::StoredCheckpoint stored = survey::read_checkpoint((scratch / ("ck" + std::to_string(k))).string());
    Run resumed;
    resumed.rows.assign(whole.rows.begin(), whole.rows.begin() + static_cast<std::ptrdiff_t>(rows_at[k]));
    survey::SurveyCallbacks again;
    again.row = [&](const survey::LogRow&, const std::vector<std::string>&, const std::vector<std::string>& v) {
      resumed.rows.push_back(v);
    };
    const survey::SurveyResult rr = survey::resume_survey(reef(), o, again, std::move(*stored.map),
                                                          std::move(stored.path), stored.checkpoint.state);
    EXPECT_EQ(rr.end, r.end);
    EXPECT_EQ(rr.frames, r.frames);
    ASSERT_EQ(resumed.rows.size(), whole.rows.size());
    for (std::size_t i = 0; i < whole.rows.size(); ++i)
      for (std::size_t j = 0; j < whole.rows[i].size(); ++j)
        EXPECT_EQ(resumed.rows[i][j], whole.rows[i][j]) << "row " << i << ", field " << j;
    EXPECT_EQ(path_text(rr.flown), whole.path);
    EXPECT_TRUE(map_bytes(rr.map, scratch / "resumed.ot") == whole.map);
  }
}

}  // namespace

TEST(Checkpoint, LawnmowerResumesExactly) { resumes_exactly(survey::Method::lawnmower); }
TEST(Checkpoint, ProposedResumesExactly) { resumes_exactly(survey::Method::proposed); }
TEST(Checkpoint, InformedResumesExactly) { resumes_exactly(survey::Method::informed); }

TEST(Checkpoint, RefusesDamagedOrMissingFiles) {
  Scratch scratch;
  const auto o = options(survey::Method::lawnmower);
  survey::SurveyCallbacks cb;
  const std::string dir = (scratch / "ck").string();
  std::size_t written = 0;
  cb.checkpoint_every_m = 10.0;
  cb.checkpoint = [&](const map::OccupancyMap& m, const Path& p, const survey::SurveyState& s) {
    survey::Checkpoint c;
    c.index = written++;
    c.arguments = {"t", "--method", "lawnmower"};
    c.log = "path_m\n0\n";
    c.state = s;
    survey::write_checkpoint(dir, c, m, p);
  };
  survey::run_survey(reef(), o, cb);
  ASSERT_GE(written, 2u);
  // Only the last checkpoint's map and path are kept.
  std::size_t maps = 0;
  for (const auto& e : fs::directory_iterator(dir)) maps += e.path().extension() == ".ot";
  EXPECT_EQ(maps, 1u);
  const survey::StoredCheckpoint good = survey::read_checkpoint(dir);
  EXPECT_EQ(good.checkpoint.index, written - 1);
  EXPECT_EQ(good.checkpoint.arguments, (std::vector<std::string>{"t", "--method", "lawnmower"}));
  EXPECT_EQ(good.checkpoint.log, "path_m\n0\n");

  auto flip = [](const fs::path& file, std::size_t at) {
    std::string bytes = io::read_file(file.string());
    bytes[at % bytes.size()] ^= 0x10;
    std::ofstream(file, std::ios::binary) << bytes;
    return bytes;
  };
  char name[32];
  std::snprintf(name, sizeof name, "map-%06zu.ot", written - 1);
  const fs::path map_file = fs::path(dir) / name;
  const std::string map_copy = io::read_file(map_file.string());
  flip(map_file, map_copy.size() / 2);
  EXPECT_THROW(survey::read_checkpoint(dir), Error);
  std::ofstream(map_file, std::ios::binary) << map_copy;
  EXPECT_NO_THROW(survey::read_checkpoint(dir));
  const fs::path state = fs::path(dir) / "checkpoint";
  for (std::size_t at : {std::size_t{30}, std::size_t{200}, std::size_t{1000}}) {
    const std::string state_copy = io::read_file(state.string());
    flip(state, at);
    EXPECT_THROW(survey::read_checkpoint(dir), Error) << at;
    std::ofstream(state, std::ios::binary) << state_copy;
  }
  fs::remove(map_file);
  EXPECT_THROW(survey::read_checkpoint(dir), Error);
  EXPECT_THROW(survey::read_checkpoint((scratch / "none").string()), Error);
}

TEST(Checkpoint, ResumedCommandLineKeepsTheRunsOptions) {
  const std::vector<std::string> run = {"t", "--method", "lawnmower", "--budget", "30", "-q", "-j", "2",
                                        "--checkpoint-every", "5", "--checkpoint-dir", "ck"};
  const auto stored = survey::stored_arguments(run);
  EXPECT_EQ(stored, (std::vector<std::string>{"t", "--method", "lawnmower", "--budget", "30", "--checkpoint-every",
                                               "5", "--checkpoint-dir", "ck"}));
  EXPECT_EQ(survey::resume_folder({"-q", "--resume", "ck"}), std::optional<std::string>("ck"));
  EXPECT_EQ(survey::resume_folder({"--resume=ck"}), std::optional<std::string>("ck"));
  EXPECT_EQ(survey::resume_folder(stored), std::nullopt);
  // -q and -j are this call's own; the rest are the checkpoint's.
  auto args = survey::resume_arguments({"--resume", "ck", "-j3", "--quiet"}, stored);
  auto want = stored;
  for (const char* a : {"-j3", "--quiet", "--resume", "ck"}) want.push_back(a);
  EXPECT_EQ(args, want);
  // The run's own command line again, with --resume added, is accepted.
  std::vector<std::string> same = run;
  same.push_back("--resume");
  same.push_back("ck");
  EXPECT_NO_THROW(survey::resume_arguments(same, stored));
  // Another option, or another value, is refused.
  EXPECT_THROW(survey::resume_arguments({"--resume", "ck", "--budget", "40"}, stored), UsageError);
  std::vector<std::string> other = same;
  other[4] = "40";
  EXPECT_THROW(survey::resume_arguments(other, stored), UsageError);
}
