#pragma once
// The paper's evaluation of a survey (section IV): reconstruct the surface the
// map (or a cloud) holds, align it onto the ground truth by ICP, and measure
// the mesh error in both directions and the multi-scale rugosity error.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/eval/distance.hpp"
#include "auvsurvey/eval/geometry.hpp"
#include "auvsurvey/eval/reconstruct.hpp"
#include "auvsurvey/eval/rugosity.hpp"
#include "auvsurvey/io/mesh.hpp"
#include "auvsurvey/io/polygon.hpp"
#include "auvsurvey/map/map_set.hpp"
#include "auvsurvey/metrics/rugosity.hpp"

namespace auvsurvey::terrain {
class DemTruth;
}

namespace auvsurvey::io {
class CsvWriter;
}

namespace auvsurvey::eval {

struct WindowPair {
  WindowRugosity estimate, truth;
};

struct EvaluationOptions {
  std::optional<Area> area;  // survey area; default: the ground truth's XY bounds
  // A survey polygon inside the area: the distances count the samples inside
  // it, and the rugosity the windows that lie inside it (centre and corners).
  std::shared_ptr<const io::PolygonArea> polygon;
  ReconstructionOptions reconstruction;
  bool icp = true;
  IcpOptions icp_options;
  std::size_t samples = 200000;  // per direction
  std::uint64_t seed = 1;
  // Ground-truth samples count only where the survey put points (XY cells of
  // the spacing holding an input point, grown by one cell).
  bool observed_only = false;
  // Score the reconstruction's whole mesh. By default the (aligned) mesh is
  // clipped to the area before the distances, so that surface built past the
  // truth's edge, which has no truth to meet, is not scored against it.
  bool whole_mesh = false;
  std::vector<double> window_sizes = {0.5, 1.0, 2.0, 4.0};
  double min_coverage = 0.95;
  // The most windows of one size held at once: the one map's whole grid, a
  // map set's band of tiles (the windows centred in a row of tiles across the
  // site). Error past it. Lowered by tests only.
  std::size_t max_windows = kMaxWindows;
  bool keep_samples = false;  // fill EvaluationResult::samples
  bool keep_windows = false;  // fill EvaluationResult::windows
  // With keep_windows, each window pair is handed here instead of kept, in
  // the order EvaluationResult::windows would hold them (size by size, each
  // grid row-major): a map set's evaluation then holds its windows a row of
  // tiles at a time, those of the second and later sizes spilled to a
  // temporary file until the first size's are all handed on.
  std::function<void(const WindowPair&)> window_sink;
};

struct SampleDistance {
  bool from_reconstruction = true;  // direction: reconstruction -> truth, or truth -> reconstruction
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  double distance = 0.0;
};

struct StageTimes {
  double reconstruct_s = 0.0, icp_s = 0.0, distance_s = 0.0, rugosity_s = 0.0;
};

// True when the window lies inside the polygon: its centre and corners.
bool window_inside(const io::PolygonArea& polygon, const WindowRugosity& window);

struct EvaluationResult {
  std::string method;  // "poisson-pcl", "poisson-cgal", "heightfield" or "mesh" (a given mesh)
  std::size_t input_points = 0;
  // Mesh after ICP and clipping (world coordinates). Empty after
  // evaluate_map_set, which never holds it whole: the recon_* fields below
  // describe the mesh either way.
  Reconstruction reconstruction;
  std::size_t recon_vertices = 0, recon_faces = 0;
  double recon_area_m2 = 0.0;
  std::optional<IcpResult> icp;   // nullopt with icp off
  DistanceStats to_truth;         // reconstruction samples -> ground truth
  DistanceStats from_truth;       // ground-truth samples -> reconstruction
  double hausdorff = 0.0;         // max of both maxima, metres
  double outside_area_m2 = 0.0;   // reconstruction clipped away outside the area (0 with whole_mesh)
  std::size_t far_points = 0;     // survey points beyond near_box(), left out (evaluate() only)
  std::vector<RugosityComparison> rugosity;
  std::vector<SampleDistance> samples;
  std::vector<WindowPair> windows;
  StageTimes times;  // wall clock; never written to the tables (they must be reproducible)
};

// Where survey points count (mesh-eval(1), "Far points"): the box of the
// area's XY and the truth's heights, grown on every side by the largest of the
// area's width, its depth and the truth's height range. A point beyond it
// cannot be the surface the truth describes, and one such point (a glitch at
// 1e5 m) stretches the Poisson octree or the height field over the whole span:
// minutes and gigabytes for a surface that is then too coarse to keep.
struct NearBox {
  Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Zero();
  double margin = 0.0;
  // Non-finite points are not far: validation refuses them by name.
  bool excludes(const Eigen::Vector3d& p) const {
    return p.allFinite() && ((p.array() < min.array()).any() || (p.array() > max.array()).any());
  }
};
NearBox near_box(const io::TriangleMesh& truth, const Area& area);
// The same from the truth's lowest and highest heights.
NearBox near_box(double z_min, double z_max, const Area& area);

// `points` are world points of the surface (voxel centres or a cloud);
// `spacing` as for reconstruct_surface. Points outside near_box() are left
// out with a warning (core/warning.hpp) and counted in `far_points`.
EvaluationResult evaluate(const std::vector<Eigen::Vector3d>& points, double spacing, const io::TriangleMesh& truth,
                          const EvaluationOptions& options, const ProgressFn& progress = {});

// Whether evaluate_map_set evaluates with these options tile by tile: with
// the height-field reconstruction. Poisson solves over the whole site at once.
bool tile_local(const EvaluationOptions& options);

// evaluate() of the surface_points that the set's one map would give
// (surface_points(set, options.area, top, occupied_probability), at the
// set's resolution), tile by tile: the same result, field for field and bit
// for bit (mesh-eval(1), "Map sets"), with the reconstruction never held
// whole. Each tile's block of the height field is built with the margin its
// windows and distances need, from the points of the tiles it reaches. ICP
// aligns from the one map's own samples (at most icp_options.max_points,
// drawn from the tiles' faces as from the whole mesh), and its transform
// moves each block. The ground truth is held whole. With `mesh_out`, the
// reconstruction is written there as io::write_ply writes the one map's.
// Throws UsageError unless tile_local(options).
EvaluationResult evaluate_map_set(const map::MapSet& set, metrics::TopSurface top, double occupied_probability,
                                  const io::TriangleMesh& truth, const EvaluationOptions& options,
                                  const std::string& mesh_out = {}, const ProgressFn& progress = {});

// The same with a DEM truth read a window at a time (terrain::DemTruth):
// the faces of a tile and its margin, never the whole DEM, and the same
// result as import_truth_surface's whole mesh gives.
EvaluationResult evaluate_map_set(const map::MapSet& set, metrics::TopSurface top, double occupied_probability,
                                  terrain::DemTruth& truth, const EvaluationOptions& options,
                                  const std::string& mesh_out = {}, const ProgressFn& progress = {});

// Evaluates a given mesh instead of a reconstruction (mesh against mesh).
EvaluationResult evaluate_mesh(const io::TriangleMesh& estimate, const io::TriangleMesh& truth,
                               const EvaluationOptions& options, const ProgressFn& progress = {});

// The summary table (see auvsurvey-formats(5), "Evaluation tables").
std::vector<std::string> summary_columns(const EvaluationOptions& options);
void write_summary_csv(std::ostream& out, const EvaluationResult& result, const EvaluationOptions& options,
                       bool header);
void write_summary_json(std::ostream& out, const EvaluationResult& result, const EvaluationOptions& options);
void write_distances_csv(std::ostream& out, const EvaluationResult& result);
void write_windows_csv(std::ostream& out, const EvaluationResult& result);
// The same table a row at a time: the pairs of EvaluationResult::windows
// handed to add() in turn (through EvaluationOptions::window_sink) give
// write_windows_csv's bytes.
class WindowsCsv {
 public:
  explicit WindowsCsv(std::ostream& out);
  ~WindowsCsv();
  WindowsCsv(const WindowsCsv&) = delete;
  WindowsCsv& operator=(const WindowsCsv&) = delete;
  void add(const WindowPair& window);

 private:
  std::unique_ptr<io::CsvWriter> csv_;
};

// "0p5" for 0.5, "2" for 2: a window size as it appears in column names.
std::string size_label(double metres);

}  // namespace auvsurvey::eval
