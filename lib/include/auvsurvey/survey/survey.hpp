#pragma once
// The closed survey loop in one process, from the same library calls the
// tools make (plan-path, sonar2oct, cam-sim, stereo2cloud, oct-insert,
// mesh-eval):
//
//   pass 1 (optional): a Zamboni pattern at the sonar altitude, simulated
//     multibeam inserted into the map with the sonar's sensor model;
//   pass 2: from the start pose, repeatedly: plan -> fly one update period
//     at the camera altitude, a frame every frame_spacing_m -> sense (fast
//     depth clouds, or rendered stereo pairs matched by SGBM) -> insert with
//     the camera's sensor model -> replan; until the planner has nothing
//     left, the budget is spent, or the caller asks to stop;
//   every score_every_m flown (and at path 0, before the camera pass, and at
//     the end) the map is scored against the terrain's mesh (TiledScorer) and
//     one log row is handed to the caller.
//
// Camera frames are numbered from 0 over the whole camera pass; frame f
// draws its noise from stream (seed, f), as cam-sim's view f does, so a shell
// chain of the tools can reproduce a run.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "auvsurvey/core/defaults.hpp"
#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/map/insert.hpp"
#include "auvsurvey/map/occupancy_map.hpp"
#include "auvsurvey/core/path.hpp"
#include "auvsurvey/sensors/stereo.hpp"
#include "auvsurvey/sim/camera_sim.hpp"
#include "auvsurvey/sim/multibeam.hpp"
#include "auvsurvey/survey/planner.hpp"
#include "auvsurvey/survey/scoring.hpp"
#include "auvsurvey/terrain/terrain.hpp"

namespace auvsurvey::survey {

enum class CameraMode { fast, rendered };

inline sensors::MatcherOptions rendered_matcher_defaults() {
  sensors::MatcherOptions m;
  m.uniqueness = 30;
  m.speckle_window = 1000;
  m.speckle_range = 1;
  return m;
}

struct SurveyOptions {
  Method method = Method::proposed;
  bool prior = true;             // fly pass 1
  std::string scenario;          // log label; default "prior" or "no-prior"
  std::string start_label = "0"; // log label of the start position
  Eigen::Vector2d start = Eigen::Vector2d::Zero();
  double start_yaw = defaults::kStartHeadingDeg * M_PI / 180.0;  // radians from +x (north)
  double budget_m = 300.0;       // camera-pass path length
  std::optional<Area> area;  // default: the terrain's extent
  // A survey polygon: the area becomes its bounding box (within the one
  // above), the patterns are clipped to it, frontiers, goals and lanes lie
  // inside it, and the scores count only its samples and windows.
  std::shared_ptr<const io::PolygonArea> polygon;
  double resolution = 0.1;       // voxel edge of a new map, metres
  // A new map's frame origin (world = local + origin: map/occupancy_map.hpp).
  // nullopt: map::choose_frame_origin of the survey area's corners, which is
  // zero for a terrain around 0 and the centre rounded to 100 m for a
  // georeferenced one (UTM eastings lie far outside the addressable cube).
  std::optional<Eigen::Vector3d> frame_origin;

  // Pass 1.
  double sonar_altitude = 10.0;
  double sonar_turn_radius = 5.0;
  double sonar_overlap = 0.2;
  sim::MultibeamOptions multibeam;  // swath, beams, ping rate, seed
  map::SensorModel sonar_model = map::SensorModel::sonar();

