// The parts of the evaluation done with PCL: normals, PCL's Poisson, ICP and
// nearest-point queries. PCL works in float, so every cloud handed to it is
// recentred first and results are moved back in double.
#include <Eigen/Eigenvalues>
#include <pcl/features/normal_3d.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>
#include <pcl/search/kdtree.h>
#include <pcl/surface/poisson.h>

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <mutex>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/silenced_fd.hpp"
#include "auvsurvey/eval/distance.hpp"
#include "auvsurvey/eval/geometry.hpp"
#include "auvsurvey/eval/reconstruct.hpp"
#include "pcl_cloud.hpp"

namespace auvsurvey::eval {

namespace {

Eigen::Vector3d centroid_of(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& p : points) sum += p - points.front();
  return points.front() + sum / static_cast<double>(std::max<std::size_t>(1, points.size()));
}

// At most `max_points`, evenly spread through the sequence (deterministic).
std::vector<Eigen::Vector3d> thinned(const std::vector<Eigen::Vector3d>& points, std::size_t max_points) {
  if (points.size() <= max_points || max_points == 0) return points;
  std::vector<Eigen::Vector3d> out;
  out.reserve(max_points);
  for (std::size_t i = 0; i < max_points; ++i) out.push_back(points[i * points.size() / max_points]);
  return out;
}

// True when the points lie on one plane to within rounding.
bool planar(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const auto& p : points) covariance += (p - mean) * (p - mean).transpose();
  const Eigen::Vector3d eigenvalues = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(covariance).eigenvalues();
  return !(eigenvalues(0) > 1e-12 * eigenvalues(2));
}

// Point-to-plane ICP constrains the motion by rows [p x n, n], one a point:
// two planes (a quad folded along a diagonal) leave a translation free, the
// solver returns NaN and PCL's k-d tree then asserts (found by the
// malformed-input suite). The rows must span all six dimensions.
bool plane_constraints_determine_motion(const std::vector<Eigen::Vector3d>& points,
                                        const std::vector<Eigen::Vector3d>& normals, const Eigen::Vector3d& origin) {
  double scale = 0.0;
  for (const auto& p : points) scale = std::max(scale, (p - origin).norm());
  if (!(scale > 0.0) || normals.size() != points.size()) return false;
  Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Zero();
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!normals[i].allFinite()) return false;
    const Eigen::Vector3d p = (points[i] - origin) / scale;
    Eigen::Matrix<double, 6, 1> row;
    row << p.cross(normals[i]), normals[i];
    a += row * row.transpose();
  }
  const auto eigenvalues = Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>>(a).eigenvalues();
  return eigenvalues(0) > 1e-6 * eigenvalues(5);
}

}  // namespace

std::vector<Eigen::Vector3d> estimate_normals(const std::vector<Eigen::Vector3d>& points, int neighbours) {
  if (neighbours < 3) throw UsageError("normals need at least 3 neighbours");
  validate_points(points, "normals", 3, PointSpread::coplanar, 0.0);
  const Eigen::Vector3d origin = centroid_of(points);
  auto cloud = detail::to_cloud(points, origin);
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> estimation;
  estimation.setInputCloud(cloud);
  estimation.setSearchMethod(pcl::search::KdTree<pcl::PointXYZ>::Ptr(new pcl::search::KdTree<pcl::PointXYZ>));
  estimation.setKSearch(std::min<int>(neighbours, static_cast<int>(points.size())));
  pcl::PointCloud<pcl::Normal> normals;
  estimation.compute(normals);
  std::vector<Eigen::Vector3d> out(points.size(), Eigen::Vector3d::UnitZ());
  for (std::size_t i = 0; i < points.size() && i < normals.size(); ++i) {
    Eigen::Vector3d n(normals[i].normal_x, normals[i].normal_y, normals[i].normal_z);
    // PCL leaves NaN where the neighbourhood is degenerate; the seafloor is
    // seen from above, so up is the best guess there.
    if (!n.allFinite() || n.norm() < 0.5) continue;
    n.normalize();
    out[i] = n.z() < 0.0 ? -n : n;
  }
  return out;
}

