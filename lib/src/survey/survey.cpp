#include "auvsurvey/survey/survey.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/quantity_error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/core/pose.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/io/geodetic.hpp"
#include "auvsurvey/io/polygon.hpp"
#include "auvsurvey/map/insert.hpp"
#include "auvsurvey/planning/path_quality.hpp"
#include "auvsurvey/planning/patterns.hpp"
#include "auvsurvey/sensors/stereo_calibration.hpp"
#include "auvsurvey/sim/multibeam_soundings.hpp"
#include "auvsurvey/sim/raycaster.hpp"
#include "auvsurvey/survey/path_following.hpp"

namespace auvsurvey::survey {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

void positive(double v, const char* name) {
  if (!(v > 0.0) || !std::isfinite(v)) throw UsageError(std::string(name) + " must be a positive number");
}

// The lowest and highest heights of the terrain's mesh (0, 0 for none).
std::pair<double, double> height_range(const terrain::Terrain& terrain) {
  const auto& v = terrain.mesh.vertices;
  if (v.empty()) return {0.0, 0.0};
  std::pair<double, double> range{v.front().z(), v.front().z()};
  for (const auto& p : v) range = {std::min(range.first, p.z()), std::max(range.second, p.z())};
  return range;
}

}  // namespace

Area SurveyOptions::survey_area(const terrain::Terrain& terrain) const {
  const Area whole = area ? *area : Area{{terrain.x_min(), terrain.y_min()}, {terrain.x_max(), terrain.y_max()}};
  return polygon ? planning::polygon_bounds(*polygon, whole) : whole;
}

map::MapFrame SurveyOptions::map_frame(const terrain::Terrain& terrain) const {
  map::MapFrame frame;
  frame.crs = io::compact_crs(terrain.dem.crs_wkt);
  if (frame_origin) {
    frame.origin = *frame_origin;
    return frame;
  }
  const Area a = survey_area(terrain);
  const auto [z_min, z_max] = height_range(terrain);
  std::vector<Eigen::Vector3d> corners;
  for (double z : {z_min, z_max})
    for (double x : {a.min.x(), a.max.x()})
      for (double y : {a.min.y(), a.max.y()}) corners.emplace_back(x, y, z);
  const Eigen::Vector3d above(0.5 * (a.min.x() + a.max.x()), 0.5 * (a.min.y() + a.max.y()), z_max + sonar_altitude);
  frame.origin = map::choose_frame_origin(corners, above, resolution);
  return frame;
}

