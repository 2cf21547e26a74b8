#include <cmath>

#include "auvsurvey/eval/geometry.hpp"
#include "polygon.hpp"

namespace auvsurvey::eval {

io::TriangleMesh clip_mesh(const io::TriangleMesh& mesh, const Area& area) {
  io::TriangleMesh out;
  const bool coloured = mesh.colors.size() == mesh.vertices.size();
  std::vector<int> kept(mesh.vertices.size(), -1);  // index in `out` of a vertex kept as it is
  auto keep = [&](int v) {
    if (kept[static_cast<std::size_t>(v)] < 0) {
      kept[static_cast<std::size_t>(v)] = static_cast<int>(out.vertices.size());
      out.vertices.push_back(mesh.vertices[static_cast<std::size_t>(v)]);
      if (coloured) out.colors.push_back(mesh.colors[static_cast<std::size_t>(v)]);
    }
    return kept[static_cast<std::size_t>(v)];
  };
  for (const auto& f : mesh.faces) {
    int inside = 0;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d& p = mesh.vertices[static_cast<std::size_t>(f[k])];
      inside += area.contains(p.x(), p.y());
    }
    if (inside == 3) {  // whole: shared vertices stay shared
      out.faces.emplace_back(keep(f[0]), keep(f[1]), keep(f[2]));
      continue;
    }
    detail::Polygon triangle;
    triangle.size = 3;
    for (int k = 0; k < 3; ++k) triangle.corners[k] = mesh.vertices[static_cast<std::size_t>(f[k])];
    const detail::Polygon piece = detail::clip_to_box(triangle, area.min.x(), area.min.y(), area.max.x(), area.max.y());
    if (piece.size < 3) continue;
    // Cut corners are new vertices (a colour from the nearest original corner
    // would be a guess: cut pieces take the first corner's).
    const int first = static_cast<int>(out.vertices.size());
    for (int k = 0; k < piece.size; ++k) {
      out.vertices.push_back(piece.corners[k]);
      if (coloured) out.colors.push_back(mesh.colors[static_cast<std::size_t>(f[0])]);
    }
    for (int k = 1; k + 1 < piece.size; ++k) out.faces.emplace_back(first, first + k, first + k + 1);
  }
  return compact_mesh(out);
}

}  // namespace auvsurvey::eval