io::TriangleMesh poisson_pcl(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                             int depth) {
  if (points.size() != normals.size()) throw Error("poisson: one normal per point is needed");
  if (depth < 1 || depth > 14) throw UsageError("--depth must be between 1 and 14");
  validate_points(points, "poisson", 4, PointSpread::volumetric, 0.0);
  pcl::PointCloud<pcl::PointNormal>::Ptr cloud(new pcl::PointCloud<pcl::PointNormal>);
  cloud->reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    pcl::PointNormal p;
    p.x = static_cast<float>(points[i].x());
    p.y = static_cast<float>(points[i].y());
    p.z = static_cast<float>(points[i].z());
    p.normal_x = static_cast<float>(normals[i].x());
    p.normal_y = static_cast<float>(normals[i].y());
    p.normal_z = static_cast<float>(normals[i].z());
    cloud->push_back(p);
  }
  // One solve at a time in a process: PCL's Poisson keeps its octree's node
  // allocator in a static that every reconstruction resets (freeing the
  // nodes of any other in flight), and the solve silences stdout, which is
  // the process's.
  static std::mutex solving;
  const std::lock_guard<std::mutex> one_at_a_time(solving);
  pcl::Poisson<pcl::PointNormal> poisson;
  poisson.setDepth(depth);
  poisson.setThreads(1);  // byte-identical output whatever the machine
  poisson.setInputCloud(cloud);
  pcl::PointCloud<pcl::PointNormal> vertices;
  std::vector<pcl::Vertices> polygons;
  {
    // PCL's bundled Poisson code printf()s diagnostics to stdout, where the tools write data.
    const SilencedFd silence(STDOUT_FILENO);
    poisson.reconstruct(vertices, polygons);
  }
  io::TriangleMesh mesh;
  mesh.vertices.reserve(vertices.size());
  for (const auto& v : vertices) mesh.vertices.emplace_back(v.x, v.y, v.z);
  const auto n = static_cast<std::uint32_t>(vertices.size());
  for (const auto& polygon : polygons) {
    const auto& idx = polygon.vertices;
    if (idx.size() < 3) continue;
    bool valid = true;
    for (auto i : idx) valid = valid && i >= 0 && static_cast<std::uint32_t>(i) < n;
    if (!valid) continue;
    for (std::size_t k = 1; k + 1 < idx.size(); ++k)
      mesh.faces.emplace_back(static_cast<int>(idx[0]), static_cast<int>(idx[k]), static_cast<int>(idx[k + 1]));
  }
  return mesh;
}

io::TriangleMesh trim_to_points(const io::TriangleMesh& mesh, const std::vector<Eigen::Vector3d>& points,
                                double distance) {
  if (points.empty() || mesh.vertices.empty()) return {};
  const Eigen::Vector3d origin = centroid_of(points);
  auto cloud = detail::to_cloud(points, origin);
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(cloud);
  std::vector<char> near(mesh.vertices.size(), 0);
  std::vector<int> index(1);
  std::vector<float> squared(1);
  const double limit = distance * distance;
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d local = mesh.vertices[i] - origin;
    const pcl::PointXYZ query(static_cast<float>(local.x()), static_cast<float>(local.y()),
                              static_cast<float>(local.z()));
    if (tree.nearestKSearch(query, 1, index, squared) == 1)
      near[i] = (points[index[0]] - mesh.vertices[i]).squaredNorm() <= limit;
  }
  io::TriangleMesh kept;
  kept.vertices = mesh.vertices;
  kept.colors = mesh.colors;
  for (const auto& f : mesh.faces)
    if (near[f[0]] && near[f[1]] && near[f[2]]) kept.faces.push_back(f);
  return compact_mesh(kept);
}

namespace {

// The stopping rules and the run shared by both ICP variants; inputs are set by the caller.
template <typename Icp>
void run_icp(Icp& icp, const IcpOptions& options, double max_range, bool& converged, Eigen::Matrix4f& transform,
             double& fitness) {
  icp.setMaxCorrespondenceDistance(options.max_correspondence_distance);
  icp.setMaximumIterations(options.iterations);
  icp.setTransformationEpsilon(1e-12);
  icp.setEuclideanFitnessEpsilon(1e-12);
  typename Icp::PointCloudSource aligned;
  {
    // PCL reports "not enough correspondences" on stderr; the library never
    // prints (an unconverged ICP is in the result).
    const SilencedFd quiet(STDERR_FILENO);
    icp.align(aligned);
  }
  converged = icp.hasConverged();
  transform = icp.getFinalTransformation();
  fitness = icp.getFitnessScore(max_range);
}

}  // namespace