  // Pass 2.
  double camera_altitude = 3.0;
  double frame_spacing_m = 1.0;
  double lane_overlap = 0.2;        // static patterns: lanes from the camera footprint less this
  PlannerOptions planner;           // area and lane spacing are filled in from the above
  CameraMode camera_mode = CameraMode::fast;
  sim::CameraSimOptions camera;     // image size, field of view, noise; seed
  sim::FastCloudOptions fast;       // pixel step, disparity noise
  double voxel = 0.05;              // VoxelGrid leaf of each view's cloud, metres (0: none)
  // Rendered mode's matcher: stereo2cloud's defaults, but a uniqueness ratio
  // of 30 % and a speckle filter of 1000 px within 1 px. Along the lawnmower
  // of an uneven 16 x 16 m terrain (survey(1)), SGBM matches the blank water
  // past the terrain's edge into blobs up to 0.8 m above the seafloor that a
  // range gate of half the altitude keeps; these settings drop them, and the
  // heightfield's largest error after 60 m falls from 0.37 to 0.13 m.
  sensors::MatcherOptions matcher = rendered_matcher_defaults();
  // Rendered mode: the stereo cloud's range gate, metres either side of the
  // camera altitude along the optical axis (sensors::CloudOptions; nullopt:
  // half the altitude, 0: off), and its statistical outlier filter (0
  // neighbours: off). Without them a frame near the terrain's edge brings
  // SGBM's matches in blank water: blobs 1.5 m above the seafloor, and
  // disparities of a sixteenth of a pixel (1.7 km away).
  std::optional<double> range_gate_m;
  int outlier_neighbours = 8;
  double outlier_std = 2.0;
  map::SensorModel camera_model = map::SensorModel::camera();
  // map::InsertOptions::supersede_m for the camera pass: 0.5 m, the sonar
  // footprint at 10 m altitude. Without it the prior's voxels under the
  // surface stay for good: on a 16 x 16 m patch of the uneven terrain fully
  // seen by the camera, the 1 m rugosity MSE fell only from 0.00177 to
  // 0.00159, where the camera alone reached 0.00106 and with this 0.00109.
  double supersede_m = 0.5;
  // Each return's evidence (map/insert.hpp): constant, or stereo, weighted by
  // its depth error with the camera's focal length and baseline and this
  // disparity error (nullopt: the fast camera's own noise, fast.disparity_sigma).
  map::EvidenceModel camera_evidence = map::EvidenceModel::constant;
  std::optional<double> evidence_disparity_sigma_px;

  double score_every_m = 10.0;
  bool log_times = true;            // false: the time columns stay empty
  ScoreOptions scoring;             // area filled in from the survey area
  // A file of scored tiles (TiledScorer::save_state) read before the first
  // score when it exists, and written after it when that score rebuilt any
  // tile: runs from the same prior then score it once. Empty: none.
  std::string score_cache;

