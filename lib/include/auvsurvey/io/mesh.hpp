#pragma once
// Triangle meshes: PLY (ascii and binary), OBJ and OFF in, PLY out.
// Readers validate before use: CGAL's PLY reader in 5.5 overflows on a face
// index past the vertex count, so every index, count and coordinate is checked
// here and a bad file is an Error, never a crash.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace auvsurvey::io {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;  // world metres, z up
  std::vector<Eigen::Vector3i> faces;     // counter-clockwise seen from outside / above
  // Optional per-vertex colour, packed 0x00RRGGBB; empty or one per vertex.
  std::vector<std::uint32_t> colors;
};

// By content (PLY magic "ply", OFF magic "OFF") or, for OBJ, by extension.
// Polygons with more than three corners are fanned into triangles.
TriangleMesh read_mesh(const std::string& path);
// Binary little-endian PLY with double vertices; atomic.
void write_ply(const std::string& path, const TriangleMesh& mesh, bool ascii = false);

class AtomicOutput;
// The binary PLY write_ply makes of an uncoloured mesh, byte for byte,
// written vertex by vertex and then face by face, for a mesh never held
// whole: the counts are given first (the header holds them), every vertex
// comes before the first face, and commit() checks that the counts were met
// (atomic, as write_ply). More vertices than a 32-bit index addresses, a
// non-finite vertex and an index out of range are Errors.
class PlyStreamWriter {
 public:
  PlyStreamWriter(const std::string& path, std::uint64_t vertices, std::uint64_t faces);
  ~PlyStreamWriter();
  PlyStreamWriter(const PlyStreamWriter&) = delete;
  PlyStreamWriter& operator=(const PlyStreamWriter&) = delete;
  void add_vertex(double x, double y, double z);
  void add_face(std::int64_t a, std::int64_t b, std::int64_t c);
  void commit();

 private:
  void put(const void* p, std::size_t size);
  void flush();
  std::unique_ptr<AtomicOutput> out_;
  std::uint64_t vertices_, faces_, vertices_written_ = 0, faces_written_ = 0;
  std::string buffer_;
};

// Surface area and bounding box helpers shared by terrain, sim and eval.
double surface_area(const TriangleMesh& mesh);
void bounding_box(const TriangleMesh& mesh, Eigen::Vector3d& min, Eigen::Vector3d& max);

}  // namespace auvsurvey::io