void SurveyOptions::validate(const terrain::Terrain& terrain) const {
  const Area a = survey_area(terrain);
  if (!(a.max.x() > a.min.x()) || !(a.max.y() > a.min.y()) || !std::isfinite(a.min.x()) || !std::isfinite(a.max.y()) ||
      !std::isfinite(a.max.x()) || !std::isfinite(a.min.y()))
    throw QuantityError("area", " must be XMIN,YMIN,XMAX,YMAX with XMIN < XMAX and YMIN < YMAX");
  const double eps = 1e-9;
  if (a.min.x() < terrain.x_min() - eps || a.max.x() > terrain.x_max() + eps || a.min.y() < terrain.y_min() - eps ||
      a.max.y() > terrain.y_max() + eps)
    throw QuantityError("area", " " + human_number(a.min.x()) + "," + human_number(a.min.y()) + "," +
                     human_number(a.max.x()) + "," + human_number(a.max.y()) + " reaches beyond the terrain (" +
                     human_number(terrain.x_min()) + "," + human_number(terrain.y_min()) + "," +
                     human_number(terrain.x_max()) + "," + human_number(terrain.y_max()) + ")");
  if (!start.allFinite() || start.x() < a.min.x() || start.x() > a.max.x() || start.y() < a.min.y() || start.y() > a.max.y())
    throw QuantityError("start", " " + human_number(start.x()) + "," + human_number(start.y()) +
                     " lies outside the survey area " + human_number(a.min.x()) + "," + human_number(a.min.y()) +
                     "," + human_number(a.max.x()) + "," + human_number(a.max.y()));
  if (polygon && !polygon->contains(start))
    throw UsageError("the start " + human_number(start.x()) + "," + human_number(start.y()) +
                     " lies outside the survey polygon");
  if (!std::isfinite(start_yaw)) throw QuantityError("start yaw", " must be finite");
  if (!(budget_m >= 0.0) || !std::isfinite(budget_m) || budget_m > 1e6)
    throw QuantityError("budget", " must be a path length from 0 to 1e6 m");
  positive(resolution, "--resolution");
  if (resolution < 0.005 || resolution > 10.0) throw QuantityError("resolution", " must lie in 0.005 to 10 m");
  if (frame_origin && (!frame_origin->allFinite() || frame_origin->cwiseAbs().maxCoeff() > 1e9))
    throw UsageError("the frame origin needs three finite numbers of at most 1e9 m");
  {
    // The sonar flies above the terrain's top, the camera and its rays
    // between: the area's corners there must be addressable in the new map.
    const map::MapFrame frame = map_frame(terrain);
    const map::OccupancyMap probe(resolution, frame);
    const auto [z_min, z_max] = height_range(terrain);
    for (double z : {z_min, z_max + std::max(sonar_altitude, camera_altitude)})
      for (double x : {a.min.x(), a.max.x()})
        for (double y : {a.min.y(), a.max.y()})
          if (!probe.addressable({x, y, z}))
            throw UsageError("the survey area reaches " + human_number(x) + "," + human_number(y) + "," +
                             human_number(z) + ", outside the map's addressable cube around the frame origin " +
                             human_number(frame.origin.x()) + "," + human_number(frame.origin.y()) + "," +
                             human_number(frame.origin.z()) + "; choose another frame origin or a coarser resolution");
  }
  positive(sonar_altitude, "--sonar-altitude");
  positive(sonar_turn_radius, "--sonar-turn-radius");
  if (!(sonar_overlap >= 0.0 && sonar_overlap < 1.0)) throw QuantityError("sonar overlap", " must lie in [0, 1)");
  if (!(lane_overlap >= 0.0 && lane_overlap < 1.0)) throw QuantityError("lane overlap", " must lie in [0, 1)");
  positive(camera_altitude, "--altitude");
  positive(frame_spacing_m, "--frame-spacing");
  positive(score_every_m, "--score-every");
  positive(planner.update_period_m, "--update-period");
  // A replanning step, a frame and a log row (the log rewritten whole) each
  // cost work and memory: ceilings on their counts over the budget, so that
  // a slip (1e-9 for 10) is a usage error, not a run that fills memory or
  // disk and outlasts a SIGTERM (survey(1) states them).
  auto ceiling = [&](double spacing, const char* name, double most, const char* what) {
    if (budget_m / spacing > most)
      throw UsageError(std::string(name) + " " + human_number(spacing) + " m makes more than " + human_number(most) +
                       " " + what + " over --budget " + human_number(budget_m) + " m");
  };
  ceiling(planner.update_period_m, "--update-period", 1e5, "replanning steps");
  ceiling(frame_spacing_m, "--frame-spacing", 1e6, "camera frames");
  ceiling(score_every_m, "--score-every", 1e4, "log rows");
  if (prior) multibeam.validate();
  sonar_model.validate();
  camera_model.validate();
  if (!(fast.disparity_sigma >= 0.0) || !std::isfinite(fast.disparity_sigma))
    throw QuantityError("disparity sigma", " must be 0 or positive");
  if (evidence_disparity_sigma_px && !(*evidence_disparity_sigma_px >= 0.0 && std::isfinite(*evidence_disparity_sigma_px)))
    throw QuantityError("disparity sigma px", " must be 0 or positive");
  camera.validate();
  if (camera_mode == CameraMode::rendered) matcher.validate();
  if (range_gate_m && (!(*range_gate_m >= 0.0) || !std::isfinite(*range_gate_m)))
    throw QuantityError("range gate", " must be 0 (off) or a positive distance");
  if (outlier_neighbours < 0 || outlier_neighbours > 1000) throw QuantityError("outlier neighbours", " must be 0 to 1000");
  positive(outlier_std, "--outlier-std");
  if (fast.pixel_step < 1 || fast.pixel_step > 64) throw QuantityError("pixel step", " must be 1 to 64");
  if (!(voxel >= 0.0) || !std::isfinite(voxel)) throw QuantityError("voxel", " must be 0 or a positive length");
  if (!(supersede_m >= 0.0) || !std::isfinite(supersede_m) || supersede_m > 10.0)
    throw QuantityError("supersede", " must be 0 to 10 m");
  PlannerOptions p = planner;
  p.area = a;
  p.validate();
  ScoreOptions s = scoring;
  s.evaluation.area = Area{{a.min.x(), a.min.y()}, {a.max.x(), a.max.y()}};
  s.validate();
}

