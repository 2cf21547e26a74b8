// mesh-eval: the paper's evaluation of a survey against a ground-truth mesh.
#include <auvsurvey/cli/tool.hpp>
#include <auvsurvey/core/stage_error.hpp>
#include <auvsurvey/eval/evaluate.hpp>
#include <auvsurvey/io/csv.hpp>
#include <auvsurvey/io/file.hpp>
#include <auvsurvey/io/geodetic.hpp>
#include <auvsurvey/io/mesh.hpp>
#include <auvsurvey/io/pcd.hpp>
#include <auvsurvey/io/polygon.hpp>
#include <auvsurvey/map/map_set.hpp>
#include <auvsurvey/terrain/import.hpp>

#include <memory>
#include <optional>
#include <sstream>

using namespace auvsurvey;

int main(int argc, char** argv) {
  cli::Tool tool("mesh-eval",
                 "Reconstruct the surface a map (or cloud) holds and measure it against a ground-truth mesh: "
                 "mesh error both ways and multi-scale rugosity error.");
  CLI::App& app = tool.app();

  std::string input, truth_path, output, metrics_out = "-", distances_out, windows_out;
  std::string method, engine = "pcl", windows = "0.5,1,2,4";
  std::vector<double> area;
  bool json = false, no_header = false, no_icp = false;
  double occupied = 0.5;
  eval::EvaluationOptions options;
  app.add_option("input", input,
                 "Survey: map (.bt/.ot, '-': stdin), map set (a folder with an index), cloud (.pcd) or mesh "
                 "(.ply/.obj/.off)")->required();
  app.add_option("truth", truth_path, "Ground truth: mesh (.ply/.obj/.off) or DEM (any GDAL raster), by content")->required();
  app.add_option("-o,--output", output, "Reconstructed (and aligned) mesh to write, .ply");
  app.add_option("--metrics-out", metrics_out, "Summary row to write ('-': stdout)")->capture_default_str();
  app.add_flag("--json", json, "Summary as one JSON object instead of CSV");
  app.add_flag("--no-header", no_header, "CSV summary without its header row (to append to a table)");
  app.add_option("--distances-out", distances_out, "Per-sample distances CSV to write");
  app.add_option("--windows-out", windows_out, "Per-window rugosity CSV to write");
  cli::add_vector_option(app, "--area", area, 4, "Survey area XMIN,YMIN,XMAX,YMAX, world metres (default: the truth's XY bounds)");
  std::string area_file;
  app.add_option("--area-file", area_file,
                 "Survey area as polygons (GeoJSON, shapefile or any OGR vector file, first layer), put into the map's "
                 "CRS: only samples and rugosity windows inside them count");
  cli::add_deprecated_alias(app, cli::add_recon_option(app, method), "--method");
  app.add_option("--poisson", engine, "Poisson engine: pcl or cgal")->check(CLI::IsMember({"pcl", "cgal"}))->capture_default_str();
  app.add_option("--depth", options.reconstruction.depth, "Octree depth of PCL's Poisson (0: from extent and spacing)")
      ->check(CLI::Range(0, 14))->capture_default_str();
  app.add_option("--normal-neighbours", options.reconstruction.normal_neighbours, "Neighbours for each normal")
      ->check(CLI::Range(3, 1000))->capture_default_str();
  app.add_option("--trim-distance", options.reconstruction.trim_distance,
                 "Remove faces farther than this from the points, metres (default 2.5 x spacing)");
  app.add_option("--cell", options.reconstruction.cell, "Height-field cell, metres (default: the point spacing)");
  std::string top;
  cli::add_deprecated_alias(app, cli::add_score_top_option(app, top), "--top");
  app.add_option("--occupied", occupied, "Occupancy probability above which a voxel is surface")
      ->check(CLI::Range(0.0, 1.0))->capture_default_str();
  app.add_flag("--no-icp", no_icp, "Do not align the reconstruction onto the truth");
  app.add_option("--icp-max-distance", options.icp_options.max_correspondence_distance,
                 "ICP correspondence distance, metres")->check(cli::positive())->capture_default_str();
  app.add_option("--icp-iterations", options.icp_options.iterations, "ICP iterations")->check(CLI::Range(1, 100000))->capture_default_str();
  app.add_option("--samples", options.samples, "Surface samples per direction")->check(CLI::Range(3, 100000000))->capture_default_str();
  app.add_option("--seed", options.seed, "Seed of the surface sampling")->capture_default_str();
  app.add_flag("--observed-only", options.observed_only, "Count ground truth only where the survey put points");
  app.add_flag("--whole-mesh", options.whole_mesh,
               "Score the whole reconstruction, not only its part inside the area (the truth's XY bounds by default)");
  app.add_option("--windows", windows, "Rugosity window sizes, metres, comma-separated")->capture_default_str();
  app.add_option("--min-coverage", options.min_coverage, "Fraction of a window both surfaces must cover to count")
      ->check(cli::positive_at_most(1.0))->capture_default_str();

  return tool.run(argc, argv, [&] {
    if (input == "-" && truth_path == "-") throw UsageError("only one input can be read from stdin");
    for (const std::string* out : {&output, &distances_out, &windows_out, &metrics_out})
      if (!out->empty() && *out != "-") {
        io::refuse_output_over_input(*out, input);
        io::refuse_output_over_input(*out, truth_path);
      }
    if (output == "-") throw UsageError("--output must name a .ply file (a binary mesh does not go to a terminal)");
    if (json && no_header) throw UsageError("--no-header applies to the CSV summary, not --json");
    options.window_sizes = cli::parse_window_sizes(windows);
    options.reconstruction.method = eval::parse_reconstruction_method(method);
    options.reconstruction.engine = eval::parse_poisson_engine(engine);
    const metrics::TopSurface top_surface = metrics::parse_top_surface(top);
    options.icp = !no_icp;
    options.keep_samples = !distances_out.empty();
    options.keep_windows = !windows_out.empty();
    if (!area.empty()) {
      options.area = Area{{area[0], area[1]}, {area[2], area[3]}};
      eval::validate_area(*options.area);
    }

    const std::string kind = io::extension(input);
    // A map is read first: its CRS is the frame a DEM truth must be in. A map
    // set's index is read now, its tiles one at a time below.
    std::optional<map::OccupancyMap> occupancy;
    std::optional<map::MapSet> set;
    if (map::MapSet::names_map_set(input))
      set.emplace(map::MapSet::open(input));
    else if (kind != "ply" && kind != "obj" && kind != "off" && kind != "pcd")
      occupancy.emplace(map::OccupancyMap::read(input));
    const std::string crs = occupancy ? occupancy->frame().crs : set ? set->index().frame.crs : "";  // for the mesh written
    if (!area_file.empty()) {
      options.polygon = std::make_shared<const io::PolygonArea>(io::read_polygon_area(area_file, crs));
      Area box{options.polygon->min, options.polygon->max};
      if (options.area) box = {box.min.cwiseMax(options.area->min), box.max.cwiseMin(options.area->max)};
      if (!(box.max.array() > box.min.array()).all())
        throw UsageError("--area-file: the polygons lie outside --area");
      options.area = box;
    }
    const terrain::TruthSurface truth_surface = terrain::import_truth_surface(truth_path, crs);
    const io::TriangleMesh& truth = truth_surface.mesh;
    eval::validate_mesh(truth, display_name(truth_path));
    if (!truth_surface.reprojected_to.empty())
      tool.note(display_name(truth_path) + ": the DEM is in degrees: reprojected to " + truth_surface.reprojected_to);
    eval::EvaluationResult result;
    bool mesh_written = false;
    if (set && eval::tile_local(options)) {
      // Tile by tile: the one map's result without holding the site's
      // reconstruction (mesh-eval(1), "Map sets").
      try {
        result = eval::evaluate_map_set(*set, top_surface, occupied, truth, options, output, tool.progress());
      } catch (const StageError& e) {
        throw e.in_file(display_name(e.stage() == "truth" ? truth_path : input));
      }
      mesh_written = !output.empty();
    } else if (!set && (kind == "ply" || kind == "obj" || kind == "off")) {
      const io::TriangleMesh estimate = io::read_mesh(input);
      eval::validate_mesh(estimate, display_name(input));
      result = eval::evaluate_mesh(estimate, truth, options, tool.progress());
    } else {
      std::vector<Eigen::Vector3d> points;
      double spacing = -1.0;
      if (set) {
        // Poisson solves over the whole site: the points the one map of its
        // tiles would give, in its order, all at once.
        tool.note(display_name(input) + ": Poisson reconstructs the whole map set at once; only the heightfield "
                  "reconstruction evaluates it tile by tile");
        points = eval::surface_points(*set, options.area, top_surface, occupied);
        spacing = set->index().resolution;
      } else if (kind == "pcd") {
        points = io::read_pcd(input).points;
        if (options.area) points = eval::points_in_area(points, *options.area);
      } else {
        points = eval::surface_points(*occupancy, options.area, top_surface, occupied);
        spacing = occupancy->resolution();
      }
      try {
        result = eval::evaluate(points, spacing, truth, options, tool.progress());
      } catch (const StageError& e) {
        // A stage refused the data: name the file it came from.
        throw e.in_file(display_name(e.stage() == "truth" ? truth_path : input));
      }
    }

    if (!output.empty()) {
      if (!mesh_written) io::write_ply(output, result.reconstruction.mesh);
      if (!crs.empty()) io::write_crs_sidecar(output, crs);
    }
    if (!distances_out.empty()) {
      io::AtomicOutput out(distances_out);
      eval::write_distances_csv(out.stream(), result);
      out.commit();
    }
    if (!windows_out.empty()) {
      io::AtomicOutput out(windows_out);
      eval::write_windows_csv(out.stream(), result);
      out.commit();
    }
    {
      io::AtomicOutput out(metrics_out);
      if (json)
        eval::write_summary_json(out.stream(), result, options);
      else
        eval::write_summary_csv(out.stream(), result, options, !no_header);
      out.commit();
    }
    std::ostringstream note;
    note.precision(3);
    note << result.method << ": " << result.input_points << " input points, " << result.recon_faces
         << " faces; mean error " << result.to_truth.mean << " / " << result.from_truth.mean << " m, Hausdorff "
         << result.hausdorff << " m; " << result.outside_area_m2 << " m^2 outside the area clipped; times: reconstruct " << result.times.reconstruct_s << " s, icp "
         << result.times.icp_s << " s, distances " << result.times.distance_s << " s, rugosity "
         << result.times.rugosity_s << " s";
    tool.note(note.str());
  });
}
