#pragma once
// Ray casting against a terrain mesh too large to hold in one scene (issue
// 28): the mesh file is read once, its triangles sorted into square chunks of
// the XY plane (a triangle goes to every chunk its bounding box meets) and
// spilled to a temporary file; a chunk's Embree scene is built when a ray
// first reaches it and dropped when more than `cached_chunks` are held. A
// ray visits the chunks its XY path crosses, nearest first, and stops once
// the nearest hit found lies before the next chunk. Every chunk is recentred
// on the whole mesh's centre, so a triangle's float coordinates, and the hit
// Embree reports on it, are those of one Raycaster over the whole mesh, and
// with Raycaster's tie rule (among triangles at the same float distance, the
// lowest face index) the hits equal that scene's, bit for bit.
//
// Memory: the chunks held, and while the file is read, a few megabytes of
// vertex blocks and chunk buffers. A binary little-endian PLY whose face
// element is one list of vertex indices (what terrain-make writes) streams;
// any other mesh read_mesh reads is read whole first.

#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "auvsurvey/sim/raycaster.hpp"

namespace auvsurvey::sim {

struct TiledRaycasterOptions {
  // Edge of a chunk, metres; 0: chosen so that a chunk holds about
  // `chunk_faces` triangles (at most 65536 chunks).
  double chunk_edge = 0.0;
  std::size_t chunk_faces = std::size_t{1} << 17;
  // Scenes held at once; a chunk dropped is built again when a ray comes back.
  // 0: as many as `cache_bytes` holds at the mesh's mean triangles a chunk
  // (about 110 bytes a triangle: Embree's tree and the double copies), at
  // least 16. A survey's lines come back to a chunk a line or two later: a
  // cache smaller than the chunks of the lines between rebuilds every chunk
  // on every line (1476 builds of 169 chunks on a 316 m Zamboni, 16 held).
  std::size_t cached_chunks = 0;
  std::size_t cache_bytes = std::size_t{2} << 30;
  // Folder of the temporary face lists (default: TMPDIR, else /tmp).
  std::string spill_dir;
};

class TiledRaycaster : public RayTracer {
 public:
  // Error (naming the file) on an unreadable or malformed mesh, as read_mesh.
  explicit TiledRaycaster(const std::string& mesh_path, const TiledRaycasterOptions& options = {});
  // A mesh in memory (tests; small meshes): the same chunks.
  explicit TiledRaycaster(const io::TriangleMesh& mesh, const TiledRaycasterOptions& options = {});
  ~TiledRaycaster() override;
  TiledRaycaster(const TiledRaycaster&) = delete;
  TiledRaycaster& operator=(const TiledRaycaster&) = delete;

  std::optional<Hit> cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double max_range) const;
  std::vector<std::optional<Hit>> cast_many(const std::vector<Eigen::Vector3d>& origins,
                                            const std::vector<Eigen::Vector3d>& directions,
                                            double max_range) const override;

  double chunk_edge() const;
  std::size_t chunk_count() const;    // chunks holding at least one triangle
  std::size_t chunks_built() const;   // scene builds so far (a rebuilt chunk counts again)
  std::size_t face_count() const;
  // The box of the mesh's vertices (zero for a mesh without one).
  void bounds(Eigen::Vector3d& lo, Eigen::Vector3d& hi) const;
  bool streamed() const;              // the file was read in one pass, never whole

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace auvsurvey::sim
