// sonar2oct: a multibeam pass into an occupancy map, from real soundings or
// simulated over a terrain along a path.
#include <auvsurvey/core/format.hpp>
#include <auvsurvey/cli/tool.hpp>
#include <auvsurvey/io/csv.hpp>
#include <auvsurvey/io/file.hpp>
#include <auvsurvey/io/geodetic.hpp>
#include <auvsurvey/io/raster.hpp>
#include <auvsurvey/map/map_set.hpp>
#include <auvsurvey/map/resolution.hpp>
#include <auvsurvey/io/path.hpp>
#include <auvsurvey/sim/gsf_soundings.hpp>
#include <auvsurvey/sim/mblist_soundings.hpp>
#include <auvsurvey/sim/multibeam.hpp>
#include <auvsurvey/sim/multibeam_soundings.hpp>
#include <auvsurvey/sim/raycaster.hpp>
#include <auvsurvey/terrain/terrain.hpp>

#include <optional>

using namespace auvsurvey;

namespace {
bool tiled_output(const std::string& output, const std::string& input_map) {
  return map::MapSet::names_map_set(output) || map::MapSet::names_map_set(input_map);
}
}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool("sonar2oct",
                 "Insert a multibeam sonar pass into an OctoMap occupancy map (.bt/.ot): real soundings (GSF or a CSV "
                 "soundings table), or "
                 "soundings simulated over a terrain along a path (--terrain).");
  CLI::App& app = tool.app();

  std::string input, output, input_map, format = "ot", crs, terrain_path, soundings_out, detection = "auto",
      footprint_model = "axis", footprint_across = "cone";
  std::vector<double> frame_origin;
  map::SensorModel model = map::SensorModel::sonar();
  map::NewMapOptions new_map;
  new_map.resolution = 0.1;
  sim::MultibeamOptions beams;
  bool use_path_z = false, compare = false;
  std::string compare_grid;
  double max_distance = 20000.0;
  double terrain_chunk = 0.0;

  app.add_option("input", input,
                 "Soundings: a GSF file, an mblist listing or a soundings table (known by their content); with "
                 "--terrain the path table to fly ('-': stdin)")->required();
  app.add_option("-o,--output", output, "Map to write: .bt or .ot, '-' for stdout, or a map set: a folder ending in '/'")
      ->required();
  app.add_option("-m,--map", input_map,
                 "Existing map to update (.bt or .ot by content, '-': stdin), or map set; may equal --output");
  cli::MapSetArgs map_set;
  cli::add_map_set_options(app, map_set);
  cli::TileRowArg tile_row;
  cli::add_tile_row_option(app, tile_row, cli::TileRowJob::write);
  app.add_option("--format", format, "Map format written to stdout")->check(CLI::IsMember({"bt", "ot"}))->capture_default_str();
  app.add_option("-r,--resolution", new_map.resolution, "Voxel edge in metres of a new map")
      ->check(cli::in_range(map::kMinResolution, map::kMaxResolution))->capture_default_str();
  cli::add_vector_option(app, "--frame-origin", frame_origin, 3,
                         "Local frame origin X,Y,Z of a new map, world metres (default: chosen from the first ping)");
  app.add_option("--crs", crs, "Coordinate reference system recorded in a new map (e.g. EPSG:32658); GSF and mblist positions are "
                 "projected into it (default for them: the data's UTM zone)");
  app.add_option("--soundings-out", soundings_out, "Also write the soundings inserted, as a soundings table ('-': stdout)");
  app.add_option("--max-distance", max_distance,
                 "Soundings farther than this from their sensor (metres) are refused as absurd")
      ->check(cli::positive())->capture_default_str();
  cli::add_sensor_model_options(app, model);
  app.add_option("--footprint", footprint_model,
                 "How a sounding updates the map: axis (one voxel, at the sounding: one a beam, as a multibeam reports "
                 "it) or cone (every voxel of the beam's footprint)")
      ->check(CLI::IsMember({"cone", "axis"}))->capture_default_str();
  app.add_option("--footprint-across", footprint_across,
                 "Across the track a cone footprint has the cone's full width (cone) or reaches halfway to the "
                 "neighbouring soundings (neighbours)")
      ->check(CLI::IsMember({"cone", "neighbours"}))->capture_default_str();
  app.add_option("--beam-width", beams.beam_width_deg, "Full cone angle of one beam, degrees")->capture_default_str();

  const std::string sim = "Simulation (with --terrain)";
  app.add_option("-t,--terrain", terrain_path, "Terrain to simulate over (stem or any of its .ply/.tif/.png files)")->group(sim);
  app.add_option("--swath", beams.swath_deg, "Full swath angle, degrees")->capture_default_str()->group(sim);
  app.add_option("--beam-spacing", beams.beam_spacing_deg, "Angle between beams, degrees")->capture_default_str()->group(sim);
  app.add_option("--rays-per-beam", beams.rays_per_beam, "Rays sampling each beam's cone")->capture_default_str()->group(sim);
  app.add_option("--detection", detection,
                 "How a beam's range is read from its rays: mean (amplitude), median, min, phase (interferometric: "
                 "the seafloor on the beam's axis plane) or auto (amplitude near nadir, phase beyond --phase-switch)")
      ->check(CLI::IsMember({"mean", "median", "min", "phase", "auto"}))->capture_default_str()->group(sim);
  app.add_option("--phase-switch", beams.phase_switch_deg,
                 "With --detection auto: beams farther than this from nadir (degrees) use phase detection")
      ->check(CLI::Range(0.0, 90.0))->capture_default_str()->group(sim);
  app.add_option("--altitude", beams.altitude, "Altitude held above the terrain, metres")->capture_default_str()->group(sim);
  app.add_flag("--use-path-z", use_path_z, "Fly the path's own z instead of holding --altitude")->group(sim);
  app.add_option("--range-noise", beams.range_noise, "Standard deviation of the range noise, metres")->capture_default_str()->group(sim);
  cli::add_ping_rate_option(app, beams.ping_rate_hz, sim);
  app.add_option("--speed", beams.speed, "Vehicle speed along the path, metres per second")->capture_default_str()->group(sim);
  app.add_option("--seed", beams.seed, "Seed of the range noise")->capture_default_str()->group(sim);
  app.add_flag("--compare", compare,
               "Report on stderr how the map's top surface matches the terrain (mean and 95th percentile |dz|)")->group(sim);
  app.add_option("--terrain-chunk", terrain_chunk,
                 "Into a map set: edge in metres of the chunks the terrain's mesh is cast against, each built when a "
                 "ping first reaches it (0: about 131072 triangles a chunk)")
      ->check(CLI::NonNegativeNumber)->capture_default_str()->group(sim);
  app.add_option("--compare-grid", compare_grid,
                 "Write the map's top surface, the terrain and their difference per column as a GeoTIFF")->group(sim);

  tool.add_threads_option();

  return tool.run(argc, argv, [&] {
    if (input == "-" && input_map == "-") throw UsageError("only one input can be read from stdin");
    io::refuse_output_over_input(output, input);
    if (!soundings_out.empty()) {
      io::refuse_output_over_input(soundings_out, input);
      if (soundings_out == "-" && output == "-") throw UsageError("--soundings-out and --output cannot both be stdout");
    }
    if (!input_map.empty() && (app.count("--resolution") || !frame_origin.empty() || !crs.empty()))
      throw UsageError("--resolution, --frame-origin and --crs describe a new map; they cannot change --map");
    if (terrain_path.empty()) {
      for (const char* name : {"--swath", "--beam-spacing", "--rays-per-beam", "--detection", "--phase-switch", "--altitude",
                               "--use-path-z", "--range-noise", "--ping-rate", "--speed", "--seed", "--compare", "--compare-grid",
                               "--terrain-chunk"})
        if (app.count(name)) throw UsageError(std::string(name) + " needs --terrain (it describes a simulated pass)");
    }
    if (app.count("--terrain-chunk") && !tiled_output(output, input_map))
      throw UsageError("--terrain-chunk needs a map set (-o DIR/)");
    if (app.count("--tile-row") && !tiled_output(output, input_map))
      throw UsageError("--tile-row needs a map set (-o DIR/)");
    if (app.count("--tile-row") && !soundings_out.empty())
      throw UsageError("--soundings-out needs the whole pass; a --tile-row job has only the pings that reach its row");
    const std::optional<int> row = tile_row.value();
    const std::string row_note = row ? " of row " + std::to_string(*row) : std::string();
    if (!frame_origin.empty()) new_map.frame_origin = Eigen::Vector3d(frame_origin[0], frame_origin[1], frame_origin[2]);
    new_map.crs = crs;
    model.validate();
    // Checked here, not only by insert_pings, so that a bad --beam-width is
    // refused before the soundings are read.
    sim::FootprintOptions footprint;
    footprint.model = sim::parse_footprint(footprint_model);
    footprint.beam_width_deg = beams.beam_width_deg;
    footprint.across = sim::parse_footprint_across(footprint_across);
    footprint.validate();
    beams.hold_altitude = !use_path_z;
    beams.detection = sim::parse_beam_detection(detection);
    beams.max_range = model.max_range > 0.0 ? model.max_range : 1e6;

    const bool tiled = tiled_output(output, input_map);
    if (tiled) {
      if (!input_map.empty() && !(map::MapSet::names_map_set(output) && map::MapSet::names_map_set(input_map) &&
                                  io::same_file(input_map, output)))
        throw UsageError("a map set is updated in place: give it as both --map and --output");
      if (!input_map.empty() && map_set.given())
        throw UsageError("--tile-edge and --margin describe a new map set; they cannot change --map");
      if (compare || !compare_grid.empty()) throw UsageError("--compare and --compare-grid need one map, not a map set");
    } else if (map_set.given()) {
      throw UsageError("--tile-edge and --margin describe a map set; " + output + " is one map (a map set's name ends in '/')");
    }
    std::optional<map::OccupancyMap> occupancy;
    std::optional<map::MapSet> set;
    if (tiled && !input_map.empty()) {
      set = map::MapSet::open(input_map);
      occupancy = set->empty_map();  // the set's frame and CRS, for the readers below
    } else if (!input_map.empty()) {
      occupancy = map::OccupancyMap::read(input_map);
    }
    const double edge = map_set.edge(new_map.resolution);
    const double set_margin = map_set.margin_for(edge);
    if (tiled && terrain_path.empty() && soundings_out.empty() && sim::is_soundings_table_file(input)) {
      // A soundings table streams in pieces of whole pings: memory for a piece and a tile.
      const sim::SoundingInsertReport report =
          sim::insert_soundings_file_tiled(set, output, input, max_distance, model, new_map, edge, set_margin, footprint,
                                           tool.progress(), std::size_t{64} << 20, row);
      if (report.soundings == 0) throw Error(display_name(input), "no soundings to insert");
      tool.note("inserted " + std::to_string(report.soundings) + " soundings from " + std::to_string(report.pings) +
                " pings; wrote " + std::to_string(report.tiles_written) + " tiles" + row_note);
      return;
    }
    std::vector<sim::SonarPing> pings;
    std::optional<terrain::Terrain> terrain;
    if (terrain_path.empty()) {
      const std::string bytes = io::read_file(input);
      const bool gsf = io::looks_like_gsf(bytes), mblist = !gsf && sim::looks_like_mblist(bytes);
      // GSF and mblist give degrees: they are projected into the map's CRS,
      // --crs, or the data's UTM zone, which a new map then records.
      std::string target_crs;
      if (gsf || mblist) {
        if (occupancy) {
          target_crs = occupancy->frame().crs;
          if (!io::crs_is_projected(target_crs))
            throw Error(input_map, target_crs.empty()
                                       ? std::string("the map records no CRS, so positions in degrees (") +
                                             (gsf ? "GSF" : "mblist") + ") cannot be placed in it"
                                       : "the map's CRS '" + target_crs + "' is not projected");
        } else if (!crs.empty()) {
          if (!io::crs_is_projected(crs))
            throw UsageError("--crs '" + crs + "' is not a projected CRS (" + (gsf ? "GSF" : "mblist") +
                             " positions are placed in metres)");
          target_crs = crs;
        }
      }
      if (gsf) {
        sim::GsfSoundingOptions options;
        options.max_distance = max_distance;
        options.crs = target_crs;
        sim::GsfSoundingReport r;
        pings = sim::gsf_soundings(io::parse_gsf(bytes, input), input, options, &r);
        new_map.crs = r.crs;
        tool.note("read " + r.version + ": " + std::to_string(r.beams) + " beams of " + std::to_string(r.pings) +
                  " pings in " + r.crs + (target_crs.empty() ? " (the first ping's UTM zone)" : "") + "; left out " +
                  std::to_string(r.beams_flagged) + " flagged beams and " + std::to_string(r.pings_ignored) +
                  " pings ignored or without a valid beam");
      } else if (mblist) {
        sim::MblistOptions options;
        options.max_distance = max_distance;
        options.crs = target_crs;
        sim::MblistReport r;
        pings = sim::mblist_soundings(bytes, input, options, &r);
        new_map.crs = r.crs;
        tool.note("read an mblist listing: " + std::to_string(r.beams) + " beams of " + std::to_string(r.pings) +
                  " pings in " + r.crs + (target_crs.empty() ? " (the first sensor's UTM zone)" : ""));
      } else {
        pings = sim::read_soundings(io::CsvTable::parse(bytes, input), max_distance);
      }
    } else {
      beams.validate();
      // Into a map set the mesh is read in chunks by the caster below and the
      // DEM in bands under the track, neither whole: here only the DEM's grid.
      if (tiled) {
        terrain.emplace();
        terrain->dem = terrain::dem_grid(terrain_path);
      } else {
        terrain = terrain::load_terrain(terrain_path);
      }
      // A new map over a georeferenced terrain is in the terrain's CRS (as survey's), so that
      // its products (oct-rugosity's GeoTIFFs) land on the DEM it came from.
      if (input_map.empty() && crs.empty()) new_map.crs = io::compact_crs(terrain->dem.crs_wkt);
      const Path path = io::read_path_file(input);
      std::vector<sim::TrackPoint> track(path.size());
      for (std::size_t i = 0; i < path.size(); ++i) track[i] = {path[i].position, path[i].yaw, path[i].s};
      if (tiled) {
        // The mesh in chunks built as the pings reach them, the pings
        // simulated and inserted a piece at a time.
        sim::TiledRaycasterOptions chunks;
        chunks.chunk_edge = terrain_chunk;
        const sim::StreamedPassReport pass = sim::simulate_pass_into_map_set(
            set, output, *terrain, terrain::terrain_files(terrain_path)[0], track, beams, chunks, soundings_out, model,
            new_map, edge, set_margin, footprint, tool.progress(), 4096, row);
        const sim::MultibeamReport& simulated = pass.simulated;
        if (row)
          tool.note("row " + std::to_string(*row) + ": left out " + std::to_string(simulated.pings_left_out) +
                    " pings whose swath cannot reach it");
        tool.note("simulated " + std::to_string(simulated.soundings) + " soundings in " +
                  std::to_string(simulated.pings) + " pings (" + std::to_string(simulated.beams_missed) +
                  " beams without a return, " + std::to_string(simulated.pings_empty) +
                  " pings off the terrain); the mesh's " + std::to_string(pass.faces) + " triangles in " +
                  std::to_string(pass.chunks) + " chunks of " + human_number(pass.chunk_edge) + " m, " +
                  std::to_string(pass.chunk_builds) + " builds");
        const sim::SoundingInsertReport& report = pass.inserted;
        // A row's job may have no sounding where the pass has some elsewhere.
        if (!pass.any_soundings) throw Error(display_name(input), "no soundings to insert");
        tool.note("inserted " + std::to_string(report.soundings) + " soundings from " + std::to_string(report.pings) +
                  " pings; wrote " + std::to_string(report.tiles_written) + " tiles" + row_note);
        return;
      }
      const sim::Raycaster caster(terrain->mesh);
      sim::MultibeamReport report;
      pings = sim::simulate_multibeam(*terrain, caster, track, beams, &report, tool.progress());
      tool.note("simulated " + std::to_string(report.soundings) + " soundings in " + std::to_string(report.pings) +
                " pings (" + std::to_string(report.beams_missed) + " beams without a return, " +
                std::to_string(report.pings_empty) + " pings off the terrain)");
    }
    if (!soundings_out.empty()) sim::write_soundings_file(soundings_out, pings);

    if (tiled) {
      const sim::SoundingInsertReport report = sim::insert_pings_tiled(set, output, pings, model, new_map, edge,
                                                                       set_margin, footprint, tool.progress(), row);
      if (report.soundings == 0) throw Error(display_name(input), "no soundings to insert");
      tool.note("inserted " + std::to_string(report.soundings) + " soundings from " + std::to_string(report.pings) +
                " pings; wrote " + std::to_string(report.tiles_written) + " tiles" + row_note);
      return;
    }
    const sim::SoundingInsertReport report =
        sim::insert_pings(occupancy, pings, model, new_map, footprint, tool.progress());
    if (report.soundings == 0) throw Error(display_name(input), "no soundings to insert");
    occupancy->write(output, map::map_format_for(output, format == "bt" ? map::MapFormat::bt : map::MapFormat::ot));
    auto range = [](double a, double b) { return human_number(a) + ".." + human_number(b); };
    tool.note("inserted " + std::to_string(report.soundings) + " soundings from " + std::to_string(report.pings) +
              " pings (x " + range(report.min.x(), report.max.x()) + ", y " + range(report.min.y(), report.max.y()) +
              ", z " + range(report.min.z(), report.max.z()) + "); the map has " +
              std::to_string(occupancy->leaf_count()) + " leaves");
    if (report.ping_spacing_m > report.footprint_m)
      tool.note("warning: pings are " + human_number(report.ping_spacing_m) +
                " m apart (median), more than a beam's footprint along the track (" +
                human_number(report.footprint_m) + " m at nadir): the seafloor between pings is not seen" +
                (terrain ? "; raise --ping-rate or lower --speed" : ""));
    // A thin beam sees the rows its pings cross: pings more than two voxels
    // apart leave whole rows between them unseen.
    if (footprint.model == sim::Footprint::axis && report.ping_spacing_m > 2.0 * occupancy->resolution() &&
        report.ping_spacing_m <= report.footprint_m)
      tool.note("warning: pings are " + human_number(report.ping_spacing_m) + " m apart (median), more than two " +
                human_number(occupancy->resolution()) +
                " m voxels: with --footprint axis the rows between pings are not seen" +
                (terrain ? "; raise --ping-rate, lower --speed or use a coarser map" : ""));
    if (terrain && (compare || !compare_grid.empty())) {
      const sim::SurfaceAgreement agreement = sim::compare_top_surface(*occupancy, *terrain);
      if (!compare_grid.empty()) io::write_geotiff(compare_grid, agreement.grid);
      tool.note("top surface vs terrain over " + std::to_string(agreement.compared) + " of " +
                std::to_string(agreement.columns) + " columns: mean |dz| " + human_number(agreement.mean_abs_error) +
                " m, 95% " + human_number(agreement.p95_abs_error) + " m, max " +
                human_number(agreement.max_abs_error) + " m, bias " + human_number(agreement.mean_error) + " m");
      const auto& sub = agreement.subvoxel;
      tool.note("sub-voxel top surface vs terrain over " + std::to_string(sub.compared) + " of " +
                std::to_string(agreement.columns) + " columns: mean |dz| " + human_number(sub.mean_abs_error) +
                " m, 95% " + human_number(sub.p95_abs_error) + " m, max " + human_number(sub.max_abs_error) +
                " m, bias " + human_number(sub.mean_error) + " m");
    }
  });
}