std::vector<std::string> log_columns(const SurveyOptions&, const TiledScorer& scorer) {
  std::vector<std::string> columns = {"path_m", "method", "scenario", "start", "start_x_m", "start_y_m", "seed",
                                      "frames", "failed_frames", "off_terrain_frames", "observed_area_m2",
                                      "tiles_scored", "tiles_rebuilt"};
  for (const auto& c : scorer.summary_header()) columns.push_back(c == "method" ? "recon_method" : c);
  for (const char* c : {"planner", "new_ground_m2_per_m", "transit_share", "loops"}) columns.push_back(c);
  for (const char* c : {"sonar_s", "plan_s", "sense_s", "insert_s", "score_s", "wall_s"}) columns.push_back(c);
  return columns;
}

std::vector<std::string> log_values(const SurveyOptions& options, const TiledScorer& scorer, const LogRow& row,
                                    bool times) {
  auto num = [](double v) { return io::format_short(v); };
  std::vector<std::string> v = {num(row.path_m),
                                method_name(options.method),
                                options.scenario.empty() ? (options.prior ? "prior" : "no-prior") : options.scenario,
                                options.start_label,
                                num(options.start.x()),
                                num(options.start.y()),
                                std::to_string(options.camera.seed),
                                std::to_string(row.frames),
                                std::to_string(row.failed_frames),
                                std::to_string(row.off_terrain_frames),
                                num(row.observed_area_m2),
                                std::to_string(row.score.tiles_scored),
                                std::to_string(row.score.tiles_rebuilt)};
  for (auto& s : scorer.summary_values(row.score)) v.push_back(s);
  v.push_back(row.planner);
  v.push_back(row.path_m > 0.0 ? num(row.new_ground_m2 / row.path_m) : std::string());
  v.push_back(row.path_m > 0.0 ? num(row.transit_m / row.path_m) : std::string());
  v.push_back(std::to_string(row.loops));
  const StageTimes& t = row.times;
  for (double s : {t.sonar_s, t.plan_s, t.sense_s, t.insert_s, t.score_s, row.wall_s})
    v.push_back(times ? num(s) : std::string());
  return v;
}

LogFile::LogFile(std::string path, std::vector<std::string> header) : path_(std::move(path)) {
  std::ostringstream out;
  io::CsvWriter csv(out, header);
  text_ = out.str();
  const io::CommitNow now;
  io::write_file_atomically(path_, text_);
}

void LogFile::append(const std::vector<std::string>& values) {
  std::string line;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) line += ',';
    line += values[i];
  }
  text_ += line + "\n";
  const io::CommitNow now;
  io::write_file_atomically(path_, text_);
}

LogFile::LogFile(std::string path, std::string text) : path_(std::move(path)), text_(std::move(text)) {
  const io::CommitNow now;
  io::write_file_atomically(path_, text_);
}

namespace {

// Where a resumed run starts from.
struct Resume {
  map::OccupancyMap map;
  Path flown;
  const SurveyState& state;
};

SurveyResult fly(const terrain::Terrain& terrain, const SurveyOptions& options, const SurveyCallbacks& callbacks,
                 std::optional<map::OccupancyMap> prior, std::optional<Resume> resume) {
  options.validate(terrain);
  if (callbacks.checkpoint && !(callbacks.checkpoint_every_m > 0.0 && std::isfinite(callbacks.checkpoint_every_m)))
    throw QuantityError("checkpoint every", " must be a positive length");
  // The wall clock goes on from the checkpoint's.
  const auto run_start =
      Clock::now() - std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(resume ? resume->state.wall_s : 0.0));
  const Area area = options.survey_area(terrain);
  const Area eval_area{{area.min.x(), area.min.y()}, {area.max.x(), area.max.y()}};

  ScoreOptions scoring = options.scoring;
  scoring.evaluation.area = eval_area;
  scoring.evaluation.polygon = options.polygon;
  TiledScorer scorer(terrain.mesh, scoring);