IcpResult align_icp(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
                    const IcpOptions& options, const std::vector<Eigen::Vector3d>& target_normals) {
  if (!(options.max_correspondence_distance > 0.0) || !std::isfinite(options.max_correspondence_distance))
    throw UsageError("--icp-max-distance must be a positive number of metres");
  if (options.iterations < 1) throw UsageError("--icp-iterations must be at least 1");
  if (!target_normals.empty() && target_normals.size() != target.size())
    throw Error("icp: one normal per target point is needed");
  // PCL's ICP dereferences an empty source when asked for its fitness, and
  // a rigid motion is undetermined by collinear points.
  validate_points(source, "icp source", 3, PointSpread::coplanar, 0.0);
  validate_points(target, "icp target", 3, PointSpread::coplanar, 0.0);
  const Eigen::Vector3d origin = centroid_of(target);
  const std::size_t max_points = std::max<std::size_t>(3, options.max_points);
  const auto source_points = thinned(source, max_points);
  const auto target_points = thinned(target, max_points);
  const double max_range = options.max_correspondence_distance * options.max_correspondence_distance;

  Eigen::Matrix4f local_f = Eigen::Matrix4f::Identity();
  double fitness = std::numeric_limits<double>::max();
  IcpResult result;
  // Point-to-plane ICP onto a plane (a flat seafloor) leaves the in-plane
  // motion undetermined: PCL's solver returns NaN and its k-d tree then
  // asserts (abort). The point-to-point form is well defined there.
  const auto normals = target_normals.empty() ? target_normals : thinned(target_normals, max_points);
  if (target_normals.empty() || planar(target_points) ||
      !plane_constraints_determine_motion(target_points, normals, origin)) {
    auto source_cloud = detail::to_cloud(source_points, origin);
    auto target_cloud = detail::to_cloud(target_points, origin);
    pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
    icp.setInputSource(source_cloud);
    icp.setInputTarget(target_cloud);
    run_icp(icp, options, max_range, result.converged, local_f, fitness);
  } else {
    auto with_normals = [&](const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>* n) {
      pcl::PointCloud<pcl::PointNormal>::Ptr cloud(new pcl::PointCloud<pcl::PointNormal>);
      cloud->reserve(points.size());
      for (std::size_t i = 0; i < points.size(); ++i) {
        const Eigen::Vector3d local = points[i] - origin;
        pcl::PointNormal p;
        p.x = static_cast<float>(local.x());
        p.y = static_cast<float>(local.y());
        p.z = static_cast<float>(local.z());
        const Eigen::Vector3d normal = n ? (*n)[i] : Eigen::Vector3d::UnitZ();
        p.normal_x = static_cast<float>(normal.x());
        p.normal_y = static_cast<float>(normal.y());
        p.normal_z = static_cast<float>(normal.z());
        cloud->push_back(p);
      }
      return cloud;
    };
    pcl::IterativeClosestPointWithNormals<pcl::PointNormal, pcl::PointNormal> icp;
    icp.setUseSymmetricObjective(false);  // point-to-plane on the target's normals only
    icp.setInputSource(with_normals(source_points, nullptr));
    icp.setInputTarget(with_normals(target_points, &normals));
    run_icp(icp, options, max_range, result.converged, local_f, fitness);
  }
  const Eigen::Matrix4d local = local_f.cast<double>();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = local.block<3, 3>(0, 0);
  t.translation() = local.block<3, 1>(0, 3);
  // Re-orthonormalize: the float product of many small rotations drifts.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(t.linear(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  t.linear() = svd.matrixU() * svd.matrixV().transpose();
  result.transform = Eigen::Translation3d(origin) * t * Eigen::Translation3d(-origin);
  result.centre = origin;
  result.local = t;
  result.fitness_m2 = fitness < std::numeric_limits<double>::max() / 2 ? fitness
                                                                        : std::numeric_limits<double>::quiet_NaN();
  return result;
}

}  // namespace auvsurvey::eval
