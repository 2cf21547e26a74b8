#include "auvsurvey/eval/evaluate.hpp"

#include <algorithm>
#include <chrono>
#include <limits>
#include <optional>
#include <cmath>
#include <random>
#include <unordered_set>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/quantity_error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/core/warning.hpp"
#include "auvsurvey/core/stage_error.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/io/polygon.hpp"
#include "evaluate_detail.hpp"

namespace auvsurvey::eval {

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

void detail::validate_options(const EvaluationOptions& options) {
  if (options.area) validate_area(*options.area);
  if (options.samples < 3) throw QuantityError("samples", " must be at least 3");
  if (options.window_sizes.empty()) throw UsageError("at least one window size is needed");
  for (double s : options.window_sizes)
    if (!(s > 0.0) || !std::isfinite(s)) throw UsageError("window sizes must be positive lengths");
  if (!(options.min_coverage > 0.0) || options.min_coverage > 1.0)
    throw QuantityError("min coverage", " must be in (0, 1]");
}


bool window_inside(const io::PolygonArea& polygon, const WindowRugosity& window) {
  const Eigen::Vector2d c = window.center;
  // Corners a hair inside, so that a window whose edge is the polygon's counts.
  const double h = 0.5 * window.size * (1.0 - 1e-9);
  if (!polygon.contains(c)) return false;
  for (const Eigen::Vector2d corner : {Eigen::Vector2d(-h, -h), Eigen::Vector2d(h, -h), Eigen::Vector2d(h, h),
                                       Eigen::Vector2d(-h, h)})
    if (!polygon.contains(c + corner)) return false;
  return true;
}

namespace {

using detail::in_polygon;
using detail::ObservedCells;
using detail::validate_options;

// Everything after the reconstruction: ICP, distances, rugosity.
void measure(EvaluationResult& result, const std::vector<Eigen::Vector3d>& observed_points, double observed_cell,
             const io::TriangleMesh& truth, const Area& area, const EvaluationOptions& options,
             const ProgressFn& progress) {
  std::mt19937_64 rng(options.seed);
  auto start = std::chrono::steady_clock::now();
  report_progress(progress, "sampling the ground truth", 0, 1);
  std::vector<Eigen::Vector3d> truth_samples, truth_normals;
  {
    // Samples of the truth inside the area only: the truth may extend beyond
    // what was surveyed.
    std::vector<Eigen::Vector3d> samples, normals;
    detail::sample_truth(truth, area, options, rng, samples, normals);
    std::optional<ObservedCells> observed;
    if (options.observed_only) observed.emplace(observed_points, area.min, observed_cell);
    for (std::size_t i = 0; i < samples.size(); ++i)
      if (!observed || observed->contains(samples[i])) {
        truth_samples.push_back(samples[i]);
        truth_normals.push_back(normals[i]);
      }
  }
  detail::require_truth_samples(truth_samples.size(), options);

  const double sampling_s = seconds_since(start);
  start = std::chrono::steady_clock::now();
  if (options.icp) {
    report_progress(progress, "icp", 0, 1);
    // Only the reconstruction inside the area: what lies outside has no truth to match.
    std::vector<Eigen::Vector3d> source;
    for (const auto& p : sample_surface(result.reconstruction.mesh, std::min(options.samples, options.icp_options.max_points), rng))
      if (area.contains(p.x(), p.y()) && in_polygon(options, p)) source.push_back(p);
    IcpResult icp = align_icp(source, truth_samples, options.icp_options, truth_normals);
    result.reconstruction.mesh = transformed(result.reconstruction.mesh, icp.transform);
    result.icp = icp;
  }
  result.times.icp_s = seconds_since(start);

  start = std::chrono::steady_clock::now();
  if (!options.whole_mesh) {
    const double before = mesh_area(result.reconstruction.mesh);
    result.reconstruction.mesh = clip_mesh(result.reconstruction.mesh, area);
    if (result.reconstruction.mesh.faces.empty())
      throw StageError("reconstruction", "no part of the reconstruction lies inside the area");
    result.outside_area_m2 = std::max(0.0, before - mesh_area(result.reconstruction.mesh));
  }
  report_progress(progress, "distances", 0, 2);
  auto estimate_samples = sample_surface(result.reconstruction.mesh, options.samples, rng);
  if (options.polygon)
    estimate_samples.erase(std::remove_if(estimate_samples.begin(), estimate_samples.end(),
                                          [&](const Eigen::Vector3d& p) { return !in_polygon(options, p); }),
                           estimate_samples.end());
  const std::vector<double> to_truth = SurfaceDistance(truth).distances(estimate_samples);
  report_progress(progress, "distances", 1, 2);
  const std::vector<double> from_truth = SurfaceDistance(result.reconstruction.mesh).distances(truth_samples);
  report_progress(progress, "distances", 2, 2);
  detail::put_distances(result, options, estimate_samples, to_truth, truth_samples, from_truth);
  result.times.distance_s = sampling_s + seconds_since(start);

  start = std::chrono::steady_clock::now();
  for (std::size_t k = 0; k < options.window_sizes.size(); ++k) {
    report_progress(progress, "rugosity", k, options.window_sizes.size());
    const double size = options.window_sizes[k];
    const WindowRange grid = window_grid(area, size, options.max_windows);
    detail::put_rugosity(result, options, size, window_rugosity(result.reconstruction.mesh, area, size, grid),
                         window_rugosity(truth, area, size, grid));
  }
  report_progress(progress, "rugosity", options.window_sizes.size(), options.window_sizes.size());
  result.times.rugosity_s = seconds_since(start);
  const io::TriangleMesh& mesh = result.reconstruction.mesh;
  result.recon_vertices = mesh.vertices.size();
  result.recon_faces = mesh.faces.size();
  result.recon_area_m2 = mesh_area(mesh);
}

}  // namespace

Eigen::Vector3d detail::rpy(const Eigen::Matrix3d& r) {
  // ZYX: R = Rz(yaw) Ry(pitch) Rx(roll).
  return {std::atan2(r(2, 1), r(2, 2)), std::asin(std::clamp(-r(2, 0), -1.0, 1.0)), std::atan2(r(1, 0), r(0, 0))};
}

void detail::require_truth_samples(std::size_t samples, const EvaluationOptions& options) {
  if (samples < 3)
    throw StageError("truth", "fewer than 3 ground-truth samples fall inside the " +
                                  std::string(options.observed_only ? "observed " : "") + "area");
}

void detail::sample_truth(const io::TriangleMesh& truth, const Area& area, const EvaluationOptions& options,
                          std::mt19937_64& rng, std::vector<Eigen::Vector3d>& samples,
                          std::vector<Eigen::Vector3d>& normals) {
  std::vector<Eigen::Vector3d> all_normals;
  const auto all = sample_surface(truth, options.samples, rng, &all_normals);
  samples.clear();
  normals.clear();
  for (std::size_t i = 0; i < all.size(); ++i)
    if (area.contains(all[i].x(), all[i].y()) && in_polygon(options, all[i])) {
      samples.push_back(all[i]);
      normals.push_back(all_normals[i]);
    }
}

void detail::put_distances(EvaluationResult& result, const EvaluationOptions& options,
                           const std::vector<Eigen::Vector3d>& estimate_samples, const std::vector<double>& to_truth,
                           const std::vector<Eigen::Vector3d>& truth_samples, const std::vector<double>& from_truth) {
  result.to_truth = summarize(to_truth);
  result.from_truth = summarize(from_truth);
  result.hausdorff = std::max(result.to_truth.max, result.from_truth.max);
  if (options.keep_samples) {
    result.samples.reserve(to_truth.size() + from_truth.size());
    for (std::size_t i = 0; i < to_truth.size(); ++i) result.samples.push_back({true, estimate_samples[i], to_truth[i]});
    for (std::size_t i = 0; i < from_truth.size(); ++i) result.samples.push_back({false, truth_samples[i], from_truth[i]});
  }
}

void detail::put_rugosity(EvaluationResult& result, const EvaluationOptions& options, double size,
                          const std::vector<WindowRugosity>& estimate, const std::vector<WindowRugosity>& reference) {
  if (estimate.size() != reference.size()) throw Error("rugosity: the two window grids differ");
  RugosityTally tally(options.min_coverage);
  for (std::size_t i = 0; i < estimate.size(); ++i) {
    // The windows that lie inside the polygon, alone.
    if (options.polygon && !window_inside(*options.polygon, estimate[i])) continue;
    tally.add(estimate[i], reference[i]);
    if (!options.keep_windows) continue;
    if (options.window_sink)
      options.window_sink({estimate[i], reference[i]});
    else
      result.windows.push_back({estimate[i], reference[i]});
  }
  result.rugosity.push_back(tally.result(size));
}

void detail::warn_far_points(std::size_t far_points, std::size_t points, const NearBox& box,
                             const Eigen::Vector3d& first) {
  const auto h = [](double v) { return human_number(v); };
  warn(std::to_string(far_points) + " of " + std::to_string(points) + " survey point" + (points == 1 ? "" : "s") +
       (far_points == 1 ? " lies" : " lie") + " more than " + h(box.margin) +
       " m beyond the area and the truth's heights (x " + h(box.min.x() + box.margin) + " to " +
       h(box.max.x() - box.margin) + ", y " + h(box.min.y() + box.margin) + " to " + h(box.max.y() - box.margin) +
       ", z " + h(box.min.z() + box.margin) + " to " + h(box.max.z() - box.margin) + " m) and " +
       (far_points == 1 ? "is" : "are") + " left out; the first at " + h(first.x()) + ", " + h(first.y()) + ", " +
       h(first.z()));
}

NearBox near_box(const io::TriangleMesh& truth, const Area& area) {
  double z_min = std::numeric_limits<double>::infinity(), z_max = -z_min;
  for (const auto& v : truth.vertices) {
    z_min = std::min(z_min, v.z());
    z_max = std::max(z_max, v.z());
  }
  return near_box(z_min, z_max, area);
}

NearBox near_box(double z_min, double z_max, const Area& area) {
  NearBox box;
  box.margin = std::max({area.width(), area.height(), z_max - z_min});
  box.min = Eigen::Vector3d(area.min.x(), area.min.y(), z_min).array() - box.margin;
  box.max = Eigen::Vector3d(area.max.x(), area.max.y(), z_max).array() + box.margin;
  return box;
}

EvaluationResult evaluate(const std::vector<Eigen::Vector3d>& points, double spacing, const io::TriangleMesh& truth,
                          const EvaluationOptions& options, const ProgressFn& progress) {
  validate_options(options);
  validate_mesh(truth, "truth");
  const Area area = options.area ? *options.area : xy_bounds(truth);
  validate_area(area);
  EvaluationResult result;
  result.input_points = points.size();
  const NearBox box = near_box(truth, area);
  std::vector<Eigen::Vector3d> near;
  near.reserve(points.size());
  const Eigen::Vector3d* first_far = nullptr;
  for (const auto& p : points)
    if (!box.excludes(p))
      near.push_back(p);
    else if (!first_far)
      first_far = &p;
  result.far_points = points.size() - near.size();
  if (first_far) detail::warn_far_points(result.far_points, points.size(), box, *first_far);
  const auto start = std::chrono::steady_clock::now();
  result.reconstruction = reconstruct_surface(near, spacing, options.reconstruction, progress);
  result.times.reconstruct_s = seconds_since(start);
  result.method = options.reconstruction.method == ReconstructionMethod::heightfield
                      ? "heightfield"
                      : std::string("poisson-") + engine_name(options.reconstruction.engine);
  measure(result, near, result.reconstruction.spacing, truth, area, options, progress);
  return result;
}

EvaluationResult evaluate_mesh(const io::TriangleMesh& estimate, const io::TriangleMesh& truth,
                               const EvaluationOptions& options, const ProgressFn& progress) {
  validate_options(options);
  validate_mesh(estimate, "estimate");
  validate_mesh(truth, "truth");
  const Area area = options.area ? *options.area : xy_bounds(truth);
  validate_area(area);
  EvaluationResult result;
  result.method = "mesh";
  result.reconstruction.mesh = compact_mesh(estimate);
  result.input_points = result.reconstruction.mesh.vertices.size();
  double cell = median_spacing(result.reconstruction.mesh.vertices);
  if (!(cell > 0.0)) cell = std::max(area.width(), area.height());
  result.reconstruction.spacing = cell;
  // Observed cells from dense samples, not vertices: a coarse mesh's
  // triangles cover ground between its vertices.
  std::vector<Eigen::Vector3d> observed;
  if (options.observed_only) {
    std::mt19937_64 rng(options.seed ^ 0x9e3779b97f4a7c15ULL);
    observed = sample_surface(result.reconstruction.mesh, options.samples, rng);
  }
  measure(result, observed, cell, truth, area, options, progress);
  return result;
}

std::string size_label(double metres) {
  std::string text = io::format_double(metres);
  for (char& c : text)
    if (c == '.') c = 'p';
  return text;
}

std::vector<std::string> summary_columns(const EvaluationOptions& options) {
  std::vector<std::string> columns = {"method",         "input_points", "spacing_m",     "trim_distance_m",
                                      "poisson_depth",  "recon_vertices", "recon_faces", "recon_area_m2"};
  // Without ICP its columns would always be empty: they are left out.
  if (options.icp)
    for (const char* c : {"icp_converged", "icp_fitness_m2", "icp_tx_m", "icp_ty_m", "icp_tz_m", "icp_roll_rad",
                          "icp_pitch_rad", "icp_yaw_rad", "icp_centre_x_m", "icp_centre_y_m", "icp_centre_z_m"})
      columns.push_back(c);
  for (const char* c : {"to_truth_samples", "to_truth_mean_m", "to_truth_rms_m", "to_truth_max_m", "to_truth_std_m",
                        "from_truth_samples", "from_truth_mean_m", "from_truth_rms_m", "from_truth_max_m",
                        "from_truth_std_m", "hausdorff_m"})
    columns.push_back(c);
  for (double size : options.window_sizes) {
    const std::string s = size_label(size);
    columns.push_back("rugosity_windows_" + s + "m");
    columns.push_back("rugosity_mse_" + s + "m");
    columns.push_back("rugosity_xy_mse_" + s + "m");
    columns.push_back("truth_rugosity_mean_" + s + "m");
    columns.push_back("rugosity_site_windows_" + s + "m");
    columns.push_back("rugosity_site_mse_" + s + "m");
  }
  return columns;
}

namespace {

// The summary as (column, value) pairs in column order; NaN = missing.
struct Field {
  std::string text;  // for the text column
  double number = 0.0;
  bool is_text = false;
};

std::vector<Field> summary_fields(const EvaluationResult& result, bool icp_columns) {
  const double nan = std::nan("");
  std::vector<Field> f;
  auto num = [&](double v) { f.push_back({"", v, false}); };
  f.push_back({result.method, 0.0, true});
  num(static_cast<double>(result.input_points));
  num(result.reconstruction.spacing);
  num(result.reconstruction.trim_distance > 0.0 ? result.reconstruction.trim_distance : nan);
  num(result.reconstruction.depth > 0 ? static_cast<double>(result.reconstruction.depth) : nan);
  num(static_cast<double>(result.recon_vertices));
  num(static_cast<double>(result.recon_faces));
  num(result.recon_area_m2);
  if (icp_columns && result.icp) {
    // About the truth's centroid (the ICP target's), not the world origin.
    const Eigen::Vector3d angles = detail::rpy(result.icp->local.linear());
    const Eigen::Vector3d t = result.icp->local.translation(), c = result.icp->centre;
    num(result.icp->converged ? 1.0 : 0.0);
    num(result.icp->fitness_m2);
    num(t.x()), num(t.y()), num(t.z());
    num(angles.x()), num(angles.y()), num(angles.z());
    num(c.x()), num(c.y()), num(c.z());
  } else if (icp_columns) {
    for (int i = 0; i < 11; ++i) num(nan);
  }
  for (const DistanceStats* s : {&result.to_truth, &result.from_truth}) {
    num(static_cast<double>(s->samples));
    num(s->mean), num(s->rms), num(s->max), num(s->stddev);
  }
  num(result.hausdorff);
  for (const auto& r : result.rugosity) {
    num(static_cast<double>(r.windows));
    num(r.mse), num(r.xy_mse), num(r.truth_mean);
    num(static_cast<double>(r.site_windows)), num(r.site_mse);
  }
  return f;
}

std::string json_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out;
}

}  // namespace

