// oct-infogain: the paper's information gain of downward camera views, as a
// 2D map over a grid or for each pose of a table.
#include <auvsurvey/cli/tool.hpp>
#include <auvsurvey/core/format.hpp>
#include <auvsurvey/io/file.hpp>
#include <auvsurvey/io/polygon.hpp>
#include <auvsurvey/io/raster.hpp>
#include <auvsurvey/metrics/gain_cache.hpp>
#include <auvsurvey/metrics/infogain.hpp>
#include <auvsurvey/metrics/rugosity.hpp>
#include <auvsurvey/metrics/tiled.hpp>

#include <cmath>
#include <cstdio>
#include <optional>

using namespace auvsurvey;

namespace {
// A height on stdout as --hold-z reads it back, to the last bit.
void print_exact(double z) {
  std::printf("%.17g\n", z);
  if (std::fflush(stdout) != 0 || std::ferror(stdout)) throw Error("-", "cannot write the height to the standard output");
}
}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool("oct-infogain", "Information gain (nats) of downward camera views over an occupancy map.");
  CLI::App& app = tool.app();

  std::string input, poses, layer = "gain_nats", method = "exact", cache, area_file, raster_driver;
  std::vector<double> area, range;
  double step = 1.0, yaw_deg = 0.0;
  cli::CameraArgs camera;
  metrics::InfoGainOptions options;
  app.add_option("map", input, "Map to read (.bt or .ot by content, '-': stdin), or a map set (a folder)")->required();
  std::vector<std::string> outputs;
  CLI::Option* output_option = app.add_option("-o,--output", outputs,
                 "Output: a grid (.csv, .tif or .png by extension) or, with --poses, a CSV table; '-' for CSV on stdout; "
                 "for a map set a CSV or a folder ending in '/' of GeoTIFF tiles and their mosaic (one of each: "
                 "repeat -o); required unless --print-hold-z")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  app.add_option("--of,--output-format", raster_driver,
                 "GDAL raster driver of the raster outputs (any name but .csv and .png; default GTiff for .tif): "
                 "any that can write, e.g. COG, netCDF, HFA");
  app.add_option("--poses", poses, "Pose or path table (CSV, '-': stdin): the gain of each row instead of a grid");
  cli::add_vector_option(app, "--area", area, 4, "Grid area XMIN,YMIN,XMAX,YMAX in world metres (default: the map's bounds)");
  app.add_option("--area-file", area_file,
                 "Survey area as polygons (GeoJSON, shapefile or any OGR vector file, first layer), put into the map's "
                 "CRS: the grid covers their bounding box and views outside them have no value");
  app.add_option("-s,--grid-step", step, "Grid cell edge (distance between views), metres")
      ->check(cli::positive())->capture_default_str();
  app.add_option("-a,--altitude", options.altitude, "Camera altitude above the local top surface, metres")
      ->capture_default_str();
  app.add_option("--surface-radius", options.surface_radius,
                 "The local top surface is the highest within this many metres (a square)")
      ->capture_default_str();
  app.add_option("--yaw", yaw_deg, "Heading of the grid's views, degrees counter-clockwise from +x (0: east, as the planners' gain views look)")->capture_default_str();
  cli::add_camera_options(app, camera, false);
  app.add_option("--stride", options.stride, "Cast a ray every STRIDE pixels in each direction (2: half resolution)")
      ->capture_default_str();
  app.add_option("--max-range", options.max_range, "Rays longer than this meet nothing, metres")->capture_default_str();
  tool.add_threads_option();
  cli::add_vector_option(app, "--range", range, 2, "PNG colour scale MIN,MAX (default: the layer's range)");
  app.add_option("--method", method,
                 "exact: cast every ray; footprint: the fast approximation (a footprint sum of per-column entropy)")
      ->check(CLI::IsMember({"exact", "footprint"}))
      ->capture_default_str();
  app.add_option("--cache", cache,
                 "Gain cache file beside the map: read when made for the same views, recomputed where the map changed, "
                 "written back");
  app.add_option("--layer", layer, "Layer drawn in a PNG: gain_nats, gain_fraction, camera_z_m")->capture_default_str();
  cli::TileRowArg tile_row;
  cli::add_tile_row_option(app, tile_row, cli::TileRowJob::compute);
  double hold_z = 0.0;
  CLI::Option* hold_option =
      app.add_option("--hold-z", hold_z,
                     "Grid: cells with no local top surface hold their camera --altitude above this z instead of "
                     "above the grid's highest local top surface (what --print-hold-z prints), metres");
  bool print_hold_z = false;
  app.add_flag("--print-hold-z", print_hold_z,
               "Print the z that holds the cameras of the grid's cells with no local top surface (--hold-z's "
               "default: the highest local top surface of the whole grid, round-trip exact) and write nothing")
      ->excludes(output_option)
      ->excludes(hold_option)
      ->excludes(tile_row.option);

  return tool.run(argc, argv, [&] {
    if (outputs.empty() && !print_hold_z) throw UsageError("--output is required (unless --print-hold-z)");
    if (hold_option->count()) options.hold_z = hold_z;
    if (app.count("--tile-row") && !map::MapSet::names_map_set(input))
      throw UsageError("--tile-row needs a map set");
    if (outputs.size() > 1 && !map::MapSet::names_map_set(input))
      throw UsageError("-o is given " + std::to_string(outputs.size()) + " times: one output for one map");
    const std::string output = outputs.empty() ? std::string() : outputs.front();
    // No output over the map, its frame, the poses or the cache, and not the
    // grid on the cache (read and written back, so both an input and an output).
    std::vector<io::NamedPath> written;
    for (const auto& o : outputs) written.push_back({"-o", o});
    written.push_back({"--cache", cache});
    io::check_run_paths({{"map", input}, {"map", input == "-" ? "" : map::frame_sidecar_path(input)},
                         {"--poses", poses}, {"--cache", cache}, {"--area-file", area_file}},
                        written);
    if (input == "-" && poses == "-") throw UsageError("only one input can be read from stdin");
    if (app.count("--layer") && metrics::grid_format_for(output, raster_driver) != metrics::GridFormat::png)
      throw UsageError("--layer draws a PNG; it does nothing for " + output);
    camera.baseline = options.camera.baseline;  // the gain casts rays from the left camera only
    options.camera = camera.model();
    options.yaw = yaw_deg * M_PI / 180.0;
    options.method = metrics::gain_method_from_name(method);
    options.threads = tool.threads();
    options.validate();
    if (!poses.empty() && options.method != metrics::GainMethod::exact)
      throw UsageError("--method footprint makes gain maps; the gain of --poses is always exact");
    if (!area.empty() && !area_file.empty()) throw UsageError("--area and --area-file both give the grid's area");
    if (!poses.empty() && (!area.empty() || !area_file.empty() || app.count("--grid-step") || app.count("--layer") || !range.empty() ||
                           app.count("--yaw") || !cache.empty() || options.hold_z || print_hold_z))
      throw UsageError(
          "--area, --area-file, --grid-step, --yaw, --layer, --range, --cache, --hold-z and --print-hold-z make a grid; "
          "they cannot be used with --poses");
    if ((options.hold_z || print_hold_z) && options.method != metrics::GainMethod::exact)
      throw UsageError("--hold-z and --print-hold-z are for the exact method: the footprint's top surface is its own");
    if (print_hold_z && (app.count("--layer") || !range.empty() || !cache.empty() || !raster_driver.empty()))
      throw UsageError("--layer, --range, --cache and --output-format are for an output; --print-hold-z writes none");
    if (!range.empty() && !(range[1] > range[0])) throw UsageError("--range needs MIN < MAX");
    if (!raster_driver.empty()) io::check_raster_driver(raster_driver);
    if (!raster_driver.empty() && !poses.empty()) throw UsageError("--output-format is for a grid; --poses writes a CSV table");
    if (poses.empty()) {
      if (!map::MapSet::names_map_set(input) && !print_hold_z) metrics::grid_format_for(output, raster_driver);
    } else if (output != "-" && io::extension(output) != "csv") throw UsageError("with --poses the output is a .csv table");

    if (map::MapSet::names_map_set(input)) {
      // A map set, tile by tile: the one map's cells and values.
      if (!poses.empty() || !cache.empty() || !area_file.empty() || !range.empty() || !raster_driver.empty())
        throw UsageError("--poses, --cache, --area-file, --range and --output-format need one map, not a map set");
      const map::MapSet set = map::MapSet::open(input);
      const std::optional<Area> requested =
          area.empty() ? std::nullopt : std::optional<Area>(Area{{area[0], area[1]}, {area[2], area[3]}});
      if (print_hold_z) {
        print_exact(metrics::hold_surface_z(set, requested, step, options));
        return;
      }
      const metrics::TiledGridReport report =
          metrics::write_infogain_tiles(set, requested, step, options, outputs, tool.progress(),
                                        tile_row.value());
      tool.note("wrote " + std::to_string(report.lattice.nx) + " x " + std::to_string(report.lattice.ny) +
                " views from " + std::to_string(report.tiles) + " tiles (margin " + human_number(report.margin_m) +
                " m), " + std::to_string(metrics::view_rays(options.camera, options.stride).size()) + " rays each");
      return;
    }
    const map::OccupancyMap occupancy = map::OccupancyMap::read(input);
    if (occupancy.empty()) throw Error(input, "the map is empty: it knows no voxel");
    auto in_map = [&](const std::function<void()>& body) {
      try {
        body();
      } catch (const Error& e) {
        if (!e.file().empty()) throw;
        throw Error(input, e.message());
      }
    };
    if (!poses.empty()) {
      const io::CsvTable table = io::CsvTable::read(poses);
      table.check_finite({"x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad", "qw", "qx", "qy", "qz", "s_m"});
      std::vector<metrics::ViewPoint> views;
      std::vector<metrics::ViewGain> gains;
      views = metrics::views_from_table(occupancy, table, options, app.count("--altitude") > 0);
      in_map([&] { gains = metrics::view_gains(occupancy, views, options, tool.progress()); });
      io::AtomicOutput out(output);
      metrics::write_view_gains_csv(out.stream(), table, views, gains);
      out.commit();
      tool.note("gain of " + std::to_string(views.size()) + " views");
      return;
    }
    std::optional<io::PolygonArea> polygons;
    if (!area_file.empty()) polygons = io::read_polygon_area(area_file, occupancy.frame().crs);
    metrics::Grid grid;
    in_map([&] {
      const Area a =
          polygons ? metrics::polygon_grid_area(*polygons, occupancy)
                   : metrics::grid_area(occupancy, area.empty() ? std::nullopt
                                                                : std::optional<Area>(Area{
                                                                      {area[0], area[1]}, {area[2], area[3]}}));
      if (print_hold_z) {
        print_exact(metrics::hold_surface_z(occupancy, a, step, options));
        return;
      }
      grid = cache.empty() ? metrics::infogain_grid(occupancy, a, step, options, tool.progress())
                           : metrics::cached_infogain_grid(occupancy, a, step, options, cache, tool.progress());
    });
    if (print_hold_z) return;
    if (polygons) {
      const std::size_t inside = metrics::mask_outside(grid, *polygons);
      tool.note(std::to_string(polygons->polygons.size()) + " polygon" + (polygons->polygons.size() == 1 ? "" : "s") +
                " of " + human_number(polygons->area()) + " m2 from " + io::display_name(area_file) + ": " +
                std::to_string(inside) + " views inside");
    }
    metrics::PngOptions png;
    png.layer = layer;
    png.map_name = io::display_name(input);
    png.settings = "views every " + human_number(step) + " m at " + human_number(options.altitude) +
                   " m altitude, stride " + std::to_string(options.stride);
    if (!range.empty()) png.min = range[0], png.max = range[1];
    if (metrics::grid_format_for(output, raster_driver) == metrics::GridFormat::png) grid.layer(layer);
    metrics::write_grid(output, grid, png, raster_driver);
    tool.note("wrote " + std::to_string(grid.lattice.nx) + " x " + std::to_string(grid.lattice.ny) + " views, " +
              std::to_string(metrics::view_rays(options.camera, options.stride).size()) + " rays each");
  });
}
