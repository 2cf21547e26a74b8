#pragma once
// Ray casting against a terrain mesh with Embree 3 (the standard CPU ray
// tracer), for the multibeam simulator and the camera renderer.

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <vector>

#include "auvsurvey/io/mesh.hpp"

namespace auvsurvey::sim {

struct Hit {
  double distance = 0.0;    // along the (normalised) direction, metres
  Eigen::Vector3d point;    // world
  Eigen::Vector3d normal;   // unit geometric normal, facing the ray origin
  int face = -1;
  // Embree's float distance, before the refinement against the face's plane:
  // what orders a ray's candidate faces (TiledRaycaster compares its chunks'
  // hits by it, as one scene does).
  float traced_distance = 0.0f;
};

// What the multibeam simulator casts its rays against: one scene of the whole
// mesh (Raycaster) or a mesh file cut into chunks built as rays reach them
// (TiledRaycaster, sim/tiled_raycaster.hpp).
class RayTracer {
 public:
  virtual ~RayTracer() = default;
  // Many rays at once; results in input order. One origin may serve every
  // direction (origins.size() == 1). Rays are traced one by one in order, so
  // the result never depends on threads.
  // Throws Error on a non-finite origin/direction or a zero direction; a ray
  // that meets nothing within max_range (<= 0: unlimited) gives nullopt.
  virtual std::vector<std::optional<Hit>> cast_many(const std::vector<Eigen::Vector3d>& origins,
                                                    const std::vector<Eigen::Vector3d>& directions,
                                                    double max_range) const = 0;
};

// A ray's hit is its nearest triangle; where several lie at the same float
// distance (a ray through a shared edge or vertex), the one of lowest face
// index, whatever the scene's BVH: the whole mesh's scene and a chunk's give
// the same hit, bit for bit (but for an axis-parallel ray along a plane of
// vertices, and where two sheets of a mesh cross: raycaster.cpp).
class Raycaster : public RayTracer {
 public:
  // Builds the scene once. Coordinates are recentred internally (Embree works
  // in float), so georeferenced meshes keep their precision: on the centre of
  // the mesh's bounding box, or on `centre` (a chunk of a larger mesh takes
  // the whole mesh's, so that its float coordinates are the whole scene's).
  explicit Raycaster(const io::TriangleMesh& mesh);
  Raycaster(const io::TriangleMesh& mesh, const Eigen::Vector3d& centre);
  ~Raycaster() override;
  Raycaster(const Raycaster&) = delete;
  Raycaster& operator=(const Raycaster&) = delete;

  std::optional<Hit> cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double max_range) const;
  std::vector<std::optional<Hit>> cast_many(const std::vector<Eigen::Vector3d>& origins,
                                            const std::vector<Eigen::Vector3d>& directions,
                                            double max_range) const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace auvsurvey::sim