  // Throws UsageError naming the bad option; `terrain` for the area and start.
  void validate(const terrain::Terrain& terrain) const;
  Area survey_area(const terrain::Terrain& terrain) const;
  // The frame of the maps the run makes: the origin above and the terrain's
  // CRS (io::compact_crs of its DEM's), so the map, its sidecar and every
  // product made from it stay in the data's own coordinates.
  map::MapFrame map_frame(const terrain::Terrain& terrain) const;
};

// Time spent per stage since the previous log row, seconds (wall clock).
struct StageTimes {
  double sonar_s = 0.0, plan_s = 0.0, sense_s = 0.0, insert_s = 0.0, score_s = 0.0;
};

struct LogRow {
  double path_m = 0.0;
  std::size_t frames = 0;
  std::size_t failed_frames = 0;  // of those, frames whose sensing or insertion failed (skipped)
  std::size_t off_terrain_frames = 0;  // frame marks over no terrain: no frame taken (not in `frames`)
  double observed_area_m2 = 0.0;  // camera-observed columns (oct-rugosity's "observed" state)
  Score score;
  StageTimes times;
  double wall_s = 0.0;            // since the run started
  std::string planner;            // the planner's variant and options (survey::describe)
  // Ground the camera pass has made observed since it started, per metre
  // flown: observed_area_m2 less the first row's, over path_m.
  double new_ground_m2 = 0.0;
  // Metres flown over ground already seen: each frame whose points fell on
  // less than a quarter of the new ground a frame spacing of fresh lane
  // shows (its across-track footprint times the spacing) counts the frame
  // spacing before it as transit (frames off the terrain too).
  double transit_m = 0.0;
  // Loops in the path flown so far (planning::short_loops: the path crossing
  // its own track within three turning circles' length).
  std::size_t loops = 0;
};

// The log table: path_m, method, scenario, start, start_x_m, start_y_m,
// seed, frames, failed_frames, off_terrain_frames, observed_area_m2, tiles_scored, tiles_rebuilt, then
// mesh-eval's summary columns (eval::summary_columns, its names), then
// planner, new_ground_m2_per_m and transit_share (of path_m; empty at 0), loops, then the
// times (sonar_s, plan_s, sense_s, insert_s, score_s, wall_s; empty when
// `times` is false, so that a run's log is reproducible byte for byte).
std::vector<std::string> log_columns(const SurveyOptions& options, const TiledScorer& scorer);
std::vector<std::string> log_values(const SurveyOptions& options, const TiledScorer& scorer, const LogRow& row,
                                    bool times);

// The loop's state at a replanning step, beside the map and the path flown:
// with them a run goes on exactly as it would have (resume_survey), its log,
// map and path the same bytes. Frame f draws its noise from stream (seed, f)
// and each score tile its samples from its own seed, so the generators'
// state is the frame count; the sonar pass's noise is all in the map.
struct SurveyState {
  double path_m = 0.0;            // flown so far
  double next_frame_m = 0.0, next_score_m = 0.0, next_snapshot_m = 0.0, next_checkpoint_m = 0.0;
  std::size_t frames = 0, failed_frames = 0, rows = 0, snapshots = 0;
  bool scored_now = true;         // a row was logged at path_m
  VehicleState vehicle;
  double transit_m = 0.0;         // the log's transit, so far
  double first_observed_m2 = -1.0;
  std::vector<unsigned char> seen;  // the transit share's grid of ground seen
  StageTimes times;               // since the last row
  double wall_s = 0.0;            // since the run started
  std::string progress_text;
  std::string planner;            // Planner::save_state
  std::string scorer;             // TiledScorer::save_state
};

struct SurveyCallbacks {
  // After every score: the row, and the log table's header and this row's
  // fields (log_columns, log_values).
  std::function<void(const LogRow&, const std::vector<std::string>& header, const std::vector<std::string>& values)> row;
  // Every snapshot_every_m flown (0: never): the map and the path so far.
  double snapshot_every_m = 0.0;
  std::function<void(const map::OccupancyMap&, const Path&, std::size_t index)> snapshot;
  ProgressFn progress;                     // stage text carries metres, budget and rugosity MSE
  std::function<bool()> stop;              // polled between frames; true ends the run early
  std::function<void(const std::string&)> note;  // a remark for the user (an unusable score cache, a skipped frame)
  // Data lost on the way, the run going on: a frame whose sensing or
  // insertion failed and was skipped (a tool makes it a warning,
  // core/warning.hpp, which --strict refuses). Unset: handed to note.
  std::function<void(const std::string&)> warning;
  // At the first replanning step at or past every checkpoint_every_m flown
  // (0: never), from path 0 (after the first row) on: the map, the path
  // and the loop's state, for survey/checkpoint.hpp.
  double checkpoint_every_m = 0.0;
  std::function<void(const map::OccupancyMap&, const Path&, const SurveyState&)> checkpoint;
};

struct SurveyResult {
  map::OccupancyMap map;
  Path flown;          // camera pass, s_m from the start
  std::string end;               // "budget", "done" (planner has nothing left) or "stopped"
  std::size_t frames = 0;
  std::size_t failed_frames = 0;  // skipped: their sensing or insertion threw Error
  std::size_t off_terrain_frames = 0;  // frame marks over no terrain, where no frame was taken
  std::size_t rows = 0;
};

// `prior`: an existing map to start from instead of flying pass 1 (its
// resolution wins). Throws UsageError or Error before any work when an
// option or the start is bad.
SurveyResult run_survey(const terrain::Terrain& terrain, const SurveyOptions& options, const SurveyCallbacks& callbacks,
                        std::optional<map::OccupancyMap> prior = std::nullopt);

// Goes on with a run from its state at a checkpoint: `map`, `flown` and
// `state` as the checkpoint callback was handed them, `options` those of the
// run (the caller checks that; a scorer state made with other options or
// another terrain is an Error). The rows, snapshots and checkpoints that
// follow are those of the run had it not stopped.
SurveyResult resume_survey(const terrain::Terrain& terrain, const SurveyOptions& options,
                           const SurveyCallbacks& callbacks, map::OccupancyMap map, Path flown,
                           const SurveyState& state);

// The CSV log, rewritten whole and renamed into place after each row, so
// that at any moment the file is a complete table (an interrupted run keeps
// every row written so far, and never half a row).
class LogFile {
 public:
  LogFile(std::string path, std::vector<std::string> header);
  // A log that already holds `text` (a resumed run's rows so far), written at once.
  LogFile(std::string path, std::string text);
  void append(const std::vector<std::string>& values);
  const std::string& path() const { return path_; }
  const std::string& text() const { return text_; }

 private:
  std::string path_;
  std::string text_;
};

}  // namespace auvsurvey::survey
