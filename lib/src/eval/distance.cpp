#include "auvsurvey/eval/distance.hpp"

#include <algorithm>
#include <cmath>

#include "auvsurvey/eval/geometry.hpp"
#include "sampling.hpp"

namespace auvsurvey::eval {

using detail::canonical;

std::vector<Eigen::Vector3d> sample_surface(const io::TriangleMesh& mesh, std::size_t count, std::mt19937_64& rng,
                                            std::vector<Eigen::Vector3d>* normals) {
  validate_mesh(mesh, "mesh");
  std::vector<double> cumulative;
  cumulative.reserve(mesh.faces.size());
  double total = 0.0;
  for (const auto& f : mesh.faces) {
    total += triangle_area(mesh.vertices[f[0]], mesh.vertices[f[1]], mesh.vertices[f[2]]);
    cumulative.push_back(total);
  }
  std::vector<Eigen::Vector3d> samples;
  samples.reserve(count);
  if (normals) {
    normals->clear();
    normals->reserve(count);
  }
  for (std::size_t n = 0; n < count; ++n) {
    const double pick = canonical(rng) * total;
    auto it = std::upper_bound(cumulative.begin(), cumulative.end(), pick);
    if (it == cumulative.end()) --it;
    const auto& f = mesh.faces[static_cast<std::size_t>(it - cumulative.begin())];
    // Uniform in the triangle (Osada et al. 2002): the square root undoes the
    // crowding toward the first corner.
    const double s = std::sqrt(canonical(rng)), t = canonical(rng);
    samples.push_back(detail::point_in_triangle(mesh.vertices[f[0]], mesh.vertices[f[1]], mesh.vertices[f[2]], s, t));
    if (normals)
      normals->push_back((mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]).normalized());
  }
  return samples;
}

DistanceStats summarize(const std::vector<double>& distances) {
  DistanceStats stats;
  stats.samples = distances.size();
  if (distances.empty()) {
    stats.mean = stats.rms = stats.max = stats.stddev = std::nan("");
    return stats;
  }
  double sum = 0.0, squares = 0.0;
  for (double d : distances) {
    sum += d;
    squares += d * d;
    stats.max = std::max(stats.max, d);
  }
  const double n = static_cast<double>(distances.size());
  stats.mean = sum / n;
  stats.rms = std::sqrt(squares / n);
  double deviation = 0.0;  // two passes: squares / n - mean^2 cancels badly for tight errors
  for (double d : distances) deviation += (d - stats.mean) * (d - stats.mean);
  stats.stddev = std::sqrt(deviation / n);
  return stats;
}

io::TriangleMesh transformed(const io::TriangleMesh& mesh, const Eigen::Isometry3d& transform) {
  io::TriangleMesh out = mesh;
  for (auto& v : out.vertices) v = transform * v;
  return out;
}

}  // namespace auvsurvey::eval
