// survey: the closed survey loop (plan, fly, sense, insert, score) in one process.
#include <auvsurvey/cli/tool.hpp>
#include <auvsurvey/core/format.hpp>
#include <auvsurvey/core/warning.hpp>
#include <auvsurvey/io/file.hpp>
#include <auvsurvey/io/path.hpp>
#include <auvsurvey/io/geodetic.hpp>
#include <auvsurvey/io/mesh.hpp>
#include <auvsurvey/io/polygon.hpp>
#include <auvsurvey/map/map_set.hpp>
#include <auvsurvey/survey/checkpoint.hpp>
#include <auvsurvey/survey/survey.hpp>
#include <auvsurvey/version.hpp>

#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

using namespace auvsurvey;

namespace {

volatile std::sig_atomic_t interrupted = 0;
void on_signal(int) { interrupted = 1; }

// --resume DIR: the run's options are the checkpoint's, so they are read
// before the arguments are parsed, and its paths are taken from the folder
// the run started in. Returns the exit code of a failure, or 0.
int resumed_arguments(std::vector<std::string>& args) {
  const auto folder = survey::resume_folder(args);
  if (!folder) return 0;
  try {
    const std::string dir = std::filesystem::absolute(*folder).string();
    const survey::Checkpoint checkpoint = survey::read_checkpoint_options(dir);
    args = survey::resume_arguments(args, checkpoint.arguments);
    args.back() = dir;
    if (::chdir(checkpoint.directory.c_str()) != 0)
      throw Error(checkpoint.directory, std::string("cannot go back to the folder the run started in: ") +
                                            std::strerror(errno));
    return 0;
  } catch (const UsageError& e) {
    std::cerr << "survey: " << printable(e.what()) << '\n';
    return cli::kUsageError;
  } catch (const std::exception& e) {
    std::cerr << "survey: " << printable(e.what()) << '\n';
    return cli::kDataError;
  }
}

}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool("survey",
                 "Fly a simulated two-pass survey of a terrain in one process: an optional sonar pass, then the "
                 "camera pass planned by --method, scored against the terrain as it goes (a log row every "
                 "--score-every metres).");
  tool.name_quantity("lane overlap", "--overlap");
  CLI::App& app = tool.app();

  std::string terrain_path, method = "proposed", log_path, output, prior_map, path_out, snapshot_dir, mesh_out;
  std::string camera = "fast", recon, windows = "0.5,1,2,4";
  std::vector<double> start, area;
  bool no_prior = false, no_times = false;
  cli::CameraArgs camera_args;
  std::uint64_t seed = 1;
  std::optional<std::uint64_t> score_seed;
  survey::SurveyOptions options;
  survey::SurveyCallbacks callbacks;
  options.fast.pixel_step = 4;
  options.scoring.evaluation.icp = false;

  app.add_option("terrain", terrain_path, "Terrain: STEM or any of STEM.ply, STEM.tif, STEM.png (as cam-sim takes it)")
      ->required();
  app.add_option("--method", method, "Camera-pass planner: proposed, fb, informed, zamboni, spiral or lawnmower")
      ->check(CLI::IsMember({"proposed", "fb", "informed", "zamboni", "spiral", "lawnmower"}))->required();
  cli::add_start_option(app, start, "Start of the camera pass")->required();
  app.add_option("--budget", options.budget_m, "Camera-pass path length to fly at most, metres")
      ->check(cli::in_range(0.0, 1e6))->required();
  app.add_option("--log", log_path, "Log table to write, one row a score (CSV)")->required();
  app.add_option("-o,--output", output,
                 "Final map to write (.ot or .bt), or a new map set: a folder ending in '/', written at the end")
      ->required();
  app.add_flag("--no-prior", no_prior, "No sonar pass: the camera pass starts from an empty map");
  app.add_option("--prior-map", prior_map,
                 "Start from this map instead of flying the sonar pass (.bt/.ot, or a map set, read whole)");
  cli::MapSetArgs map_set;
  cli::add_map_set_options(app, map_set);
  double start_yaw_deg = 0.0;
  app.add_option("--start-yaw", start_yaw_deg, "")->group("");  // the old name of --start's heading (radians then)
  app.add_option("--start-label", options.start_label, "Name of the start in the log's start column")->capture_default_str();
  app.add_option("--scenario", options.scenario, "Name of the scenario in the log (default: prior or no-prior)");
  cli::add_vector_option(app, "--area", area, 4, "Survey area XMIN,YMIN,XMAX,YMAX, world metres (default: the terrain's extent)");
  std::string area_file;
  app.add_option("--area-file", area_file,
                 "Survey area as polygons (GeoJSON, shapefile or any OGR vector file, first layer), put into the "
                 "terrain's CRS: patterns are clipped to them, frontiers, goals and lanes lie inside them, and the "
                 "scores count only their samples and windows");
  app.add_option("-r,--resolution", options.resolution, "Voxel edge of the map, metres")
      ->check(cli::in_range(0.005, 10.0))->capture_default_str();
  std::vector<double> frame_origin;
  cli::add_vector_option(app, "--frame-origin", frame_origin, 3,
                         "Local frame origin X,Y,Z of the new map, world metres (default: 0 near the origin, else the "
                         "survey area's centre rounded to 100 m)");
  app.add_option("--seed", seed, "Seed of the sonar range noise, the camera noise and the score's samples")
      ->capture_default_str();
  app.add_option("--path-out", path_out, "Also write the camera pass as flown (path table)");
  app.add_option("--mesh-out", mesh_out, "Also write the last score's reconstruction, the tiles' cores joined (.ply)");
  app.add_option("--snapshot-every", callbacks.snapshot_every_m, "Write the map and path every so many metres (0: never)")
      ->capture_default_str();
  app.add_option("--snapshot-dir", snapshot_dir, "Folder for snapshots: map-NNNN.ot and path-NNNN.csv");
  app.add_flag("--no-times", no_times, "Leave the time columns of the log empty (a reproducible log)");
  double checkpoint_every = 0.0;
  std::string checkpoint_dir, resume_dir;
  app.add_option("--checkpoint-every", checkpoint_every,
                 "Write a checkpoint (map, path, the loop's state) every so many metres flown (0: never)")
      ->check(cli::non_negative())->capture_default_str();
  app.add_option("--checkpoint-dir", checkpoint_dir, "Folder of the run's checkpoint (the run's own)");
  app.add_option("--resume", resume_dir,
                 "Go on from the checkpoint in this folder, with the run's own options (give none but -q and -j)");

  const std::string pass1 = "Sonar pass";
  app.add_option("--sonar-altitude", options.sonar_altitude, "Altitude of the sonar pass, metres")
      ->check(cli::positive())->capture_default_str()->group(pass1);
  app.add_option("--sonar-turn-radius", options.sonar_turn_radius, "Turning radius of the sonar pass, metres")
      ->check(cli::positive())->capture_default_str()->group(pass1);
  cli::add_ping_rate_option(app, options.multibeam.ping_rate_hz, pass1);

  const std::string pass2 = "Camera pass";
  app.add_option("--altitude", options.camera_altitude, "Camera altitude above the seafloor, metres")
      ->check(cli::positive())->capture_default_str()->group(pass2);
  app.add_option("--frame-spacing", options.frame_spacing_m, "Metres flown between camera frames")
      ->check(cli::positive())->capture_default_str()->group(pass2);
  app.add_option("--update-period", options.planner.update_period_m, "Metres flown between replanning steps")
      ->check(cli::positive())->capture_default_str()->group(pass2);
  app.add_option("-R,--turn-radius", options.planner.turn_radius, "Turning radius of the camera pass, metres")
      ->check(cli::positive())->capture_default_str()->group(pass2);
  app.add_option("--overlap", options.lane_overlap, "Static patterns: fraction of the camera footprint shared by lanes")
      ->check(cli::in_range_below(0.0, 1.0))->capture_default_str()->group(pass2);
  cli::add_camera_options(app, camera_args, true, "", pass2);
  app.add_option("--camera", camera, "Camera simulation: fast (ray-cast depth + stereo error model) or rendered (images + SGBM)")
      ->check(CLI::IsMember({"fast", "rendered"}))->capture_default_str()->group(pass2);
  app.add_option("--pixel-step", options.fast.pixel_step, "Fast camera: every n-th pixel in each direction")
      ->check(CLI::Range(1, 64))->capture_default_str()->group(pass2);
  app.add_option("--disparity-sigma", options.fast.disparity_sigma, "Fast camera: disparity noise, pixels (as cam-sim)")
      ->check(cli::non_negative())->capture_default_str()->group(pass2);
  std::string sensor_model = "constant";
  app.add_option("--sensor-model", sensor_model,
                 "Evidence of each camera return: constant (stock OctoMap) or stereo (weighted by the depth error "
                 "z^2 sigma_d / (f b), as oct-insert)")
      ->check(CLI::IsMember({"constant", "stereo"}))->capture_default_str()->group(pass2);
  double evidence_sigma = 0.0;
  app.add_option("--disparity-sigma-px", evidence_sigma,
                 "Stereo sensor model: disparity error, pixels (default: the fast camera's --disparity-sigma)")
      ->check(cli::non_negative())->group(pass2);
  app.add_option("--supersede", options.supersede_m,
                 "Camera evidence replaces the map's within this distance of its first hits in a column, metres (0: off)")
      ->check(cli::in_range(0.0, 10.0))->capture_default_str()->group(pass2);
  app.add_option("--voxel", options.voxel, "VoxelGrid leaf of each frame's cloud, metres (0: every point)")
      ->check(cli::non_negative())->capture_default_str()->group(pass2);

  const std::string stereo = "Rendered camera (SGBM and the cloud's filters, as stereo2cloud)";
  app.add_option("--uniqueness", options.matcher.uniqueness, "SGBM uniqueness ratio, percent")
      ->check(CLI::Range(0, 100))->capture_default_str()->group(stereo);
  app.add_option("--speckle-window", options.matcher.speckle_window, "Speckle filter: largest blob removed, pixels (0: off)")
      ->check(CLI::Range(0, 1 << 20))->capture_default_str()->group(stereo);
  app.add_option("--speckle-range", options.matcher.speckle_range, "Speckle filter: disparity variation within a blob, pixels")
      ->check(CLI::Range(0, 1 << 20))->capture_default_str()->group(stereo);
  app.add_option("--lr-check", options.matcher.lr_check, "Left-right consistency check: tolerance in pixels (negative: off)")
      ->capture_default_str()->group(stereo);
  double range_gate = 0.0;
  app.add_option("--range-gate", range_gate,
                 "Keep points whose depth lies within this many metres of --altitude (default: half of it; 0: off)")
      ->check(cli::non_negative())->group(stereo);
  app.add_option("--outlier-neighbours", options.outlier_neighbours,
                 "Statistical outlier filter: neighbours of each point (0: off)")
      ->check(CLI::Range(0, 1000))->capture_default_str()->group(stereo);
  app.add_option("--outlier-std", options.outlier_std,
                 "Statistical outlier filter: drop points beyond the mean neighbour distance plus this many s.d.")
      ->check(cli::positive())->capture_default_str()->group(stereo);

  const std::string plan = "Adaptive planners (proposed, fb, informed; as plan-path)";
  app.add_option("--cell", options.planner.adaptive.cell, "Planning cell edge, metres")
      ->check(cli::positive())->capture_default_str()->group(plan);
  app.add_option("--alpha", options.planner.adaptive.alpha, "Proposed: weight of path length")
      ->check(cli::positive())->capture_default_str()->group(plan);
  app.add_option("--beta", options.planner.adaptive.beta, "Proposed: weight of missed information gain (0: shortest path)")
      ->check(cli::non_negative())->capture_default_str()->group(plan);
  cli::add_rugosity_window_option(app, options.planner.adaptive.rugosity_window_m, "Ranking frontiers and the prior: ", plan);
  std::string top;
  cli::add_top_option(app, top, "", plan);
  app.add_option("--rank-distance", options.planner.adaptive.rank_distance_m,
                 "Proposed: rank by (rugosity - 1) D / (path length + D), D metres (0: by rugosity alone, the paper's)")
      ->check(cli::non_negative())->capture_default_str()->group(plan);
  app.add_option("--lane-segment", options.planner.informed.segment_m, "Informed: length of a lane segment, metres")
      ->check(cli::positive())->capture_default_str()->group(plan);
  app.add_option("--two-opt-span", options.planner.informed.two_opt_span_m,
                 "Informed: longest run of the plan a 2-opt move reverses, metres (0: no 2-opt)")
      ->check(cli::non_negative())->capture_default_str()->group(plan);
  app.add_option("--correction-block", options.planner.informed.correction_block_m,
                 "Informed: blocks in which the camera's disagreement with the prior scales the values, metres (0: off)")
      ->check(cli::non_negative())->capture_default_str()->group(plan);
  std::string rank_tolerance = "0";
  app.add_option("--rank-tolerance", rank_tolerance,
                 "Proposed: frontier rugosities this close to the best are ties, nearest first: a rugosity difference "
                 "(0: every difference counts, the paper's), or auto (3 robust standard deviations of flat ground's)")
      ->capture_default_str()->group(plan);
  std::string rank_rugosity = "frontier";
  app.add_option("--rank-rugosity", rank_rugosity,
                 "Proposed: a frontier segment's rugosity, beyond it (the prior's) or at its cells (the camera's)")
      ->check(CLI::IsMember({"beyond", "frontier"}))->capture_default_str()->group(plan);
  std::string loops = "avoid";
  cli::add_loops_option(app, loops, plan);
  app.add_option("--stride", options.planner.adaptive.gain.stride, "Proposed: a gain ray every STRIDE pixels")
      ->check(CLI::Range(1, 16384))->capture_default_str()->group(plan);
  std::string gain = "footprint";
  app.add_option("--gain", gain, "Proposed: information gain: footprint (approximate, every cell at once) or exact (ray cast)")
      ->check(CLI::IsMember({"footprint", "exact"}))->capture_default_str()->group(plan);

  const std::string score = "Scoring (as mesh-eval)";
  app.add_option("--score-every", options.score_every_m, "Metres flown between log rows")
      ->check(cli::positive())->capture_default_str()->group(score);
  app.add_option("--tile", options.scoring.tile_m, "Tile edge of the incremental score, metres (0: whole area at once)")
      ->check(cli::non_negative())->capture_default_str()->group(score);
  app.add_option("--tile-margin", options.scoring.margin_m, "Overlap margin around each tile, metres")
      ->check(cli::non_negative())->capture_default_str()->group(score);
  cli::add_recon_option(app, recon, score);
  std::string score_top;
  cli::add_score_top_option(app, score_top, score);
  app.add_option("--score-seed", score_seed,
                 "Seed of the score's surface samples (default: --seed); one value across runs scores them alike")
      ->group(score);
  app.add_option("--samples", options.scoring.evaluation.samples, "Surface samples per direction over the whole area")
      ->check(CLI::Range(3, 100000000))->capture_default_str()->group(score);
  app.add_option("--score-cache", options.score_cache,
                 "File of scored tiles: read before the first score, written after it (runs from one prior score it once)")
      ->group(score);
  app.add_option("--windows", windows, "Rugosity window sizes, metres, comma-separated")->capture_default_str()->group(score);

  tool.add_threads_option();
  tool.add_progress_option();

  std::vector<std::string> args(argv + 1, argv + argc);
  if (const int failed = resumed_arguments(args)) return failed;
  std::vector<char*> arg_pointers = {argv[0]};
  for (std::string& a : args) arg_pointers.push_back(a.data());
  arg_pointers.push_back(nullptr);

  const int code = tool.run(static_cast<int>(args.size() + 1), arg_pointers.data(), [&] {
    options.planner.adaptive.gain.method = metrics::gain_method_from_name(gain);
    for (const std::string* out : {&output, &log_path, &path_out, &mesh_out, &options.score_cache})
      if (*out == "-") throw UsageError("--log, --output and --path-out must name files");
    const bool output_set = map::MapSet::names_map_set(output);
    const bool prior_set = !prior_map.empty() && map::MapSet::names_map_set(prior_map);
    {
      // No output over the terrain's files, the prior or the cache, none on another (the score cache is both).
      std::vector<io::NamedPath> in = {{"--score-cache", options.score_cache}};
      for (const std::string& f : terrain::terrain_files(terrain_path)) in.push_back({"terrain", f});
      if (!prior_map.empty()) in.push_back({"--prior-map", prior_map});
      if (!area_file.empty()) in.push_back({"--area-file", area_file});
      // prior.ot and out.bt share prior.frame, which -o rewrites with the same frame.
      if (!prior_map.empty() && !prior_set && map::frame_sidecar_path(prior_map) != map::frame_sidecar_path(output))
        in.push_back({"--prior-map", map::frame_sidecar_path(prior_map)});
      io::check_run_paths(in, {{"-o", output}, {"the frame of -o", output_set ? std::string() : map::frame_sidecar_path(output)}, {"--log", log_path},
                               {"--path-out", path_out}, {"--mesh-out", mesh_out}, {"the CRS of --mesh-out", io::crs_sidecar_path(mesh_out)},
                               {"--score-cache", options.score_cache}});
    }
    if (!mesh_out.empty() && io::extension(mesh_out) != "ply") throw UsageError("--mesh-out must name a .ply file");
    if (output_set) {
      map::check_new_map_set_folder(output);
    } else {
      map::map_format_for(output);
      if (map_set.given())
        throw UsageError("--tile-edge and --margin describe a map set; " + output + " is one map (a map set's name ends in '/')");
    }
    if (no_prior && !prior_map.empty()) throw UsageError("--no-prior and --prior-map contradict each other");
    if (!frame_origin.empty() && !prior_map.empty())
      throw UsageError("--frame-origin describes a new map; --prior-map keeps its own frame");
    if (!frame_origin.empty()) options.frame_origin = Eigen::Vector3d(frame_origin[0], frame_origin[1], frame_origin[2]);
    if (callbacks.snapshot_every_m < 0.0) throw UsageError("--snapshot-every must be 0 or positive");
    if (callbacks.snapshot_every_m > 0.0 && snapshot_dir.empty()) throw UsageError("--snapshot-every needs --snapshot-dir");
    // Two files a snapshot: a ceiling on their count, as survey(1) states.
    if (callbacks.snapshot_every_m > 0.0 && options.budget_m / callbacks.snapshot_every_m > 1000.0)
      throw UsageError("--snapshot-every " + human_number(callbacks.snapshot_every_m) +
                       " m makes more than 1000 snapshots over --budget " + human_number(options.budget_m) + " m");
    if ((checkpoint_every > 0.0) != !checkpoint_dir.empty())
      throw UsageError("--checkpoint-every and --checkpoint-dir go together");
    if (checkpoint_every > 0.0 && options.budget_m / checkpoint_every > 1000.0)
      throw UsageError("--checkpoint-every " + human_number(checkpoint_every) +
                       " m makes more than 1000 checkpoints over --budget " + human_number(options.budget_m) + " m");
    if (!checkpoint_dir.empty()) {
      for (const std::string* out : {&output, &log_path, &path_out, &mesh_out})
        if (!out->empty() && std::filesystem::weakly_canonical(std::filesystem::absolute(*out)).parent_path() ==
                                 std::filesystem::weakly_canonical(std::filesystem::absolute(checkpoint_dir)))
          throw UsageError(*out + " lies in --checkpoint-dir, which is the checkpoint's own");
      // A fresh run must not overwrite a checkpoint a stopped run may need.
      if (resume_dir.empty() && survey::has_checkpoint(checkpoint_dir))
        throw UsageError("--checkpoint-dir " + checkpoint_dir + " holds a checkpoint: go on with survey --resume " +
                         checkpoint_dir + ", or remove it");
    }
    std::optional<survey::CheckpointLock> checkpoint_lock;
    if (!checkpoint_dir.empty()) checkpoint_lock.emplace(checkpoint_dir);
    std::optional<survey::StoredCheckpoint> resumed;
    if (!resume_dir.empty()) resumed = survey::read_checkpoint(resume_dir);
    if (camera == "rendered" && (app.count("--pixel-step") || app.count("--disparity-sigma")))
      throw UsageError("--pixel-step and --disparity-sigma apply to --camera fast");
    for (const char* o : {"--uniqueness", "--speckle-window", "--speckle-range", "--lr-check", "--range-gate",
                          "--outlier-neighbours", "--outlier-std"})
      if (camera != "rendered" && app.count(o)) throw UsageError(std::string(o) + " applies to --camera rendered");
    if (app.count("--range-gate")) options.range_gate_m = range_gate;
    options.camera_evidence = map::parse_evidence_model(sensor_model);
    options.planner.adaptive.rugosity_top = metrics::parse_top_surface(top);
    options.planner.adaptive.rank_rugosity = planning::parse_rank_rugosity(rank_rugosity);
    options.planner.adaptive.rank_tolerance = planning::parse_rank_tolerance(rank_tolerance);
    options.planner.adaptive.avoid_loops = loops == "avoid";
    if (app.count("--disparity-sigma-px")) {
      if (options.camera_evidence != map::EvidenceModel::stereo)
        throw UsageError("--disparity-sigma-px needs --sensor-model stereo");
      options.evidence_disparity_sigma_px = evidence_sigma;
    }
    options.method = survey::parse_method(method);
    options.log_times = !no_times;
    options.prior = !no_prior;
    options.start = Eigen::Vector2d(start[0], start[1]);
    options.start_yaw = cli::start_heading_rad(start);
    if (app.count("--start-yaw")) {
      if (start.size() > 2) throw UsageError("--start-yaw and a heading in --start: give --start X,Y,HEADING alone");
      warn("--start-yaw is the old name of --start's heading, and was radians: give --start X,Y,HEADING in degrees");
      options.start_yaw = start_yaw_deg * M_PI / 180.0;
    }
    if (!area.empty()) options.area = Area{{area[0], area[1]}, {area[2], area[3]}};
    options.camera_mode = camera == "fast" ? survey::CameraMode::fast : survey::CameraMode::rendered;
    // The camera as cam-sim makes it from the same options, so both draw the same rays.
    options.camera.camera = camera_args.model();
    options.camera.exposure_range = options.camera_altitude;
    options.camera.seed = options.multibeam.seed = options.scoring.evaluation.seed = seed;
    if (score_seed) options.scoring.evaluation.seed = *score_seed;
    options.scoring.evaluation.reconstruction.method = eval::parse_reconstruction_method(recon);
    options.scoring.top = metrics::parse_top_surface(score_top);
    options.scoring.evaluation.window_sizes = cli::parse_window_sizes(windows);

    const terrain::Terrain terrain = terrain::load_terrain(terrain_path);
    if (!area_file.empty())
      options.polygon = std::make_shared<const io::PolygonArea>(
          io::read_polygon_area(area_file, io::compact_crs(terrain.dem.crs_wkt)));
    options.validate(terrain);
    // The planner is made before any work too: a method this build lacks fails here.
    survey::make_planner(options.method, [&] {
      survey::PlannerOptions p = options.planner;
      p.area = options.survey_area(terrain);
      return p;
    }(), {options.start, options.start_yaw});
    const std::uint64_t terrain_key = checkpoint_dir.empty() ? 0 : survey::terrain_fingerprint(terrain);
    if (resumed && resumed->checkpoint.version != kVersion)
      throw Error(resume_dir, "checkpoint made by auvsurvey " + resumed->checkpoint.version + ", not " + kVersion);
    if (resumed && resumed->checkpoint.terrain != terrain_key)
      throw Error(terrain_path, "is not the terrain the checkpoint in " + resume_dir + " was made over");
    std::optional<map::OccupancyMap> prior;
    if (!prior_map.empty() && !resumed)
      prior = prior_set ? map::MapSet::open(prior_map).merged() : map::OccupancyMap::read(prior_map);

    std::optional<survey::LogFile> log;
    io::TriangleMesh last_mesh;
    callbacks.row = [&](const survey::LogRow& row, const std::vector<std::string>& header,
                        const std::vector<std::string>& values) {
      if (!log) log.emplace(log_path, header);
      log->append(values);
      if (!mesh_out.empty()) last_mesh = row.score.result.reconstruction.mesh;
    };
    if (resumed) {
      log.emplace(log_path, resumed->checkpoint.log);
      last_mesh = resumed->checkpoint.mesh;
    }
    std::size_t next_checkpoint = resumed ? resumed->checkpoint.index + 1 : 0;
    callbacks.checkpoint_every_m = checkpoint_every;
    if (!checkpoint_dir.empty()) {
      callbacks.checkpoint = [&, run_arguments = survey::stored_arguments(args),
                              started_in = std::filesystem::current_path().string()](
                                 const map::OccupancyMap& map, const Path& path, const survey::SurveyState& state) {
        survey::Checkpoint c;
        c.index = next_checkpoint++;
        c.arguments = run_arguments;
        c.directory = started_in;
        c.version = kVersion;
        c.terrain = terrain_key;
        c.log = log ? log->text() : std::string();
        if (!mesh_out.empty()) c.mesh = last_mesh;
        c.state = state;
        survey::write_checkpoint(checkpoint_dir, std::move(c), map, path);
      };
    }
    callbacks.progress = tool.progress();
    callbacks.note = [&](const std::string& text) { tool.note(text); };
    callbacks.warning = [](const std::string& text) { warn(text); };
    callbacks.stop = [] { return interrupted != 0; };
    if (!snapshot_dir.empty()) {
      callbacks.snapshot = [&](const map::OccupancyMap& map, const Path& path, std::size_t i) {
        std::filesystem::create_directories(snapshot_dir);
        char name[32];
        std::snprintf(name, sizeof name, "%04zu", i);
        map.write((std::filesystem::path(snapshot_dir) / ("map-" + std::string(name) + ".ot")).string());
        io::write_path_file((std::filesystem::path(snapshot_dir) / ("path-" + std::string(name) + ".csv")).string(), path);
      };
    }
    // Not SA_RESTART: an open or a write that waits (a FIFO as --log with no
    // reader) returns and fails the run, rather than going on waiting deaf.
    struct sigaction stop_action {};
    stop_action.sa_handler = on_signal;
    sigemptyset(&stop_action.sa_mask);
    sigaction(SIGINT, &stop_action, nullptr);
    sigaction(SIGTERM, &stop_action, nullptr);
    // A set's grid is checked before the run.
    std::optional<map::MapSetIndex> set_grid;
    if (output_set) {
      const std::optional<map::MapSetIndex> like =
          prior_set ? std::optional(map::MapSet::open(prior_map).index()) : std::nullopt;
      set_grid = map::new_map_set_grid(
          resumed ? resumed->map->resolution() : prior ? prior->resolution() : options.resolution,
          map_set.tile_edge_option->count() ? std::optional(map_set.tile_edge) : std::nullopt,
          map_set.margin_option->count() ? std::optional(map_set.margin) : std::nullopt, like ? &*like : nullptr);
    }
    const survey::SurveyResult result =
        resumed ? survey::resume_survey(terrain, options, callbacks, std::move(*resumed->map), std::move(resumed->path),
                                        resumed->checkpoint.state)
                : survey::run_survey(terrain, options, callbacks, std::move(prior));
    if (output_set) {
      map::write_map_as_set(result.map, output, *set_grid);
    } else {
      result.map.write(output);
    }
    if (!path_out.empty()) io::write_path_file(path_out, result.flown);
    if (!mesh_out.empty() && !last_mesh.faces.empty()) {
      io::write_ply(mesh_out, last_mesh);
      if (!result.map.frame().crs.empty()) io::write_crs_sidecar(mesh_out, result.map.frame().crs);
    }
    tool.note("flew " + human_number(result.flown.empty() ? 0.0 : result.flown.back().s) + " m, " +
              std::to_string(result.frames) + " frames" +
              (result.failed_frames ? " (" + std::to_string(result.failed_frames) + " failed, skipped)" : "") +
              (result.off_terrain_frames
                   ? ", " + std::to_string(result.off_terrain_frames) + " frame marks over no terrain (no frame)"
                   : "") +
              ", " +
              std::to_string(result.rows) + " log rows; ended: " +
              result.end);
    if (result.end == "stopped") interrupted = 2;
  });
  // A signal that ended the run, cleanly or by failing what it interrupted.
  return code != cli::kUsageError && interrupted ? 130 : code;
}
