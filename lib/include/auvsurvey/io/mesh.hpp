#pragma once
// Triangle meshes: PLY (ascii and binary), OBJ and OFF in, PLY out.
// Readers validate before use: CGAL's PLY reader in 5.5 overflows on a face
// index past the vertex count, so every index, count and coordinate is checked
// here and a bad file is an Error, never a crash.

#include <Eigen/Core>
#include <cstdint>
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

// Surface area and bounding box helpers shared by terrain, sim and eval.
double surface_area(const TriangleMesh& mesh);
void bounding_box(const TriangleMesh& mesh, Eigen::Vector3d& min, Eigen::Vector3d& max);

}  // namespace auvsurvey::io