  PlannerOptions planner_options = options.planner;
  planner_options.area = area;
  planner_options.polygon = options.polygon;
  // Lanes from the camera's across-track footprint at the survey altitude.
  planner_options.lane_spacing = planning::swath_line_spacing(
      options.camera_altitude, options.camera.camera.horizontal_fov() * 180.0 / M_PI,
      options.lane_overlap);
  planner_options.adaptive.altitude = options.camera_altitude;
  planner_options.adaptive.gain.camera = options.camera.camera;
  const VehicleState start{options.start, options.start_yaw};
  std::unique_ptr<Planner> planner = make_planner(options.method, planner_options, start);

  StageTimes times;
  const map::MapFrame frame = options.map_frame(terrain);
  if (prior && options.frame_origin && prior->frame().origin != *options.frame_origin)
    throw UsageError("a frame origin describes a new map; the prior map keeps its own (" +
                     human_number(prior->frame().origin.x()) + "," + human_number(prior->frame().origin.y()) + "," +
                     human_number(prior->frame().origin.z()) + ")");
  if (prior && !prior->frame().crs.empty() && !frame.crs.empty() && io::compact_crs(prior->frame().crs) != frame.crs)
    throw Error("the prior map's CRS (" + prior->frame().crs.substr(0, 80) + ") is not the terrain's (" +
                frame.crs.substr(0, 80) + ")");
  SurveyResult result{map::OccupancyMap(options.resolution, frame), {}, "budget", 0, 0};

  // Pass 1.
  auto t0 = Clock::now();
  if (resume) {
    result.map = std::move(resume->map);
    result.flown = std::move(resume->flown);
  } else if (prior) {
    result.map = std::move(*prior);
  } else if (options.prior) {
    report_progress(callbacks.progress, "sonar pass", 0, 1);
    planning::PatternOptions po;
    po.area = area;
    po.polygon = options.polygon;
    po.spacing = planning::swath_line_spacing(options.sonar_altitude, options.multibeam.swath_deg, options.sonar_overlap);
    po.turn_radius = options.sonar_turn_radius;
    po.z = options.sonar_altitude;
    const planning::PlannedPath zamboni = planning::plan_pattern(planning::Pattern::zamboni, po);
    std::vector<sim::TrackPoint> track;
    for (const auto& w : zamboni.path) track.push_back({w.position, w.yaw, w.s});
    sim::MultibeamOptions beams = options.multibeam;
    beams.altitude = options.sonar_altitude;
    const sim::Raycaster caster(terrain.mesh);
    const auto pings = sim::simulate_multibeam(terrain, caster, track, beams, nullptr, callbacks.progress);
    std::optional<map::OccupancyMap> made;
    map::NewMapOptions new_map;
    new_map.resolution = options.resolution;
    new_map.frame_origin = frame.origin;
    new_map.crs = frame.crs;
    sim::insert_pings(made, pings, options.sonar_model, new_map, callbacks.progress);
    result.map = std::move(*made);
  }
  if (!resume) times.sonar_s = seconds_since(t0);

