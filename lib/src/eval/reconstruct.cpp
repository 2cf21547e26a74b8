#include "auvsurvey/eval/reconstruct.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/stage_error.hpp"
#include "auvsurvey/eval/geometry.hpp"
#include "heightfield.hpp"

namespace auvsurvey::eval {

ReconstructionMethod parse_reconstruction_method(const std::string& text) {
  if (text == "poisson") return ReconstructionMethod::poisson;
  if (text == "heightfield") return ReconstructionMethod::heightfield;
  throw UsageError("unknown reconstruction method '" + text + "' (poisson, heightfield)");
}

PoissonEngine parse_poisson_engine(const std::string& text) {
  if (text == "pcl") return PoissonEngine::pcl;
  if (text == "cgal") return PoissonEngine::cgal;
  throw UsageError("unknown Poisson engine '" + text + "' (pcl, cgal)");
}

const char* method_name(ReconstructionMethod method) {
  return method == ReconstructionMethod::poisson ? "poisson" : "heightfield";
}
const char* engine_name(PoissonEngine engine) { return engine == PoissonEngine::pcl ? "pcl" : "cgal"; }

namespace detail {

HeightfieldGrid heightfield_grid(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, double cell) {
  HeightfieldGrid grid;
  grid.lo = lo;
  grid.cell = cell;
  grid.nx = static_cast<long>(std::floor((hi.x() - lo.x()) / cell + 0.5)) + 1;
  grid.ny = static_cast<long>(std::floor((hi.y() - lo.y()) / cell + 0.5)) + 1;
  return grid;
}

HeightfieldPart heightfield_part(const std::vector<Eigen::Vector3d>& points, const HeightfieldGrid& grid, long i0,
                                 long i1, long j0, long j1) {
  HeightfieldPart part;
  if (i1 <= i0 || j1 <= j0) return part;
  const long nx = i1 - i0 + 1, ny = j1 - j0 + 1;  // grid points of the block
  const double none = -std::numeric_limits<double>::infinity();
  std::vector<double> top(static_cast<std::size_t>(nx * ny), none);
  for (const auto& p : points) {
    const long i = grid.column_of(p.x()), j = grid.row_of(p.y());
    if (i < i0 || i > i1 || j < j0 || j > j1) continue;
    double& z = top[static_cast<std::size_t>((j - j0) * nx + (i - i0))];
    z = std::max(z, p.z());
  }
  io::TriangleMesh& mesh = part.mesh;
  std::vector<int> vertex(static_cast<std::size_t>(nx * ny), -1);
  for (long j = 0; j < ny; ++j)
    for (long i = 0; i < nx; ++i)
      if (top[static_cast<std::size_t>(j * nx + i)] != none) {
        vertex[static_cast<std::size_t>(j * nx + i)] = static_cast<int>(mesh.vertices.size());
        mesh.vertices.emplace_back(grid.x(i0 + i), grid.y(j0 + j), top[static_cast<std::size_t>(j * nx + i)]);
        part.vertex_id.push_back(grid.id(i0 + i, j0 + j));
      }
  auto at = [&](long i, long j) { return vertex[static_cast<std::size_t>(j * nx + i)]; };
  for (long j = 0; j + 1 < ny; ++j)
    for (long i = 0; i + 1 < nx; ++i) {
      // Corners counter-clockwise seen from above.
      const int a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
      const int present = (a >= 0) + (b >= 0) + (c >= 0) + (d >= 0);
      if (present == 4) {
        // Split along the diagonal whose ends differ less in height: it
        // follows ridges and valleys instead of cutting across them.
        const double ac = std::abs(mesh.vertices[a].z() - mesh.vertices[c].z());
        const double bd = std::abs(mesh.vertices[b].z() - mesh.vertices[d].z());
        if (ac <= bd) {
          mesh.faces.emplace_back(a, b, c);
          mesh.faces.emplace_back(a, c, d);
        } else {
          mesh.faces.emplace_back(a, b, d);
          mesh.faces.emplace_back(b, c, d);
        }
      } else if (present == 3) {
        int corner[3], k = 0;
        for (int v : {a, b, c, d})
          if (v >= 0) corner[k++] = v;
        mesh.faces.emplace_back(corner[0], corner[1], corner[2]);
      }
      part.face_row.resize(mesh.faces.size(), j0 + j);
    }
  return part;
}

}  // namespace detail

io::TriangleMesh heightfield_surface(const std::vector<Eigen::Vector3d>& points, double cell) {
  if (!(cell > 0.0) || !std::isfinite(cell)) throw UsageError("the height-field cell must be a positive length");
  validate_points(points, "heightfield", 3, PointSpread::coplanar, 0.0);
  Eigen::Vector2d lo = points.front().head<2>(), hi = lo;
  for (const auto& p : points) {
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  const double nx_real = std::floor((hi.x() - lo.x()) / cell + 0.5) + 1.0;
  const double ny_real = std::floor((hi.y() - lo.y()) / cell + 0.5) + 1.0;
  if (nx_real * ny_real > static_cast<double>(std::size_t{1} << 28))
    throw Error("heightfield: " + std::to_string(static_cast<long long>(nx_real)) + " x " +
                std::to_string(static_cast<long long>(ny_real)) + " cells of " + std::to_string(cell) +
                " m is too many; use a larger --cell or a smaller --area");
  const detail::HeightfieldGrid grid = detail::heightfield_grid(lo, hi, cell);
  io::TriangleMesh mesh = detail::heightfield_part(points, grid, 0, grid.nx - 1, 0, grid.ny - 1).mesh;
  if (mesh.faces.empty())
    throw Error("heightfield: no two neighbouring cells of " + std::to_string(cell) +
                " m hold points; the points are too sparse for this cell");
  return mesh;
}

int automatic_depth(double extent, double spacing) {
  // PCL scales the octree's cube to 1.1 x the points' extent.
  const double cells = 1.1 * extent / spacing;
  const int depth = cells > 1.0 ? static_cast<int>(std::ceil(std::log2(cells))) : 1;
  return std::clamp(depth, 6, 12);
}

Reconstruction reconstruct_surface(const std::vector<Eigen::Vector3d>& points, double spacing,
                                   const ReconstructionOptions& options, const ProgressFn& progress) {
  const bool poisson = options.method == ReconstructionMethod::poisson;
  // Poisson solves for a volume's indicator function: points on one plane
  // leave it undetermined (and crash CGAL), so it needs points spanning 3D.
  validate_points(points, "reconstruction", poisson ? 4 : 3,
                  poisson ? PointSpread::volumetric : PointSpread::coplanar, 0.0);
  Reconstruction result;
  result.spacing = spacing > 0.0 ? spacing : median_spacing(points);
  if (!(result.spacing > 0.0)) throw StageError("reconstruction", "cannot estimate the point spacing");

  // Recentred for Poisson: its octree and PCL's float arithmetic lose
  // millimetres at UTM offsets. The height field is not: it does nothing but
  // pick heights and place grid points in doubles, and in world coordinates
  // a grid point does not depend on the mean of every point of the site, so
  // a map set's tiles give the whole site's faces bit for bit.
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> local;
  if (poisson) {
    for (const auto& p : points) origin += p - points.front();
    origin = points.front() + origin / static_cast<double>(points.size());
    local.reserve(points.size());
    for (const auto& p : points) local.push_back(p - origin);
  }

  io::TriangleMesh mesh;
  if (poisson) {
    report_progress(progress, "estimating normals", 0, 3);
    const auto normals = estimate_normals(local, options.normal_neighbours);
    report_progress(progress, "poisson reconstruction", 1, 3);
    if (options.engine == PoissonEngine::pcl) {
      Eigen::Vector3d lo = local.front(), hi = lo;
      for (const auto& p : local) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
      result.depth = options.depth > 0 ? options.depth : automatic_depth((hi - lo).maxCoeff(), result.spacing);
      mesh = poisson_pcl(local, normals, result.depth);
    } else {
      mesh = poisson_cgal(local, normals, result.spacing);
    }
    result.untrimmed_faces = mesh.faces.size();
    report_progress(progress, "trimming", 2, 3);
    result.trim_distance = options.trim_distance > 0.0 ? options.trim_distance : 2.5 * result.spacing;
    mesh = trim_to_points(mesh, local, result.trim_distance);
    report_progress(progress, "trimming", 3, 3);
  } else {
    mesh = heightfield_surface(points, options.cell > 0.0 ? options.cell : result.spacing);
    result.untrimmed_faces = mesh.faces.size();
  }
  mesh = compact_mesh(mesh);
  if (mesh.faces.empty())
    throw StageError("reconstruction", std::string(method_name(options.method)) +
                                      " produced no surface near the points (try a larger --trim-distance or --depth)");
  if (poisson)
    for (auto& v : mesh.vertices) v += origin;
  result.mesh = std::move(mesh);
  return result;
}

}  // namespace auvsurvey::eval
