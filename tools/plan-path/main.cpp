// plan-path: coverage patterns (Zamboni racetrack, lawnmower, spiral) and one
// replanning step of the adaptive planners (the paper's proposed method, FB,
// and informed, which plans the whole pass over the prior) as path tables.
#include <auvsurvey/core/format.hpp>
#include <auvsurvey/cli/tool.hpp>
#include <auvsurvey/io/csv.hpp>
#include <auvsurvey/io/file.hpp>
#include <auvsurvey/io/path.hpp>
#include <auvsurvey/io/polygon.hpp>
#include <auvsurvey/io/vector.hpp>
#include <auvsurvey/planning/adaptive.hpp>
#include <auvsurvey/planning/informed.hpp>
#include <auvsurvey/planning/map_set_step.hpp>
#include <auvsurvey/planning/maps_cache.hpp>
#include <auvsurvey/planning/patterns.hpp>

#include <cmath>
#include <memory>

using namespace auvsurvey;

int main(int argc, char** argv) {
  cli::Tool tool("plan-path",
                 "Plan an AUV survey path over a rectangular area (a coverage pattern, or one replanning step of an "
                 "adaptive planner over a map) and write it as a path table (CSV).");
  CLI::App& app = tool.app();

  std::string pattern, method, input, output = "-", lanes_along = "auto", explain;
  std::vector<double> area, start;
  planning::PatternOptions options;
  planning::AdaptiveOptions adaptive;
  double altitude = defaults::kSonarAltitudeM, swath_deg = defaults::kSwathDeg, overlap = defaults::kLaneOverlap;
  cli::CameraArgs camera;
  bool inward = false;
  auto* pattern_opt = app.add_option("-p,--pattern", pattern, "Coverage pattern: zamboni (the default), lawnmower, spiral")
                          ->check(CLI::IsMember({"zamboni", "lawnmower", "spiral"}));
  auto* method_opt =
      app.add_option("-m,--method", method, "Adaptive planner, one replanning step over MAP: proposed, fb, informed")
          ->check(CLI::IsMember({"proposed", "fb", "informed"}))->excludes(pattern_opt);
  app.add_option("map", input,
                 "With --method: the map (.bt or .ot by content, '-': stdin), or a map set (a folder ending in '/' or "
                 "holding index.mapset: only the tiles the step reads are read); none: an empty map (no prior, first step)");
  cli::add_vector_option(app, "--area", area, 4,
                         "Survey area X_MIN,Y_MIN,X_MAX,Y_MAX in world metres (with --area-file: within it)");
  std::string area_file;
  app.add_option("--area-file", area_file,
                 "Survey area as polygons (GeoJSON, shapefile or any OGR vector file, first layer), put into the map's "
                 "CRS: patterns are clipped to them, frontiers, goals and lanes lie inside them");
  cli::add_start_option(app, start, "Vehicle (--method: required; spiral: its centre, no heading)");
  app.add_option("-o,--output", output, "Path table to write ('-': stdout)")->capture_default_str();
  std::string path_geojson;
  app.add_option("--path-geojson", path_geojson,
                 "With --method, also write the path as a GeoJSON line in the map's CRS, for GIS");
  app.add_option("-s,--spacing", options.spacing,
                 "Patterns: largest distance between lines in metres (default: the swath at --altitude, less --overlap)");
  app.add_option("--altitude", altitude,
                 "Patterns: sensor altitude for the default spacing and --z (default " +
                     io::format_double(defaults::kSonarAltitudeM) + ", the sonar pass's); methods: camera altitude above "
                     "the local top surface (default " + io::format_double(defaults::kCameraAltitudeM) +
                     ", the camera pass's), metres");
  app.add_option("--swath", swath_deg,
                 "Patterns: full across-track angle of the sensor, degrees (the sonar swath, or a camera's field of view)")
      ->capture_default_str();
  app.add_option("--overlap", overlap, "Patterns: fraction of a swath shared by neighbouring lines")->capture_default_str();
  app.add_option("-R,--turn-radius", options.turn_radius,
                 "Vehicle turning radius in metres (default " + io::format_double(defaults::kSonarTurnRadiusM) +
                     " for patterns, the sonar pass's; " + io::format_double(defaults::kCameraTurnRadiusM) +
                     " for methods, the camera pass's; methods: 0 flies the grid path's corners)");
  app.add_option("--z", options.z, "Patterns: z of every waypoint in world metres (default: --altitude)");
  app.add_option("--step", options.step, "Largest distance between waypoints in metres")->capture_default_str();
  app.add_option("--lanes-along", lanes_along, "Zamboni, lawnmower: lane direction: x, y, or auto (the longer side)")
      ->check(CLI::IsMember({"auto", "x", "y"}))->capture_default_str();
  app.add_flag("--inward", inward, "Spiral: fly it from the outside in, ending at --start");
  // The adaptive planners (see plan-path(1) for the method and the cost form).
  app.add_option("--cell", adaptive.cell, "Methods: planning cell edge, metres")->capture_default_str();
  std::string gain = "footprint";
  app.add_option("--gain", gain,
                 "Proposed: information gain: footprint (approximate, every cell at once) or exact (ray cast)")
      ->check(CLI::IsMember({"footprint", "exact"}))->capture_default_str();
  app.add_option("--gain-cell", adaptive.gain_cell,
                 "Proposed, exact gain: distance between gain views, metres (a planning cell takes the nearest "
                 "view's gain)")
      ->capture_default_str();
  app.add_option("--alpha", adaptive.alpha, "Proposed: weight of path length")->capture_default_str();
  app.add_option("--beta", adaptive.beta, "Proposed: weight of missed information gain (0: shortest path)")
      ->capture_default_str();
  app.add_option("--update-period", adaptive.update_period_m,
                 "Methods: metres flown before the next replanning; the path is cut there")
      ->capture_default_str();
  double horizon = 0.0;
  app.add_option("--horizon", horizon,
                 "Proposed, fb: plan within this many metres of the vehicle (a square grown to whole planning tiles, "
                 "doubled while it holds no frontier), reading only the map there; 0: the whole area")
      ->capture_default_str();
  cli::add_rugosity_window_option(app, adaptive.rugosity_window_m, "Methods: ");
  std::string top;
  cli::add_top_option(app, top, "Methods: ");
  app.add_option("--surface-radius", adaptive.surface_radius,
                 "Methods: the local top surface is the highest within this many metres (a square)")
      ->capture_default_str();
  app.add_option("--unknown-z", adaptive.unknown_surface_z,
                 "Methods: top surface z assumed where the map knows none in the area, metres")
      ->capture_default_str();
  app.add_option("--min-cluster", adaptive.min_cluster_cells, "Methods: smallest frontier cluster kept, cells")
      ->check(cli::positive())->capture_default_str();
  app.add_option("--segment", adaptive.segment_m,
                 "Methods: frontier clusters are split into segments by squares of this edge, metres (0: whole)")
      ->capture_default_str();
  app.add_option("--rank-distance", adaptive.rank_distance_m,
                 "Proposed: rank by (rugosity - 1) D / (path length + D), D metres (0: by rugosity alone, the paper's)")
      ->capture_default_str();
  std::string rank_tolerance = "0";
  app.add_option("--rank-tolerance", rank_tolerance,
                 "Proposed: frontier rugosities this close to the best are ties, nearest first: a rugosity difference "
                 "(0: every difference counts, the paper's), or auto (3 robust standard deviations of flat ground's)")
      ->capture_default_str();
  std::string rank_rugosity = "frontier";
  app.add_option("--rank-rugosity", rank_rugosity,
                 "Proposed: a frontier segment's rugosity, beyond it (the prior's) or at its cells (the camera's)")
      ->check(CLI::IsMember({"beyond", "frontier"}))->capture_default_str();
  std::string lanes = "on";
  app.add_option("--lanes", lanes, "Methods: the leg beyond the goal may run along the frontier one lane over: on, off")
      ->check(CLI::IsMember({"on", "off"}))->capture_default_str();
  std::string loops = "avoid";
  cli::add_loops_option(app, loops);
  app.add_option("--observed-p", adaptive.observed.observed_p,
                 "Methods: probability a column's surface needs to count as camera-observed")
      ->capture_default_str();
  app.add_option("--free-p", adaptive.observed.free_p,
                 "Methods: probability below which a voxel above the surface is known free")
      ->capture_default_str();
  app.add_option("--clearance", adaptive.observed.clearance_m,
                 "Methods: known-free water needed above an observed surface, metres")
      ->capture_default_str();
  cli::add_camera_options(app, camera, false, "Proposed, the gain's ");
  app.add_option("--stride", adaptive.gain.stride, "Proposed: cast a gain ray every STRIDE pixels in each direction")
      ->capture_default_str();
  app.add_option("--max-range", adaptive.gain.max_range, "Proposed: gain rays longer than this meet nothing, metres")
      ->capture_default_str();
  app.add_option("--explain", explain,
                 "Methods: write the frontier cells, ranked cluster goals and the chosen path's cost terms (CSV); "
                 "informed: the planned lane segments in flying order");
  planning::InformedOptions informed;
  std::string prior_map;
  bool whole_plan = false;
  app.add_option("--lane-segment", informed.segment_m, "Informed: length of a lane segment, metres")
      ->capture_default_str();
  app.add_option("--two-opt-span", informed.two_opt_span_m,
                 "Informed: longest run of the plan a 2-opt move reverses, metres (0: no 2-opt)")
      ->capture_default_str();
  app.add_option("--correction-block", informed.correction_block_m,
                 "Informed: blocks in which the camera's disagreement with --prior-map scales the values, metres (0: off)")
      ->capture_default_str();
  app.add_option("--prior-map", prior_map,
                 "Informed: the map before the camera pass (.bt/.ot), to tell where the camera disagrees with it");
  app.add_flag("--whole-plan", whole_plan, "Informed: write the whole plan, not only its first update period");
  std::string maps_cache;
  app.add_option("--maps-cache", maps_cache,
                 "Informed on a map set: keep each block's 2D maps (of MAP and --prior-map) in this folder, made if "
                 "missing, so that the next step reads again only the blocks whose tiles changed");
  app.add_option("--plan-length", informed.horizon_m,
                 "Informed: plan about this much path, metres: the greedy order stops at the first segment past it, "
                 "so the plan overshoots by up to one segment (default: the whole pass)")
      ->check(cli::positive());

  return tool.run(argc, argv, [&] {
    // The table, and with --path-geojson the same waypoints as a GIS line.
    const auto write_path = [&](const Path& path, const std::string& crs) {
      if (!path_geojson.empty()) {
        if (path_geojson == output) throw UsageError("--path-geojson and -o name the same file");
        std::vector<Eigen::Vector3d> points;
        for (const auto& w : path) points.push_back(w.position);
        io::write_path_geojson(path_geojson, points, crs);
      }
      io::write_path_file(output, path);
    };
    const bool adaptive_mode = method_opt->count() > 0;
    for (const char* name : {"--cell", "--gain", "--gain-cell", "--alpha", "--beta", "--update-period", "--rugosity-window", "--top", "--surface-radius",
                             "--unknown-z", "--min-cluster", "--segment", "--rank-distance", "--rank-rugosity", "--lanes", "--loops", "--observed-p", "--free-p",
                             "--clearance", "--width", "--height", "--hfov", "--stride", "--max-range", "--explain", "--horizon"})
      if (!adaptive_mode && app.count(name)) throw UsageError(std::string(name) + " needs --method");
    for (const char* name : {"--lane-segment", "--two-opt-span", "--correction-block", "--prior-map", "--whole-plan",
                             "--plan-length", "--maps-cache"})
      if (method != "informed" && app.count(name)) throw UsageError(std::string(name) + " applies to --method informed");
    if (method == "informed" && app.count("--horizon")) throw UsageError("--horizon applies to --method proposed and fb");
    const double heading = cli::start_heading_rad(start);
    if (area.empty() && area_file.empty()) throw UsageError("--area or --area-file is required");
    // The polygons in the map's CRS (patterns read no map: as the file gives them).
    auto read_polygons = [&](const std::string& crs) {
      std::optional<Area> within;
      if (!area.empty()) within = Area{{area[0], area[1]}, {area[2], area[3]}};
      auto polygons = std::make_shared<const io::PolygonArea>(io::read_polygon_area(area_file, crs));
      const Area box = planning::polygon_bounds(*polygons, within);
      area = {box.min.x(), box.min.y(), box.max.x(), box.max.y()};
      tool.note(std::to_string(polygons->polygons.size()) + " polygon" + (polygons->polygons.size() == 1 ? "" : "s") +
                " of " + human_number(polygons->area()) + " m2 from " + io::display_name(area_file));
      return polygons;
    };
    if (!adaptive_mode) {
      if (!input.empty()) throw UsageError("a map is read only with --method (patterns need none)");
      if (pattern.empty()) pattern = "zamboni";
      for (const char* name : {"--start", "--inward"})
        if (pattern != "spiral" && app.count(name)) throw UsageError(std::string(name) + " applies to the spiral only");
      if (!area_file.empty()) options.polygon = read_polygons("");
      options.area = {{area[0], area[1]}, {area[2], area[3]}};
      if (!app.count("--spacing")) options.spacing = planning::swath_line_spacing(altitude, swath_deg, overlap);
      if (!app.count("--z")) options.z = altitude;
      options.axis = lanes_along == "x" ? planning::LaneAxis::x
                     : lanes_along == "y" ? planning::LaneAxis::y
                                          : planning::LaneAxis::automatic;
      if (start.size() > 2) throw UsageError("--start: the spiral takes its centre X,Y, no heading");
      if (!start.empty()) options.start = Eigen::Vector2d(start[0], start[1]);
      options.inward = inward;
      const auto kind = pattern == "lawnmower" ? planning::Pattern::lawnmower
                        : pattern == "spiral"  ? planning::Pattern::spiral
                                               : planning::Pattern::zamboni;
      const planning::PlannedPath planned = planning::plan_pattern(kind, options);
      write_path(planned.path, "");  // a pattern has no map, so no CRS
      const std::string lines = pattern == "spiral" ? " legs " : " lanes ";
      tool.note(pattern + ": " + std::to_string(planned.lanes) + lines + human_number(planned.lane_spacing) +
                " m apart, path length " + human_number(planned.length()) + " m, " +
                std::to_string(planned.path.size()) + " waypoints, " + std::to_string(planned.loop_turns) +
                " loop turns" +
                (options.polygon ? ", " + std::to_string(planned.transits) + " transits outside the polygons" : ""));
      return;
    }

    if (start.empty()) throw UsageError("--method needs --start X,Y[,HEADING]");
    for (const char* name : {"--spacing", "--swath", "--overlap", "--z", "--lanes-along", "--inward"})
      if (app.count(name)) throw UsageError(std::string(name) + " applies to patterns only");
    if (!input.empty()) io::refuse_output_over_input(output, input);
    if (!explain.empty() && !input.empty()) io::refuse_output_over_input(explain, input);
    if (!prior_map.empty()) {
      io::refuse_output_over_input(output, prior_map);
      if (!explain.empty()) io::refuse_output_over_input(explain, prior_map);
    }
    if (!explain.empty() && explain == output && output != "-") throw UsageError("--explain and -o name the same file");
    if (explain == "-" && output == "-") throw UsageError("--explain and -o cannot both be stdout");
    adaptive.rugosity_top = metrics::parse_top_surface(top);
    {
      const double baseline = adaptive.gain.camera.baseline;  // the gain casts rays from the left camera only
      camera.baseline = baseline;
      adaptive.gain.camera = camera.model();
    }
    adaptive.gain.method = metrics::gain_method_from_name(gain);
    adaptive.lanes = lanes == "on";
    adaptive.avoid_loops = loops == "avoid";
    adaptive.rank_rugosity = planning::parse_rank_rugosity(rank_rugosity);
    adaptive.rank_tolerance = planning::parse_rank_tolerance(rank_tolerance);
    // No map: a survey without a prior, before the camera has seen anything.
    // A map set is read a few tiles at a time, where the step reads.
    std::optional<map::MapSet> set;
    if (!input.empty() && input != "-" && map::MapSet::names_map_set(input)) set = map::MapSet::open(input);
    const map::OccupancyMap occupancy =
        input.empty() || set ? map::OccupancyMap(0.1) : map::OccupancyMap::read(input);
    const std::string crs = set ? set->index().frame.crs : occupancy.frame().crs;
    if (!area_file.empty()) {
      adaptive.polygon = read_polygons(crs);
      if (!adaptive.polygon->contains({start[0], start[1]}))
        throw UsageError("--start " + human_number(start[0]) + "," + human_number(start[1]) +
                         " lies outside the --area-file polygons");
    }
    adaptive.area = {{area[0], area[1]}, {area[2], area[3]}};
    if (app.count("--altitude")) adaptive.altitude = altitude;
    if (app.count("--turn-radius")) adaptive.turn_radius = options.turn_radius;
    adaptive.step = options.step;
    const planning::VehiclePose pose{start[0], start[1], heading};
    const planning::Method kind = method == "fb" ? planning::Method::fb : planning::Method::proposed;
    adaptive.validate();
    if (method == "informed") {
      informed.base = adaptive;
      const bool prior_set = !prior_map.empty() && map::MapSet::names_map_set(prior_map);
      if (!maps_cache.empty() && !set && !prior_set)
        throw UsageError("--maps-cache keeps the 2D maps of a map set: MAP or --prior-map must be one");
      std::optional<planning::SetMapsCache> cache;
      if (!maps_cache.empty()) cache.emplace(maps_cache);
      planning::SetMapsCache* cached = cache ? &*cache : nullptr;
      std::vector<double> prior;
      if (!prior_map.empty())
        prior = prior_set ? planning::prior_rugosity(map::MapSet::open(prior_map), informed, cached)
                          : planning::prior_rugosity(map::OccupancyMap::read(prior_map), informed);
      planning::InformedStep step;
      std::size_t tiles_read = 0;
      try {
        step = set ? planning::plan_informed(*set, pose, informed, prior.empty() ? nullptr : &prior, &tiles_read,
                                             cached)
                   : planning::plan_informed(occupancy, pose, informed, prior.empty() ? nullptr : &prior);
      } catch (const Error& e) {
        if (!e.file().empty()) throw;
        throw Error(input, e.message());
      }
      if (!explain.empty()) {
        io::AtomicOutput out(explain);
        planning::write_informed_explain(out.stream(), step);
        out.commit();
      }
      write_path(whole_plan ? step.whole : step.path, crs);
      tool.note(planning::describe(informed));
      if (set)
        tool.note("informed: the 2D maps from " + std::to_string(tiles_read) + " tile reads of " + input + " in " +
                  human_number(std::round(step.maps_s * 10) / 10) + " s, the plan in " +
                  human_number(std::round(step.plan_s * 10) / 10) + " s");
      if (cache) {
        const planning::SetMapsCache::Stats& c = cache->stats();
        tool.note("informed: 2D maps cache " + maps_cache + ": " + std::to_string(c.reused) + " of " +
                  std::to_string(c.blocks) + " blocks reused, " + std::to_string(c.stored) + " stored, " +
                  std::to_string(c.unsettled) + " too recent to store, " + std::to_string(c.files_ignored) +
                  " cache files ignored (stale or damaged)" +
                  (c.unwritable ? ", " + std::to_string(c.unwritable) + " not written (the folder refused them)" : ""));
      }
      if (step.done) {
        tool.note("informed: done: " + step.reason);
        return;
      }
      tool.note("informed: " + std::to_string(step.plan.size()) + " lane segments planned, " +
                human_number(std::round(step.plan_length_m * 10) / 10) + " m (" +
                human_number(std::round(step.transit_m * 10) / 10) + " m in transit), " +
                std::to_string(step.two_opt_moves) + " 2-opt moves, " + std::to_string(step.corrected_blocks) +
                " blocks corrected by the camera; wrote " +
                human_number(std::round((whole_plan ? step.plan_length_m : step.path.back().s) * 10) / 10) + " m");
      return;
    }
    planning::ReplanStep step;
    planning::HorizonReport within;
    try {
      step = set ? planning::replan_within(*set, pose, kind, adaptive, horizon, &within)
                 : planning::replan_within(occupancy, pose, kind, adaptive, horizon, &within);
    } catch (const Error& e) {
      if (!e.file().empty()) throw;
      throw Error(input, e.message());
    }
    if (!explain.empty()) {
      io::AtomicOutput out(explain);
      planning::write_explain(out.stream(), step, pose);
      out.commit();
    }
    write_path(step.path, crs);
    tool.note(step.variant);
    if (horizon > 0.0 || set) {
      const Area& w = within.window;
      tool.note(method + ": planned within " + human_number(w.min.x()) + "," + human_number(w.min.y()) + "," +
                human_number(w.max.x()) + "," + human_number(w.max.y()) +
                (horizon > 0.0 ? " (horizon " + human_number(within.horizon_m) + " m" +
                                     (within.tries > 1 ? ", doubled " + std::to_string(within.tries - 1) + " times" : "") + ")"
                               : "") +
                (set ? "; read " + std::to_string(within.tiles_read) + " tiles of " + input : ""));
    }
    if (step.done) {
      tool.note(method + ": done: " + step.reason);
      return;
    }
    if (step.seeded) {
      tool.note(method + ": nothing camera-observed in the area yet: the start is the first frontier; " +
                human_number(step.path.back().s) + " m straight ahead, " + std::to_string(step.path.size()) +
                " waypoints");
      return;
    }
    if (step.straight_on) {
      tool.note(method + ": all " + std::to_string(step.approaches_tried - 1) +
                " approaches to the first-ranked goals loop or turn sharper; " + human_number(step.path.back().s) +
                " m straight ahead, " +
                std::to_string(step.path.size()) + " waypoints");
      return;
    }
    const planning::FrontierCluster& c = step.clusters[*step.chosen];
    const planning::StepTimings& t = step.timings;
    if (step.approaches_tried > 1)
      tool.note(method + ": " +
                (step.loop_kept ? "all " + std::to_string(step.approaches_tried) +
                                      " approaches tried loop or turn sharper than the first: the first is flown"
                                : std::to_string(step.approaches_tried - 1) +
                                      " approaches looped or turned sharper, the next did not"));
    tool.note(method + ": " + std::to_string(step.clusters.size()) + " frontier clusters; chose cluster " +
              std::to_string(c.id) + " (rank " + std::to_string(c.rank) + ", rugosity " + human_number(c.rugosity) +
              ", " + human_number(c.path_length_m) + " m away); step length " +
              human_number(std::round(step.path.back().s * 1e3) / 1e3) + " m to the next replanning (" +
              std::to_string(step.path.size()) + " waypoints, " + std::to_string(step.sharp_turns) +
              " sharp turns kept); gain at " +
              std::to_string(step.grid_path.gain_evaluations) + " cells from " + std::to_string(step.views_cast) +
              " views; " + human_number(std::round(t.total_s() * 1e3) / 1e3) +
              " s (2D maps " + human_number(std::round(t.maps_s * 1e3) / 1e3) + ", frontiers " +
              human_number(std::round(t.frontiers_s * 1e3) / 1e3) + ", gain " +
              human_number(std::round(t.gain_s * 1e3) / 1e3) + ", A* " +
              human_number(std::round(t.astar_s * 1e3) / 1e3) + ")");
  });
}