  double flown = 0.0;
  // Ground the camera's points have fallen on (cells of kSeenCell over the
  // area), for the log's transit share.
  constexpr double kSeenCell = 0.5;
  const auto seen_nx = static_cast<std::size_t>(std::ceil((area.max.x() - area.min.x()) / kSeenCell));
  const auto seen_ny = static_cast<std::size_t>(std::ceil((area.max.y() - area.min.y()) / kSeenCell));
  std::vector<unsigned char> seen(seen_nx * seen_ny, 0);
  const double fresh_frame_m2 = options.frame_spacing_m * options.camera_altitude *
                                static_cast<double>(options.camera.camera.width) / options.camera.camera.fx;
  double transit_m = 0.0, first_observed_m2 = -1.0;
  const std::string planner_text = describe(options.method, planner_options);
  std::size_t last_score_rebuilt = 0;
  std::string progress_text;
  auto emit_row = [&] {
    const auto start_score = Clock::now();
    LogRow row;
    row.path_m = flown;
    row.frames = result.frames;
    row.failed_frames = result.failed_frames;
    row.off_terrain_frames = result.off_terrain_frames;
    // The bar names the stage while the map is scored (seconds on a large site).
    report_progress(callbacks.progress, "scoring the map at " + std::to_string(std::lround(flown)) + " m",
                    static_cast<std::size_t>(flown), static_cast<std::size_t>(options.budget_m));
    row.score = scorer.score(result.map);
    last_score_rebuilt = row.score.tiles_rebuilt;
    row.observed_area_m2 = row.score.observed_area_m2;
    if (first_observed_m2 < 0.0) first_observed_m2 = row.observed_area_m2;
    row.new_ground_m2 = row.observed_area_m2 - first_observed_m2;
    row.transit_m = transit_m;
    row.loops = planning::short_loops(result.flown, options.planner.turn_radius);
    row.planner = planner_text;
    times.score_s += seconds_since(start_score);
    row.times = times;
    row.wall_s = seconds_since(run_start);
    times = StageTimes{};
    ++result.rows;
    if (callbacks.row)
      callbacks.row(row, log_columns(options, scorer), log_values(options, scorer, row, options.log_times));
    std::ostringstream text;
    text.precision(3);
    text << "flown " << std::lround(flown) << " of " << std::lround(options.budget_m) << " m";
    const auto& rug = row.score.result.rugosity;
    if (row.score.valid && !rug.empty() && std::isfinite(rug.front().mse))
      text << ", rugosity MSE " << rug.front().mse << " (" << human_number(rug.front().size) << " m windows)";
    progress_text = text.str();
  };
  // The loop's variables a checkpoint carries (SurveyState), set from it on a resume.
  VehicleState vehicle = start;
  double next_frame = 0.0, next_score = options.score_every_m, next_snapshot = callbacks.snapshot_every_m;
  double next_checkpoint = 0.0;
  std::size_t snapshots = 0;
  bool scored_now = true;
  if (resume) {
    const SurveyState& st = resume->state;
    if (st.seen.size() != seen.size())
      throw Error("checkpoint: its transit grid has " + std::to_string(st.seen.size()) + " cells, this run's " +
                  std::to_string(seen.size()) + " (another area)");
    if (!(st.path_m >= 0.0 && st.path_m <= options.budget_m + 1e-9))
      throw Error("checkpoint: its path (" + human_number(st.path_m) + " m) lies beyond --budget");
    flown = st.path_m;
    next_frame = st.next_frame_m;
    next_score = st.next_score_m;
    next_snapshot = st.next_snapshot_m;
    next_checkpoint = st.next_checkpoint_m;
    result.frames = st.frames;
    result.failed_frames = st.failed_frames;
    // Every frame mark passed was a frame or over no terrain: the count needs no state of its own.
    result.off_terrain_frames =
        static_cast<std::size_t>(std::llround(st.next_frame_m / options.frame_spacing_m)) - result.frames;
    result.rows = st.rows;
    snapshots = st.snapshots;
    scored_now = st.scored_now;
    vehicle = st.vehicle;
    transit_m = st.transit_m;
    first_observed_m2 = st.first_observed_m2;
    seen = st.seen;
    times = st.times;
    progress_text = st.progress_text;
    planner->load_state(st.planner);
    scorer.load_state(st.scorer);
  }
  // A FIFO or a device as the cache would block the run or feed it without end (/dev/zero, /dev/full).
  if (resume) {
    // The checkpoint's scorer holds the tiles; the cache served the first row only.
  } else if (io::is_special_file(options.score_cache))
    throw Error(options.score_cache, "is not a regular file (a FIFO or a device); a score cache must be one");
  if (!options.score_cache.empty() && std::filesystem::exists(options.score_cache)) {
    try {
      if (scorer.load_state(io::read_regular_file(options.score_cache, std::uint64_t{1} << 34)) == 0 && callbacks.note)
        callbacks.note(options.score_cache + ": score cache made with other options, another terrain or another version; not used");
    } catch (const Error& e) {
      if (callbacks.note) callbacks.note(options.score_cache + ": " + e.what() + "; not used");
    }
  }
  if (!resume) emit_row();
  if (!resume && !options.score_cache.empty() && last_score_rebuilt > 0) {
    const io::CommitNow now;  // for the runs that start meanwhile, not at the end of this one
    io::write_file_atomically(options.score_cache, scorer.save_state());
  }

