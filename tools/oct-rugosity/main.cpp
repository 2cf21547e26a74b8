// oct-rugosity: the 2D occupancy grid, column states, top-surface height and
// the paper's fast rugosity of a map, as CSV, GeoTIFF or PNG.
#include <auvsurvey/core/format.hpp>
#include <auvsurvey/cli/tool.hpp>
#include <auvsurvey/io/csv.hpp>
#include <auvsurvey/io/file.hpp>
#include <auvsurvey/io/polygon.hpp>
#include <auvsurvey/io/raster.hpp>
#include <auvsurvey/metrics/rugosity.hpp>
#include <auvsurvey/metrics/tiled.hpp>
#include <auvsurvey/io/path.hpp>

#include <optional>

using namespace auvsurvey;

int main(int argc, char** argv) {
  cli::Tool tool("oct-rugosity",
                 "2D occupancy, observed state, top-surface height and fast rugosity of an occupancy map.");
  CLI::App& app = tool.app();

  std::string input, layer = "rugosity", top;
  std::vector<std::string> outputs;
  std::string marks_file, area_file, raster_driver;
  std::vector<std::string> path_files;
  std::vector<double> area, range;
  double resolution = 0.0, window = 0.0;
  int window_cells = 0;
  metrics::RugosityOptions options;
  app.add_option("map", input, "Map to read (.bt or .ot by content, '-': stdin), or a map set (a folder)")->required();
  app.add_option("-o,--output", outputs,
                 "Grid to write: .csv, .tif or .png by extension, '-' for CSV on stdout, or for a map set a folder "
                 "ending in '/' of GeoTIFF tiles and their mosaic (repeatable: one map read, one grid computed, every "
                 "file written)")
      ->required()
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  app.add_option("--of,--output-format", raster_driver,
                 "GDAL raster driver of the raster outputs (any name but .csv and .png; default GTiff for .tif): "
                 "any that can write, e.g. COG, netCDF, HFA");
  app.add_option("-r,--resolution", resolution, "Grid cell edge in metres (default: the map's resolution)")
      ->check(cli::positive());
  cli::add_vector_option(app, "--area", area, 4, "Grid area XMIN,YMIN,XMAX,YMAX in world metres (default: the XY box of the map's occupied voxels)");
  app.add_option("--area-file", area_file,
                 "Survey area as polygons (GeoJSON, shapefile or any OGR vector file, first layer), put into the map's "
                 "CRS: the grid covers their bounding box and cells outside them have no value");
  auto* window_opt = cli::add_rugosity_window_option(app, window);
  cli::add_deprecated_alias(app, window_opt, "--window");
  app.add_option("--window-cells", window_cells, "Rugosity support window edge in map columns, instead of -w")
      ->check(cli::positive_at_most(1e6))->excludes(window_opt);
  cli::add_top_option(app, top);
  app.add_option("--observed-p", options.observed.observed_p,
                 "Probability a voxel of the column must reach for the column to be observed")
      ->check(cli::in_open_range(0.5, 1.0))->capture_default_str();
  app.add_option("--free-p", options.observed.free_p, "Probability below which a voxel above the surface is known free")
      ->check(cli::positive_at_most(0.5))->capture_default_str();
  app.add_option("--clearance", options.observed.clearance_m,
                 "Metres of known free water above the surface an observed column needs")
      ->check(cli::in_range(0.0, 100.0))->capture_default_str();
  app.add_option("--path", path_files, "Path table to draw over a PNG (repeatable; plan-path's output)");
  app.add_option("--marks", marks_file,
                 "Table of points to mark over a PNG (x_m, y_m, kind): one marker a kind, as plan-path --explain writes");
  cli::add_vector_option(app, "--range", range, 2, "PNG colour scale MIN,MAX (default: the layer's range)");
  app.add_option("--layer", layer, "Layer drawn in a PNG: occupancy, state, top_z_m, rugosity, rugosity_n, rugosity_plane, observed_fraction, unknown_fraction")
      ->capture_default_str();

  cli::TileRowArg tile_row;
  cli::add_tile_row_option(app, tile_row, cli::TileRowJob::compute);
  return tool.run(argc, argv, [&] {
    if (app.count("--tile-row") && !map::MapSet::names_map_set(input))
      throw UsageError("--tile-row needs a map set");
    if (!raster_driver.empty()) io::check_raster_driver(raster_driver);
    if (map::MapSet::names_map_set(input)) {
      if (!raster_driver.empty()) throw UsageError("--output-format: a map set's rasters are GeoTIFF tiles and a VRT");
      // A map set (auvsurvey-formats(5)): tile by tile, the one map's cells.
      if (!area_file.empty() || !path_files.empty() || !marks_file.empty() || app.count("--layer") || !range.empty())
        throw UsageError("--area-file, --path, --marks, --layer and --range need one map, not a map set");
      const map::MapSet set = map::MapSet::open(input);
      const double res = set.index().resolution;
      if (app.count("--resolution")) options.cell = resolution;
      if (!area.empty()) options.area = Area{{area[0], area[1]}, {area[2], area[3]}};
      options.top = metrics::parse_top_surface(top);
      options.window_m = window_cells > 0 ? window_cells * res : window;
      if (!window_opt->count() && window_cells == 0 && options.window_m < metrics::min_window_m(res))
        options.window_m = metrics::min_window_m(res);
      const metrics::TiledGridReport r = metrics::write_rugosity_tiles(
          set, options, outputs, tool.progress(), tile_row.value());
      tool.note("wrote " + std::to_string(r.lattice.nx) + " x " + std::to_string(r.lattice.ny) + " cells of " +
                human_number(r.lattice.cell) + " m in " + std::to_string(r.tiles) + " tiles (margin " +
                human_number(r.margin_m) + " m)");
      return;
    }
    bool any_png = false;
    for (std::size_t i = 0; i < outputs.size(); ++i) {
      const std::string& output = outputs[i];
      io::refuse_output_over_input(output, input);
      for (const auto& file : path_files) io::refuse_output_over_input(output, file);
      for (std::size_t j = 0; j < i; ++j)
        if (outputs[j] == output) throw UsageError("-o " + output + " is given twice");
      // A bad output name fails before any work.
      any_png |= metrics::grid_format_for(output, raster_driver) == metrics::GridFormat::png;
    }
    if (!any_png && (app.count("--layer") || !path_files.empty()))
      throw UsageError("--layer and --path draw a PNG; they do nothing for " + outputs.front());
    if (!range.empty() && !(range[1] > range[0])) throw UsageError("--range needs MIN < MAX");
    if (!area_file.empty() && !area.empty()) throw UsageError("--area and --area-file both give the grid's area");
    if (!area_file.empty())
      for (const auto& output : outputs) io::refuse_output_over_input(output, area_file);
    const map::OccupancyMap occupancy = map::OccupancyMap::read(input);
    std::optional<io::PolygonArea> polygons;
    if (!area_file.empty()) {
      polygons = io::read_polygon_area(area_file, occupancy.frame().crs);
      try {
        options.area = metrics::polygon_grid_area(*polygons, occupancy);
      } catch (const Error& e) {
        if (!e.file().empty()) throw;
        throw Error(area_file, e.message());
      }
    }
    if (!occupancy.camera_coverage().has_record())
      tool.note(display_name(input) + ": no camera-coverage record (a stock OctoMap tool rewrote the map?): no column "
                "counts as observed");
    if (app.count("--resolution")) options.cell = resolution;
    if (!area.empty()) options.area = Area{{area[0], area[1]}, {area[2], area[3]}};
    options.top = metrics::parse_top_surface(top);
    options.window_m = window_cells > 0 ? window_cells * occupancy.resolution() : window;
    // The default window widens on a coarse map; a window the user asked for is refused instead.
    if (!window_opt->count() && window_cells == 0 && options.window_m < metrics::min_window_m(occupancy.resolution())) {
      options.window_m = metrics::min_window_m(occupancy.resolution());
      tool.note("the default " + human_number(defaults::kRugosityWindowM) + " m window is under " +
                std::to_string(static_cast<int>(metrics::kMinWindowColumns)) +
                " map columns: widened to " + human_number(options.window_m) + " m");
    }
    metrics::Grid grid;
    try {
      grid = metrics::rugosity_grid(occupancy, options, tool.progress());
    } catch (const Error& e) {
      if (!e.file().empty()) throw;
      throw Error(input, e.message());
    }
    if (polygons) {
      const std::size_t inside = metrics::mask_outside(grid, *polygons);
      tool.note(std::to_string(polygons->polygons.size()) + " polygon" + (polygons->polygons.size() == 1 ? "" : "s") +
                " of " + human_number(polygons->area()) + " m2 from " + io::display_name(area_file) + ": " +
                std::to_string(inside) + " cells inside");
    }
    metrics::PngOptions png;
    png.layer = layer;
    png.map_name = io::display_name(input);
    if (layer.rfind("rugosity", 0) == 0)
      png.settings = "window " + human_number(options.window_m) + " m, top " + top;
    if (!range.empty()) png.min = range[0], png.max = range[1];
    for (const auto& file : path_files) {
      std::vector<Eigen::Vector2d> line;
      for (const auto& w : io::read_path_file(file)) line.push_back(w.position.head<2>());
      png.paths.push_back(std::move(line));
      png.path_names.push_back(io::display_name(file));
    }
    if (!marks_file.empty()) png.marks = metrics::read_marks_file(marks_file);
    if (any_png) grid.layer(layer);  // names a layer
    for (const auto& output : outputs) metrics::write_grid(output, grid, png, raster_driver);
    tool.note("wrote " + std::to_string(grid.lattice.nx) + " x " + std::to_string(grid.lattice.ny) + " cells of " +
              human_number(grid.lattice.cell) + " m");
  });
}
