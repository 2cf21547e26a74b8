// oct-insert: ray-cast point clouds into an occupancy map.
#include <auvsurvey/cli/tool.hpp>
#include <auvsurvey/io/file.hpp>
#include <auvsurvey/map/insert.hpp>
#include <auvsurvey/map/map_set.hpp>
#include <auvsurvey/map/resolution.hpp>

#include <optional>

using namespace auvsurvey;

int main(int argc, char** argv) {
  cli::Tool tool("oct-insert", "Insert point clouds (.pcd) into an OctoMap occupancy map (.bt/.ot).");
  CLI::App& app = tool.app();

  std::vector<std::string> clouds;
  std::string output, input_map, format = "ot", crs;
  std::vector<double> origin, frame_origin;
  map::InsertOptions options;
  map::NewMapOptions new_map;
  app.add_option("clouds", clouds, "Point clouds to insert, in order ('-': stdin)")->required();
  app.add_option("-o,--output", output, "Map to write: .bt or .ot, '-' for stdout, or a map set: a folder ending in '/'")
      ->required();
  app.add_option("-m,--map", input_map,
                 "Existing map to update (.bt or .ot by content, '-': stdin), or map set; may equal --output");
  cli::MapSetArgs map_set;
  cli::add_map_set_options(app, map_set);
  cli::TileRowArg tile_row;
  cli::add_tile_row_option(app, tile_row, cli::TileRowJob::write);
  app.add_option("--format", format, "Map format written to stdout")->check(CLI::IsMember({"bt", "ot"}))->capture_default_str();
  cli::add_vector_option(app, "--origin", origin, 3, "Sensor origin X,Y,Z for every cloud, instead of each cloud's VIEWPOINT");
  app.add_option("-r,--resolution", new_map.resolution, "Voxel edge in metres of a new map")
      ->check(cli::in_range(map::kMinResolution, map::kMaxResolution))->capture_default_str();
  cli::add_vector_option(app, "--frame-origin", frame_origin, 3,
                         "Local frame origin X,Y,Z of a new map, world metres (default: chosen from the first cloud)");
  app.add_option("--crs", crs, "Coordinate reference system recorded in a new map (e.g. EPSG:32758)");
  cli::add_sensor_model_options(app, options.model);
  std::string sensor_model = "constant";
  app.add_option("--sensor-model", sensor_model,
                 "Evidence of each return: constant (--p-hit, --p-miss for all, stock OctoMap) or stereo (weighted "
                 "by the stereo depth error z^2 sigma_d / (f b))")
      ->check(CLI::IsMember({"constant", "stereo"}))->capture_default_str()->group("Sensor model");
  double focal = 0.0, baseline = 0.0, sigma = 0.0;
  app.add_option("--focal-px", focal,
                 "Stereo model: rectified focal length, pixels (default: the cloud's auvsurvey-stereo line, else 886.8)")
      ->group("Sensor model");
  app.add_option("--baseline-m", baseline, "Stereo model: baseline, metres (default: the cloud's, else 0.12)")
      ->group("Sensor model");
  app.add_option("--disparity-sigma-px", sigma,
                 "Stereo model: disparity error (standard deviation), pixels (default: the cloud's, else 0.2)")
      ->group("Sensor model");
  app.add_option("--supersede", options.supersede_m,
                 "Camera clouds replace what the map knew within this distance of their first hits in a column, "
                 "metres (0: off, stock OctoMap's update)")
      ->check(cli::in_range(0.0, 10.0))->capture_default_str()->group("Sensor model");
  bool not_camera = false;
  app.add_flag("--not-camera", not_camera,
               "The clouds come from another sensor (sonar, lidar): they update occupancy but mark no column as "
               "seen by the camera");

  return tool.run(argc, argv, [&] {
    int from_stdin = (input_map == "-");
    for (const auto& c : clouds) from_stdin += (c == "-");
    if (from_stdin > 1) throw UsageError("only one input can be read from stdin");
    for (const auto& c : clouds) io::refuse_output_over_input(output, c);
    if (!input_map.empty() && (app.count("--resolution") || !frame_origin.empty() || !crs.empty()))
      throw UsageError("--resolution, --frame-origin and --crs describe a new map; they cannot change --map");
    if (!origin.empty()) options.sensor_origin = Eigen::Vector3d(origin[0], origin[1], origin[2]);
    if (!frame_origin.empty()) new_map.frame_origin = Eigen::Vector3d(frame_origin[0], frame_origin[1], frame_origin[2]);
    new_map.crs = crs;
    options.evidence = map::parse_evidence_model(sensor_model);
    if (options.evidence != map::EvidenceModel::stereo &&
        (app.count("--focal-px") || app.count("--baseline-m") || app.count("--disparity-sigma-px")))
      throw UsageError("--focal-px, --baseline-m and --disparity-sigma-px need --sensor-model stereo");
    if (app.count("--focal-px")) options.focal_px = focal;
    if (app.count("--baseline-m")) options.baseline_m = baseline;
    if (app.count("--disparity-sigma-px")) options.disparity_sigma_px = sigma;
    options.model.camera_evidence = !not_camera;
    // insert_cloud_files checks them too, but only after --map is read.
    options.validate();
    if (not_camera && options.supersede_m > 0.0) throw UsageError("--supersede applies to camera clouds, not with --not-camera");

    const bool tiled = map::MapSet::names_map_set(output) || map::MapSet::names_map_set(input_map);
    if (app.count("--tile-row") && !tiled) throw UsageError("--tile-row needs a map set (-o DIR/)");
    if (tiled) {
      const std::optional<int> row = tile_row.value();
      if (!input_map.empty() && !(map::MapSet::names_map_set(output) && map::MapSet::names_map_set(input_map) &&
                                  io::same_file(input_map, output)))
        throw UsageError("a map set is updated in place: give it as both --map and --output");
      if (!input_map.empty() && map_set.given())
        throw UsageError("--tile-edge and --margin describe a new map set; they cannot change --map");
      std::optional<map::MapSet> set;
      if (!input_map.empty()) set = map::MapSet::open(input_map);
      map::InsertReport report;
      const double edge = map_set.edge(new_map.resolution);
      const map::TiledInsertReport written = map::insert_cloud_files_tiled(
          set, output, clouds, options, new_map, edge, map_set.margin_for(edge), report, tool.progress(), row);
      tool.note("inserted " + std::to_string(report.points) + " points from " + std::to_string(report.clouds) +
                " clouds" + (report.dropped_nan ? " (" + std::to_string(report.dropped_nan) + " NaN points skipped)" : "") +
                "; wrote " + std::to_string(written.tiles_written) + " tiles" +
                (row ? " of row " + std::to_string(*row) : std::string()));
      return;
    }
    if (map_set.given())
      throw UsageError("--tile-edge and --margin describe a map set; " + output + " is one map (a map set's name ends in '/')");
    std::optional<map::OccupancyMap> occupancy;
    if (!input_map.empty()) occupancy = map::OccupancyMap::read(input_map);
    const map::InsertReport report = map::insert_cloud_files(occupancy, clouds, options, new_map, tool.progress());
    occupancy->write(output, map::map_format_for(output, format == "bt" ? map::MapFormat::bt : map::MapFormat::ot));
    tool.note("inserted " + std::to_string(report.points) + " points from " + std::to_string(report.clouds) +
              " clouds" + (report.dropped_nan ? " (" + std::to_string(report.dropped_nan) + " NaN points skipped)" : "") +
              "; the map has " + std::to_string(occupancy->leaf_count()) + " leaves");
  });
}