  // Pass 2.
  const sim::CameraSimulator simulator(terrain, options.camera);
  const sensors::StereoCalibration calibration = sensors::ideal_calibration(options.camera.camera);
  sensors::CloudOptions stereo_cloud_options;
  stereo_cloud_options.voxel = options.voxel;
  stereo_cloud_options.color = false;
  stereo_cloud_options.gate_width = options.range_gate_m.value_or(0.5 * options.camera_altitude);
  stereo_cloud_options.expected_depth = stereo_cloud_options.gate_width > 0.0 ? options.camera_altitude : 0.0;
  stereo_cloud_options.outlier_neighbours = options.outlier_neighbours;
  stereo_cloud_options.outlier_std = options.outlier_std;
  map::InsertOptions insert_options;
  insert_options.model = options.camera_model;
  insert_options.supersede_m = options.supersede_m;
  insert_options.evidence = options.camera_evidence;
  insert_options.focal_px = options.camera.camera.fx;
  insert_options.baseline_m = options.camera.camera.baseline;
  insert_options.disparity_sigma_px = options.evidence_disparity_sigma_px.value_or(options.fast.disparity_sigma);
  map::InsertReport insert_report;
  auto stop = [&] { return callbacks.stop && callbacks.stop(); };
  auto checkpoint = [&] {
    while (next_checkpoint <= flown + 1e-9) next_checkpoint += callbacks.checkpoint_every_m;
    SurveyState st;
    st.path_m = flown;
    st.next_frame_m = next_frame;
    st.next_score_m = next_score;
    st.next_snapshot_m = next_snapshot;
    st.next_checkpoint_m = next_checkpoint;
    st.frames = result.frames;
    st.failed_frames = result.failed_frames;
    st.rows = result.rows;
    st.snapshots = snapshots;
    st.scored_now = scored_now;
    st.vehicle = vehicle;
    st.transit_m = transit_m;
    st.first_observed_m2 = first_observed_m2;
    st.seen = seen;
    st.times = times;
    st.wall_s = seconds_since(run_start);
    st.progress_text = progress_text;
    st.planner = planner->save_state();
    st.scorer = scorer.save_state();
    callbacks.checkpoint(result.map, result.flown, st);
  };

