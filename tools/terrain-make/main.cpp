// terrain-make: synthetic seafloor, a real DEM or mesh, or real DEM tiles on synthetic sand, as a terrain
// (mesh + DEM + texture).
#include <auvsurvey/core/format.hpp>
#include <auvsurvey/cli/tool.hpp>
#include <auvsurvey/io/csv.hpp>
#include <auvsurvey/io/file.hpp>
#include <auvsurvey/io/raster.hpp>
#include <auvsurvey/terrain/banded.hpp>
#include <auvsurvey/terrain/grid.hpp>
#include <auvsurvey/terrain/import.hpp>
#include <auvsurvey/terrain/mosaic.hpp>
#include <auvsurvey/terrain/synthetic.hpp>
#include <auvsurvey/terrain/write.hpp>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>

using namespace auvsurvey;

namespace {

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// AUVSURVEY_TERRAIN_BAND_ROWS: the rows a synthetic site is made and written
// in (0: held whole, as an import or a mosaic is); unset: terrain-make's own.
std::optional<std::size_t> band_rows_from_environment() {
  const char* text = std::getenv("AUVSURVEY_TERRAIN_BAND_ROWS");
  if (!text || !*text) return terrain::BandedOptions{}.band_rows;
  char* end = nullptr;
  errno = 0;
  const unsigned long long n = std::strtoull(text, &end, 10);
  if (*end || errno || text[0] == '-' || n > (1ull << 31))
    throw UsageError(std::string("AUVSURVEY_TERRAIN_BAND_ROWS must be a number of rows (0: the whole site), not '") +
                     text + "'");
  if (n == 0) return std::nullopt;
  return static_cast<std::size_t>(n);
}

}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool("terrain-make",
                 "Make a synthetic seafloor, import a DEM (any GDAL raster) or a mesh (PLY/OBJ/OFF), or set real "
                 "DEM tiles on synthetic sand (--mosaic), as a terrain: STEM.ply mesh, STEM.tif DEM and STEM.png "
                 "texture.");
  CLI::App& app = tool.app();

  std::string input, output, kind = "uneven", rugosity_out, reef_mask_out, placements_out, raster_driver;
  std::vector<double> size, origin, crop, piece;
  std::vector<std::string> places;
  terrain::MosaicOptions mosaic;
  terrain::SyntheticOptions synthetic;
  terrain::ImportOptions import;
  double resolution = 0.0, mesh_resolution = 0.0, texture_resolution = 0.0, window = 1.0;
  std::uint64_t seed = 1;
  app.add_option("input", input, "DEM (any GDAL raster) or mesh (.ply/.obj/.off) to import; none: synthetic");
  app.add_option("-o,--output", output, "Output stem: writes STEM.ply, STEM.tif and STEM.png")->required();
  app.add_option("-k,--kind", kind, "Synthetic seafloor: uneven (reef patches on sand), even (evenly rough) or flat")
      ->check(CLI::IsMember({"uneven", "even", "flat"}))
      ->capture_default_str();
  cli::add_vector_option(app, "--size", size, 2, "Synthetic extent WIDTH,LENGTH in metres along x and y (default 50,75)");
  cli::add_vector_option(app, "--origin", origin, 2, "South-west corner X,Y of a synthetic terrain (default 0,0)");
  app.add_option("-r,--resolution", resolution,
                 "DEM cell in metres (synthetic default 0.02; mesh import default: its median edge)");
  app.add_option("--mesh-resolution", mesh_resolution,
                 "Mesh vertex spacing in metres (synthetic default 0.05; DEM import default: the DEM's cells)");
  app.add_option("--texture-resolution", texture_resolution,
                 "Texture pixel in metres (synthetic default 0.01; import default: the DEM cell, at most 0.01)");
  app.add_option("--roughness", synthetic.roughness, "Scale of the synthetic reef relief (0: sand only)")
      ->capture_default_str();
  app.add_option("--seed", seed, "Random seed of the synthetic surface and of every texture")->capture_default_str();
  cli::add_vector_option(app, "--crop", crop, 4, "Import only XMIN,YMIN,XMAX,YMAX of the input, in its coordinates");
  app.add_flag("--recentre", import.recentre,
               "Move an import so its extent is centred on x = y = 0 and its median height is z = 0");
  app.add_flag("--depth-positive-down", import.depth_positive_down, "The input holds depths (positive down): negate them");
  app.add_option("--to-crs", import.target_crs,
                 "Reproject an imported DEM to this CRS with GDAL (e.g. EPSG:32758; default for a DEM in degrees: "
                 "the UTM zone of its centre)");
  app.add_flag("--no-reproject", import.refuse_geographic,
               "Refuse a DEM in a geographic CRS (degrees) instead of reprojecting it to its UTM zone");
  // The truth's surface-area rugosity (as mesh-eval --windows scores it), not
  // the fast rugosity of a map that -w/--rugosity-window sets in the other tools.
  cli::add_deprecated_alias(app,
                            app.add_option("--truth-window", window,
                                           "Window edge of the true (surface-area) rugosity summary on stderr and "
                                           "--rugosity, metres")
                                ->check(cli::positive())->capture_default_str(),
                            "--rugosity-window");
  app.add_option("--rugosity", rugosity_out, "Also write the rugosity of each window as a GeoTIFF");
  app.add_option("--of,--output-format", raster_driver,
                 "GDAL raster driver of --rugosity and --reef-mask (default GTiff; the terrain's STEM.tif stays "
                 "GeoTIFF): any that can write, e.g. COG, netCDF, HFA");
  app.add_option("--reef-mask", reef_mask_out,
                 "Also write where the ground is reef (weight 0 sand to 1 reef, on the DEM's grid) as a GeoTIFF; "
                 "not for an imported DEM or mesh, whose model says nothing of it");

  app.add_option("--mosaic", mosaic.tiles,
                 "Real DEM tiles (any GDAL raster, repeatable) to set on synthetic sand: each levelled, feathered, "
                 "turned and mirrored by the seed, placed without overlap");
  app.add_option("--tiles", mosaic.count, "Placements of a mosaic, tile i mod the tiles given (default: one a tile)")
      ->check(cli::in_range(1, 100000));
  cli::add_vector_option(app, "--piece", piece, 2,
                         "Cut each placement as a WIDTH,LENGTH m piece of its tile at a seeded place (at least "
                         "half valid)");
  app.add_option("--feather", mosaic.feather_m, "Metres over which a tile's weight rises from its data's edge to 1")
      ->check(cli::in_range(0, 1000))
      ->capture_default_str();
  app.add_option("--fill-holes", mosaic.fill_holes_m2,
                 "Fill a tile's no-data holes enclosed by data up to this many square metres")
      ->check(cli::in_range(0, 1e12))
      ->capture_default_str();
  app.add_option("--place", places,
                 "Place the next tile's data centre at X,Y[,ANGLE_DEG[,MIRROR]] (repeatable; unset turns drawn by "
                 "the seed)");
  app.add_option("--placements", placements_out, "Also write the mosaic's placements as CSV");

  tool.add_threads_option();

  return tool.run(argc, argv, [&] {
    if (output == "-") throw UsageError("a terrain is three files: give --output a stem, not '-'");
    if (!raster_driver.empty()) io::check_raster_driver(raster_driver);
    const std::string stem = output;
    for (const char* ext : {".ply", ".tif", ".png"})
      if (!input.empty()) io::refuse_output_over_input(stem + ext, input);
    if (!reef_mask_out.empty() && !input.empty())
      throw UsageError("--reef-mask needs a model of the terrain: a synthetic terrain or a mosaic, not an import");
    const bool is_mosaic = !mosaic.tiles.empty();
    if (!is_mosaic && (app.count("--tiles") || !piece.empty() || app.count("--feather") || app.count("--fill-holes") ||
                       !places.empty() || !placements_out.empty()))
      throw UsageError("--tiles, --piece, --feather, --fill-holes, --place and --placements describe a --mosaic");
    if (is_mosaic && !input.empty()) throw UsageError("give an input to import or --mosaic tiles, not both");
    for (const auto& tile : mosaic.tiles)
      for (const char* ext : {".ply", ".tif", ".png"}) io::refuse_output_over_input(stem + ext, tile);
    const auto start = std::chrono::steady_clock::now();
    terrain::MosaicReport mosaic_report;
    terrain::TerrainOutputs outputs;
    outputs.stem = stem;
    outputs.window_m = window;
    outputs.rugosity_required = !rugosity_out.empty();
    outputs.reef_mask_path = reef_mask_out;
    outputs.reef_mask_driver = raster_driver;
    outputs.band_rows = band_rows_from_environment();
    terrain::WrittenTerrain t;
    if (input.empty()) {
      if (!crop.empty() || import.recentre || (import.depth_positive_down && !is_mosaic) ||
          !import.target_crs.empty() || import.refuse_geographic)
        throw UsageError("--crop, --recentre, --depth-positive-down, --to-crs and --no-reproject apply to an imported input"
                         " (--depth-positive-down also to --mosaic tiles)");
      synthetic.kind = terrain::parse_seafloor_kind(kind);
      if (!size.empty()) {
        synthetic.width_m = size[0];
        synthetic.length_m = size[1];
      }
      if (!origin.empty()) {
        synthetic.x_min = origin[0];
        synthetic.y_min = origin[1];
      }
      if (app.count("--resolution")) synthetic.resolution_m = resolution;
      if (app.count("--mesh-resolution")) synthetic.mesh_resolution_m = mesh_resolution;
      if (app.count("--texture-resolution")) synthetic.texture_resolution_m = texture_resolution;
      synthetic.seed = seed;
      if (is_mosaic) {
        if (app.count("--roughness")) throw UsageError("--roughness is for synthetic reef; a mosaic's reef is its tiles");
        mosaic.site = synthetic;
        mosaic.depth_positive_down = import.depth_positive_down;
        if (!piece.empty()) mosaic.piece_m = std::array<double, 2>{piece[0], piece[1]};
        for (const auto& p : places) mosaic.places.push_back(terrain::parse_placement(p));
        t = terrain::write_mosaic(mosaic, outputs, &mosaic_report, tool.progress());
      } else {
        t = terrain::write_synthetic(synthetic, outputs, tool.progress());
      }
    } else {
      if (app.count("--kind") || !size.empty() || !origin.empty() || app.count("--roughness"))
        throw UsageError("--kind, --size, --origin and --roughness describe a synthetic terrain, not an import");
      for (auto [given, v] : {std::pair{app.count("--resolution"), resolution},
                              {app.count("--mesh-resolution"), mesh_resolution},
                              {app.count("--texture-resolution"), texture_resolution}})
        if (given && !(v > 0.0)) throw UsageError("resolutions must be positive");
      import.resolution_m = resolution;
      import.mesh_resolution_m = mesh_resolution;
      import.texture_resolution_m = texture_resolution;
      import.seed = seed;
      if (!crop.empty()) import.crop = std::array<double, 4>{crop[0], crop[1], crop[2], crop[3]};
      terrain::ImportReport report;
      t = terrain::write_import(input, import, outputs, &report, tool.progress());
      if (!report.reprojected_to.empty())
        tool.note(std::string(report.reprojected_from_geographic ? "the DEM is in degrees (a geographic CRS): " : "") +
                  "reprojected to " + report.reprojected_to + " at " + human_number(t.dem.dx) +
                  " m cells, recorded in the terrain's .tif");
      if (report.negated) tool.note("depths are positive down: negated to heights (z up)");
      if (import.recentre)
        tool.note("recentred: subtracted x " + human_number(report.offset.x()) + ", y " +
                  human_number(report.offset.y()) + ", z " + human_number(report.offset.z()));
      tool.note(std::string("imported ") + (report.from_mesh ? "a mesh, rasterised" : "a DEM") + ": " +
                std::to_string(report.valid_cells) + " of " + std::to_string(t.dem.cols * t.dem.rows) +
                " cells have a height");
    }
    if (!rugosity_out.empty()) io::write_raster(rugosity_out, *t.rugosity, raster_driver);
    if (!placements_out.empty()) terrain::write_placements_csv(placements_out, mosaic, mosaic_report);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    tool.note("DEM " + std::to_string(t.dem.cols) + " x " + std::to_string(t.dem.rows) + " at " +
              human_number(t.dem.dx) + " m, mesh " + std::to_string(t.mesh_vertices) + " vertices / " +
              std::to_string(t.mesh_faces) + " triangles, texture " + std::to_string(t.texture_width) + " x " +
              std::to_string(t.texture_height) + "; " + fixed(seconds, 1) + " s");
    // The extent in the DEM's own coordinates, as --area takes it (plan-path, survey).
    tool.note("extent " + io::format_short(t.x_min()) + "," + io::format_short(t.y_min()) + "," +
              io::format_short(t.x_max()) + "," + io::format_short(t.y_max()) + " (XMIN,YMIN,XMAX,YMAX for --area)");
    if (is_mosaic) {
      double least = 1.0;
      for (const auto& p : mosaic_report.placed) least = std::min(least, p.max_weight);
      tool.note("placed " + std::to_string(mosaic_report.placed.size()) + " tiles from " +
                std::to_string(mosaic.tiles.size()) + " files: reef (weight above 0) on " +
                fixed(100.0 * mosaic_report.reef_fraction, 1) + " % of the site, weight 1 on " +
                fixed(100.0 * mosaic_report.core_fraction, 1) + " %");
      if (least < 1.0)
        tool.note("a tile's data is narrower than twice --feather: its weight reaches only " + fixed(least, 3));
    }
    if (!t.rugosity) {
      tool.note("the terrain is smaller than one " + human_number(window) + " m rugosity window: no summary");
      return;
    }
    const terrain::Summary s = terrain::summarise(t.rugosity->bands[0]);
    tool.note("rugosity in " + human_number(window) + " m windows (" + std::to_string(s.count) +
              "): min " + fixed(s.min, 3) + ", 5% " + fixed(s.p05, 3) + ", median " + fixed(s.median, 3) + ", 95% " +
              fixed(s.p95, 3) + ", max " + fixed(s.max, 3));
    if (!t.reef_windows) return;
    const terrain::ReefSandRugosity by_reef = terrain::rugosity_by_reef_windows(*t.rugosity, *t.reef_windows);
    auto part = [&](const terrain::Summary& p) {
      return "(" + std::to_string(p.count) + ")" +
             (p.count ? ": 5% " + fixed(p.p05, 3) + ", median " + fixed(p.median, 3) + ", 95% " + fixed(p.p95, 3)
                      : std::string());
    };
    tool.note("rugosity in reef windows (mean weight 0.5 or more) " + part(by_reef.reef) +
              "; in sand windows (weight 0) " + part(by_reef.sand));
  });
}
