#pragma once
// Distances between two surfaces: dense, seeded, area-weighted samples on one
// mesh, each measured to the nearest point of the other mesh's triangles
// (exact point-to-triangle distance through CGAL's AABB tree), and rigid
// alignment of one surface onto another (PCL IterativeClosestPoint).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "auvsurvey/io/mesh.hpp"

namespace auvsurvey::eval {

// `count` points uniformly distributed over the mesh's area. The random
// numbers are turned into samples by our own arithmetic (not std::
// distributions, whose algorithms differ between standard libraries), so a
// seed gives the same samples everywhere.
// With `normals`, also the unit normal of the face each sample lies on.
std::vector<Eigen::Vector3d> sample_surface(const io::TriangleMesh& mesh, std::size_t count, std::mt19937_64& rng,
                                            std::vector<Eigen::Vector3d>* normals = nullptr);

// Exact distances to a mesh's triangles.
class SurfaceDistance {
 public:
  explicit SurfaceDistance(const io::TriangleMesh& mesh);  // validates the mesh
  // Computed about `origin` instead of the mesh's first vertex (a part of a
  // mesh measures as the whole does about the whole's first vertex).
  SurfaceDistance(const io::TriangleMesh& mesh, const Eigen::Vector3d& origin);
  ~SurfaceDistance();
  SurfaceDistance(SurfaceDistance&&) noexcept;
  SurfaceDistance& operator=(SurfaceDistance&&) noexcept;

  double distance(const Eigen::Vector3d& point) const;
  Eigen::Vector3d closest_point(const Eigen::Vector3d& point) const;
  std::vector<double> distances(const std::vector<Eigen::Vector3d>& points) const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

struct DistanceStats {
  std::size_t samples = 0;
  double mean = 0.0, rms = 0.0, max = 0.0, stddev = 0.0;  // metres; stddev is the population one
};
DistanceStats summarize(const std::vector<double>& distances);

struct IcpOptions {
  double max_correspondence_distance = 1.0;  // metres
  int iterations = 50;
  std::size_t max_points = 50000;  // samples of each surface used
};

struct IcpResult {
  Eigen::Isometry3d transform = Eigen::Isometry3d::Identity();  // world: source -> target
  // The same motion about the target's centroid: transform = T(centre) local
  // T(-centre). Its translation is what moved, wherever the data lie; the world
  // transform's is not (a rotation of 1e-5 rad about a world origin 8,700 km
  // away is 87 m of translation).
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
  // PCL's fitness score after alignment: the mean squared distance from each
  // source point to its nearest target point within the correspondence
  // distance. Its floor is set by the target's sample spacing, not the fit.
  double fitness_m2 = 0.0;
  bool converged = false;
};

// Aligns `source` onto `target` (both world points; recentred inside so the
// float arithmetic of PCL keeps millimetres for georeferenced data). With
// target normals (one per target point) the error is point-to-plane (PCL
// IterativeClosestPointWithNormals), which does not pull toward the discrete
// samples as point-to-point does; without, point-to-point.
// Throws Error when either set has fewer than 3 points or no 2D spread.
IcpResult align_icp(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
                    const IcpOptions& options, const std::vector<Eigen::Vector3d>& target_normals = {});

io::TriangleMesh transformed(const io::TriangleMesh& mesh, const Eigen::Isometry3d& transform);

}  // namespace auvsurvey::eval