  while (flown < options.budget_m - 1e-9) {
    // Between steps the loop's state is whole (SurveyState): a checkpoint
    // here resumes into the very next step.
    if (callbacks.checkpoint && flown >= next_checkpoint - 1e-9) checkpoint();
    if (stop()) {
      result.end = "stopped";
      break;
    }
    t0 = Clock::now();
    PlanStep step = planner->next(result.map, vehicle, result.flown);
    times.plan_s += seconds_since(t0);
    if (step.done || step.path.size() < 2 || !(step.path.back().s > 0.0)) {
      result.end = "done";
      break;
    }
    const double fly = std::min({step.path.back().s, options.planner.update_period_m, options.budget_m - flown});
    // The step is flown in pieces that end at the score marks, so that rows
    // fall on multiples of score_every_m whatever the planner's step lengths
    // (the path does not depend on the marks: no replanning there).
    const double step_start = flown, step_end = flown + fly;
    bool stopped = false;
    while (flown < step_end - 1e-12 && !stopped) {
      const double seg_end = std::min(step_end, next_score);
      // Frames along this piece, at the global frame spacing.
      while (next_frame <= seg_end + 1e-9) {
        if (stop()) {
          stopped = true;
          break;
        }
        const Waypoint w = waypoint_at(step.path, next_frame - step_start);
        next_frame += options.frame_spacing_m;
        const double ground = terrain.height_at(w.position.x(), w.position.y());
        if (!std::isfinite(ground)) {  // off the terrain: nothing to see
          ++result.off_terrain_frames;
          transit_m += options.frame_spacing_m;
          continue;
        }
        const Pose pose = downward_camera_pose(
            Eigen::Vector3d(w.position.x(), w.position.y(), ground + options.camera_altitude), w.yaw);
        const std::size_t frame = result.frames++;
        const std::string name = "frame " + std::to_string(frame);
        t0 = Clock::now();
        io::PointCloud cloud;
        // A frame whose sensing or insertion fails is reported, counted and
        // skipped: one bad view must not end a survey of hundreds.
        auto skip = [&](const Error& e) {
          ++result.failed_frames;
          const std::string text = (e.file().empty() ? name + ": " : std::string()) + e.what() + "; frame skipped";
          if (callbacks.warning)
            callbacks.warning(text);
          else if (callbacks.note)
            callbacks.note(text);
        };
        try {
          if (options.camera_mode == CameraMode::fast) {
            cloud = simulator.fast_cloud(pose, frame, options.fast);
            if (options.voxel > 0.0) cloud = sensors::voxel_downsample(cloud, options.voxel, name);
          } else {
            const sim::RenderedPair pair = simulator.render(pose, frame);
            cloud = sensors::stereo_to_cloud(pair.left, pair.right, calibration, pose, options.matcher,
                                             stereo_cloud_options, name)
                        .cloud;
          }
        } catch (const Error& e) {
          times.sense_s += seconds_since(t0);
          skip(e);
          continue;
        }
        // The coordinates a PCD file carries (float32, micrometres at a site's
        // extent), so that survey and the chain cam-sim | oct-insert insert the
        // very same points.
        for (auto& p : cloud.points) p = p.cast<float>().cast<double>();
        times.sense_s += seconds_since(t0);
        {
          std::size_t fresh = 0;
          for (const auto& p : cloud.points) {
            const double fx = (p.x() - area.min.x()) / kSeenCell, fy = (p.y() - area.min.y()) / kSeenCell;
            if (!(fx >= 0.0 && fy >= 0.0 && fx < static_cast<double>(seen_nx) && fy < static_cast<double>(seen_ny))) continue;
            unsigned char& cell = seen[static_cast<std::size_t>(fy) * seen_nx + static_cast<std::size_t>(fx)];
            fresh += cell == 0;
            cell = 1;
          }
          if (static_cast<double>(fresh) * kSeenCell * kSeenCell < 0.25 * fresh_frame_m2 && frame > 0)
            transit_m += options.frame_spacing_m;
        }
        if (cloud.points.empty()) continue;
        t0 = Clock::now();
        try {
          map::insert_cloud(result.map, cloud, name, insert_options, insert_report);
        } catch (const Error& e) {
          times.insert_s += seconds_since(t0);
          skip(e);
          continue;
        }
        times.insert_s += seconds_since(t0);
        // The scorer and the planner learn what the frame changed from the map.
        report_progress(callbacks.progress, progress_text, static_cast<std::size_t>(flown), static_cast<std::size_t>(options.budget_m));
      }
      if (stopped) break;
      const Path piece = sub_path(step.path, flown - step_start, seg_end - step_start);
      for (std::size_t i = result.flown.empty() ? 0 : 1; i < piece.size(); ++i) {
        Waypoint w = piece[i];
        w.s += flown;
        // The height flown: the camera altitude over the terrain under it, as the
        // frames are taken (a planner's z is its own estimate, a pattern's none).
        const double ground = terrain.height_at(w.position.x(), w.position.y());
        if (std::isfinite(ground)) w.position.z() = ground + options.camera_altitude;
        result.flown.push_back(w);
      }
      flown = seg_end;
      vehicle.position = piece.back().position.head<2>();
      vehicle.yaw = piece.back().yaw;
      scored_now = false;
      if (flown >= next_score - 1e-9) {
        emit_row();
        scored_now = true;
        while (next_score <= flown + 1e-9) next_score += options.score_every_m;
      }
    }
    if (stopped) {
      result.end = "stopped";
      break;
    }
    if (callbacks.snapshot && callbacks.snapshot_every_m > 0.0 && flown >= next_snapshot - 1e-9) {
      callbacks.snapshot(result.map, result.flown, snapshots++);
      while (next_snapshot <= flown + 1e-9) next_snapshot += callbacks.snapshot_every_m;
    }
    report_progress(callbacks.progress, progress_text, static_cast<std::size_t>(flown), static_cast<std::size_t>(options.budget_m));
  }
  if (!scored_now && result.end != "stopped") emit_row();
  return result;
}

}  // namespace

SurveyResult run_survey(const terrain::Terrain& terrain, const SurveyOptions& options, const SurveyCallbacks& callbacks,
                        std::optional<map::OccupancyMap> prior) {
  return fly(terrain, options, callbacks, std::move(prior), std::nullopt);
}

SurveyResult resume_survey(const terrain::Terrain& terrain, const SurveyOptions& options,
                           const SurveyCallbacks& callbacks, map::OccupancyMap map, Path flown,
                           const SurveyState& state) {
  return fly(terrain, options, callbacks, std::nullopt, Resume{std::move(map), std::move(flown), state});
}

}  // namespace auvsurvey::survey
