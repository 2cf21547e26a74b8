// mesh-eval: the paper's evaluation of a survey against a ground-truth mesh.
#include <auvsurvey/cli/tool.hpp>
#include <auvsurvey/core/stage_error.hpp>
#include <auvsurvey/eval/evaluate.hpp>
#include <auvsurvey/eval/evaluate_survey.hpp>
#include <auvsurvey/io/file.hpp>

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

    // The windows table is written as the windows come (a map set's are never
    // held whole), but after the distances where both go to stdout.
    std::optional<io::AtomicOutput> windows_file;
    std::optional<eval::WindowsCsv> windows_table;
    if (!windows_out.empty() && windows_out != "-") {
      windows_file.emplace(windows_out);
      windows_table.emplace(windows_file->stream());
      options.window_sink = [&](const eval::WindowPair& w) { windows_table->add(w); };
    }
    eval::SurveyInput survey;
    survey.input = input;
    survey.truth = truth_path;
    survey.area_file = area_file;
    survey.top = top_surface;
    survey.occupied = occupied;
    survey.mesh_out = output;
    const eval::EvaluationResult result =
        eval::evaluate_survey(survey, options, [&](const std::string& line) { tool.note(line); }, tool.progress());
    if (!distances_out.empty()) {
      io::AtomicOutput out(distances_out);
      eval::write_distances_csv(out.stream(), result);
      out.commit();
    }
    if (windows_file) {
      windows_file->commit();
    } else if (!windows_out.empty()) {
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
