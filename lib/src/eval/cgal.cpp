// Everything of this stage that needs CGAL, in one translation unit: its
// headers take long to compile.
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Random.h>
#include <CGAL/poisson_surface_reconstruction.h>

#include <CGAL/exceptions.h>

#include <mutex>
#include <utility>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/stage_error.hpp"
#include "auvsurvey/eval/distance.hpp"
#include "auvsurvey/eval/geometry.hpp"
#include "auvsurvey/eval/reconstruct.hpp"

namespace auvsurvey::eval {

namespace {
using DistanceKernel = CGAL::Simple_cartesian<double>;
using Triangle = DistanceKernel::Triangle_3;
using TriangleIterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<DistanceKernel, TriangleIterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<DistanceKernel, Primitive>>;

DistanceKernel::Point_3 to_cgal(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }
}  // namespace

class SurfaceDistance::Impl {
 public:
  Impl(const io::TriangleMesh& mesh, const Eigen::Vector3d* origin) {
    validate_mesh(mesh, "mesh");
    // Distances are computed about the mesh's first vertex: for UTM
    // coordinates the squared distances would otherwise lose millimetres.
    origin_ = origin ? *origin : mesh.vertices[mesh.faces.front()[0]];
    triangles_.reserve(mesh.faces.size());
    for (const auto& f : mesh.faces) {
      const Eigen::Vector3d a = mesh.vertices[f[0]] - origin_, b = mesh.vertices[f[1]] - origin_,
                            c = mesh.vertices[f[2]] - origin_;
      if (!(triangle_area(a, b, c) > 0.0)) continue;  // CGAL's closest-point query asserts on them
      triangles_.emplace_back(to_cgal(a), to_cgal(b), to_cgal(c));
    }
    tree_.insert(triangles_.begin(), triangles_.end());
    tree_.build();
    tree_.accelerate_distance_queries();
  }

  Eigen::Vector3d closest(const Eigen::Vector3d& point) const {
    const auto p = tree_.closest_point(to_cgal(point - origin_));
    return Eigen::Vector3d(p.x(), p.y(), p.z()) + origin_;
  }
  double distance(const Eigen::Vector3d& point) const {
    return std::sqrt(CGAL::to_double(tree_.squared_distance(to_cgal(point - origin_))));
  }

 private:
  Eigen::Vector3d origin_;
  std::vector<Triangle> triangles_;
  Tree tree_;
};

SurfaceDistance::SurfaceDistance(const io::TriangleMesh& mesh) : impl_(std::make_unique<Impl>(mesh, nullptr)) {}
SurfaceDistance::SurfaceDistance(const io::TriangleMesh& mesh, const Eigen::Vector3d& origin)
    : impl_(std::make_unique<Impl>(mesh, &origin)) {}
SurfaceDistance::~SurfaceDistance() = default;
SurfaceDistance::SurfaceDistance(SurfaceDistance&&) noexcept = default;
SurfaceDistance& SurfaceDistance::operator=(SurfaceDistance&&) noexcept = default;
double SurfaceDistance::distance(const Eigen::Vector3d& point) const { return impl_->distance(point); }
Eigen::Vector3d SurfaceDistance::closest_point(const Eigen::Vector3d& point) const { return impl_->closest(point); }
std::vector<double> SurfaceDistance::distances(const std::vector<Eigen::Vector3d>& points) const {
  std::vector<double> out;
  out.reserve(points.size());
  for (const auto& p : points) out.push_back(impl_->distance(p));
  return out;
}

io::TriangleMesh poisson_cgal(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                              double spacing) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Point = Kernel::Point_3;
  using Vector = Kernel::Vector_3;
  using PointWithNormal = std::pair<Point, Vector>;
  if (points.size() != normals.size()) throw Error("poisson: one normal per point is needed");
  // CGAL 5.5 dereferences an empty Delaunay triangulation on fewer than four
  // points in general position and crashes; refuse them first.
  validate_points(points, "poisson", 4, PointSpread::volumetric, 1e-9 * (1.0 + spacing));
  std::vector<PointWithNormal> input;
  input.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    input.emplace_back(Point(points[i].x(), points[i].y(), points[i].z()),
                       Vector(normals[i].x(), normals[i].y(), normals[i].z()));
  CGAL::Surface_mesh<Point> surface;
  bool ok = false;
  // One solve at a time in a process, because of the reseeding below.
  static std::mutex solving;
  const std::lock_guard<std::mutex> one_at_a_time(solving);
  // The Delaunay insertion shuffles its points with CGAL's default random
  // generator, which seeds itself from the clock: reseed it so that the same
  // points give the same mesh in every run (mesh-eval promises identical bytes).
  CGAL::get_default_random() = CGAL::Random(0);
  try {
    ok = CGAL::poisson_surface_reconstruction_delaunay(
        input.begin(), input.end(), CGAL::First_of_pair_property_map<PointWithNormal>(),
        CGAL::Second_of_pair_property_map<PointWithNormal>(), surface, spacing);
  } catch (const CGAL::Failure_exception& e) {
    // Its what() spans several lines; a tool's error is one. On lattice
    // input (voxel centres) CGAL 5.5's surface mesher can meet one point
    // twice and fail an assertion; PCL's engine does not.
    std::string why = e.message().empty() ? e.expression() : e.message();
    for (char& c : why)
      if (c == '\n') c = ' ';
    while (!why.empty() && why.back() == ' ') why.pop_back();
    throw StageError("poisson", "CGAL's Poisson reconstruction failed: " + why + "; try --poisson pcl");
  }
  if (!ok) throw StageError("poisson", "CGAL's Poisson reconstruction failed (solver or meshing)");
  io::TriangleMesh mesh;
  std::vector<int> index(surface.number_of_vertices() + surface.number_of_removed_vertices(), -1);
  for (auto v : surface.vertices()) {
    index[v.idx()] = static_cast<int>(mesh.vertices.size());
    const Point& p = surface.point(v);
    mesh.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  for (auto f : surface.faces()) {
    Eigen::Vector3i face;
    int k = 0;
    for (auto v : CGAL::vertices_around_face(surface.halfedge(f), surface)) {
      if (k < 3) face[k] = index[v.idx()];
      ++k;
    }
    if (k == 3) mesh.faces.push_back(face);
  }
  return mesh;
}

}  // namespace auvsurvey::eval
