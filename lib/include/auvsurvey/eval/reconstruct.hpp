#pragma once
// Surface reconstruction of a survey: occupied voxel centres (or a cloud) to a
// triangle mesh, either by Poisson surface reconstruction (Kazhdan et al.
// 2006, as the paper does) or by a height-field triangulation of the top
// surface, which is exact for 2.5D seafloor and far faster.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/io/mesh.hpp"

namespace auvsurvey::eval {

enum class ReconstructionMethod { poisson, heightfield };
enum class PoissonEngine { pcl, cgal };

ReconstructionMethod parse_reconstruction_method(const std::string& text);  // "poisson", "heightfield"
PoissonEngine parse_poisson_engine(const std::string& text);                // "pcl", "cgal"
const char* method_name(ReconstructionMethod method);
const char* engine_name(PoissonEngine engine);

struct ReconstructionOptions {
  ReconstructionMethod method = ReconstructionMethod::heightfield;  // defaults::kReconstructionName
  PoissonEngine engine = PoissonEngine::pcl;
  // Octree depth of PCL's Poisson (CGAL's refines to the point spacing
  // instead); <= 0: the depth whose finest cell is just below the point
  // spacing over the points' extent (clamped to 6..12).
  int depth = 0;
  // Neighbours used to estimate each normal (PCL NormalEstimation).
  int normal_neighbours = 16;
  // Faces with a corner farther than this from every input point are removed
  // (the closing bubble and the surface Poisson invents over holes); metres,
  // <= 0: 2.5 x the point spacing.
  double trim_distance = -1.0;
  // Height-field cell; metres, <= 0: the point spacing.
  double cell = -1.0;
};

struct Reconstruction {
  io::TriangleMesh mesh;
  int depth = 0;               // PCL Poisson depth used (0 otherwise)
  double spacing = 0.0;        // point spacing used (map resolution or median neighbour distance)
  double trim_distance = 0.0;  // as applied
  std::size_t untrimmed_faces = 0;
};

// Unit normals for every point, from a plane fit to its neighbours (PCL
// NormalEstimation), each turned to point up (+z, toward a vehicle above).
std::vector<Eigen::Vector3d> estimate_normals(const std::vector<Eigen::Vector3d>& points, int neighbours);

// `spacing` is the sampling distance of the points (the map resolution for
// voxel centres); <= 0 estimates it. Coordinates are recentred before
// Poisson so that georeferenced input keeps its precision. Throws Error on
// degenerate input (see validate_points) or when Poisson yields nothing.
Reconstruction reconstruct_surface(const std::vector<Eigen::Vector3d>& points, double spacing,
                                   const ReconstructionOptions& options, const ProgressFn& progress = {});

// The automatic depth for points spanning `extent` metres at `spacing`.
int automatic_depth(double extent, double spacing);

// Where PCL's Poisson solve runs. PCL's solver keeps its state in statics,
// so a process runs one solve at a time: `shared` runs it here when no other
// is in flight and in a worker process (auvsurvey-poisson, installed in
// libexec/auvsurvey/) when one is, or waits its turn when no worker can start;
// `worker` always uses the worker (for tests). The mesh is the same bytes
// either way.
enum class PoissonProcess { shared, worker };

// The untrimmed Poisson surfaces, for callers that compare the engines.
// Points are used as given (callers recentre).
io::TriangleMesh poisson_pcl(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                             int depth, PoissonProcess where = PoissonProcess::shared);
io::TriangleMesh poisson_cgal(const std::vector<Eigen::Vector3d>& points,
                              const std::vector<Eigen::Vector3d>& normals, double spacing);

// The top surface of the points on an XY grid of `cell` metres: the highest
// point of each cell, cells joined into two triangles when all four corners
// have data and one when three have.
io::TriangleMesh heightfield_surface(const std::vector<Eigen::Vector3d>& points, double cell);

// Removes faces with a corner farther than `distance` from every point of
// `points`, then unused vertices.
io::TriangleMesh trim_to_points(const io::TriangleMesh& mesh, const std::vector<Eigen::Vector3d>& points,
                                double distance);

}  // namespace auvsurvey::eval