void write_summary_csv(std::ostream& out, const EvaluationResult& result, const EvaluationOptions& options,
                       bool header) {
  const auto columns = summary_columns(options);
  if (header) {
    for (std::size_t i = 0; i < columns.size(); ++i) out << (i ? "," : "") << columns[i];
    out << '\n';
  }
  const auto fields = summary_fields(result, options.icp);
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i) out << ',';
    if (fields[i].is_text)
      out << fields[i].text;
    else if (std::isfinite(fields[i].number))
      out << io::format_short(fields[i].number);
  }
  out << '\n';
}

void write_summary_json(std::ostream& out, const EvaluationResult& result, const EvaluationOptions& options) {
  const auto columns = summary_columns(options);
  const auto fields = summary_fields(result, options.icp);
  out << "{";
  for (std::size_t i = 0; i < fields.size(); ++i) {
    out << (i ? ", " : "") << '"' << columns[i] << "\": ";
    if (fields[i].is_text)
      out << '"' << json_escape(fields[i].text) << '"';
    else if (std::isfinite(fields[i].number))
      out << io::format_short(fields[i].number);
    else
      out << "null";
  }
  out << "}\n";
}

void write_distances_csv(std::ostream& out, const EvaluationResult& result) {
  io::CsvWriter csv(out, {"direction", "x_m", "y_m", "z_m", "distance_m"});
  for (const auto& s : result.samples) {
    csv << (s.from_reconstruction ? "to_truth" : "from_truth") << s.point.x() << s.point.y() << s.point.z()
        << s.distance;
    csv.end_row();
  }
}

WindowsCsv::WindowsCsv(std::ostream& out)
    : csv_(std::make_unique<io::CsvWriter>(
          out,
          std::vector<std::string>{"size_m", "column", "row", "x_m", "y_m", "recon_surface_area_m2",
                                   "recon_coverage", "recon_rugosity", "recon_xy_rugosity", "truth_surface_area_m2",
                                   "truth_coverage", "truth_rugosity", "truth_xy_rugosity"},
          io::Digits::short15)) {}

WindowsCsv::~WindowsCsv() = default;

void WindowsCsv::add(const WindowPair& w) {
  io::CsvWriter& csv = *csv_;
  csv << w.truth.size << w.truth.column << w.truth.row << w.truth.center.x() << w.truth.center.y()
      << w.estimate.surface_area << w.estimate.coverage << w.estimate.rugosity << w.estimate.xy_rugosity
      << w.truth.surface_area << w.truth.coverage << w.truth.rugosity << w.truth.xy_rugosity;
  csv.end_row();
}

void write_windows_csv(std::ostream& out, const EvaluationResult& result) {
  WindowsCsv csv(out);
  for (const auto& w : result.windows) csv.add(w);
}

}  // namespace auvsurvey::eval
