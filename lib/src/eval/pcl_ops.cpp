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

#include <dlfcn.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <limits>
#include <mutex>
#include <optional>
#include <string>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/quantity_error.hpp"
#include "auvsurvey/core/silenced_fd.hpp"
#include "auvsurvey/core/stderr_warnings.hpp"
#include "auvsurvey/eval/distance.hpp"
#include "auvsurvey/eval/geometry.hpp"
#include "auvsurvey/eval/reconstruct.hpp"
#include "pcl_cloud.hpp"
#include "pcl_poisson.hpp"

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

namespace {

// auvsurvey-poisson where the installation puts it, relative to this
// library (AUVSURVEY_WORKER_FROM_LIBDIR, from CMake), or where the build tree
// does: build/libexec/auvsurvey beside build/lib.
const std::optional<std::string>& poisson_worker_path() {
  static const std::optional<std::string> path = []() -> std::optional<std::string> {
    Dl_info info;
    if (::dladdr(reinterpret_cast<const void*>(&poisson_worker_path), &info) == 0 || !info.dli_fname)
      return std::nullopt;
    std::error_code error;
    const std::filesystem::path library = std::filesystem::canonical(info.dli_fname, error);
    if (error) return std::nullopt;
    for (const char* relative : {AUVSURVEY_WORKER_FROM_LIBDIR, "../libexec/auvsurvey"}) {
      const std::filesystem::path worker = library.parent_path() / relative / "auvsurvey-poisson";
      if (::access(worker.c_str(), X_OK) == 0) return worker.lexically_normal().string();
    }
    return std::nullopt;
  }();
  return path;
}

// A worker process started with its standard input on a Unix socket, whose
// other end comes back in `connection`; 0 or the errno of what failed. Every
// descriptor here is close-on-exec, so a worker another thread starts
// meanwhile holds no end of this socket, and a read of it ends when this
// worker does.
int start_worker(const std::string& worker, pid_t& pid, int& connection, int& messages) {
  int ends[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, ends) != 0) return errno;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, ends[1], STDIN_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  // The worker's stderr (PCL's Poisson code prints its warnings there) goes
  // to a file of its own, forwarded as warnings once it ends
  // (core/stderr_warnings.hpp); without one it inherits ours.
  messages = make_capture_fd();
  if (messages >= 0) posix_spawn_file_actions_adddup2(&actions, messages, STDERR_FILENO);
  std::vector<char> argv0(worker.begin(), worker.end());
  argv0.push_back('\0');
  char* argv[] = {argv0.data(), nullptr};
  const int spawned = ::posix_spawn(&pid, worker.c_str(), &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(ends[1]);
  if (spawned != 0) {
    ::close(ends[0]);
    if (messages >= 0) ::close(messages);
    messages = -1;
    return spawned;
  }
  connection = ends[0];
  return 0;
}

// A worker that died (a signal: killed, crashed) or whose reply was cut
// short said nothing about the points: its solve is done again, never taken
// for a tile without a surface (issue 30: a killed worker dropped a tile).
struct WorkerLost {
  std::string what;
};

// One solve in the started worker: the request, then its reply up to the
// end of the socket. Throws Error when the worker reports a failure of the
// solve itself, WorkerLost when it gave no answer.
detail::PoissonMesh solve_in_worker(const std::string& worker, pid_t pid, int connection, int messages,
                                    const pcl::PointCloud<pcl::PointNormal>& cloud, int depth) {
  std::vector<float> values;
  values.reserve(cloud.size() * 6);
  for (const auto& p : cloud) values.insert(values.end(), {p.x, p.y, p.z, p.normal_x, p.normal_y, p.normal_z});
  const std::int32_t d = depth;
  const std::uint64_t n = cloud.size();
  // A worker that fails stops reading; its reply says why.
  const bool sent = detail::send_all(connection, detail::kRequestMagic, sizeof detail::kRequestMagic) &&
                    detail::send_all(connection, &d, sizeof d) && detail::send_all(connection, &n, sizeof n) &&
                    detail::send_all(connection, values.data(), values.size() * sizeof(float));
  std::string reply;
  char buffer[1 << 16];
  for (;;) {
    const ssize_t got = ::read(connection, buffer, sizeof buffer);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) break;
    reply.append(buffer, static_cast<std::size_t>(got));
  }
  ::close(connection);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (messages >= 0) {
    forward_lines_as_warnings(messages, "poisson: ");
    ::close(messages);
  }
  if (!reply.empty() && static_cast<std::uint8_t>(reply[0]) == detail::kReplyError) throw Error(reply.substr(1));
  if (WIFSIGNALED(status))
    throw WorkerLost{"poisson: the worker " + worker + " died (signal " + std::to_string(WTERMSIG(status)) + ")"};
  detail::PoissonMesh mesh;
  std::uint64_t counts[2] = {0, 0};
  const bool framed = reply.size() >= 1 + sizeof counts && static_cast<std::uint8_t>(reply[0]) == detail::kReplyMesh;
  if (framed) std::memcpy(counts, reply.data() + 1, sizeof counts);
  const std::size_t vertex_bytes = counts[0] * sizeof mesh.vertices[0];
  const std::size_t triangle_bytes = counts[1] * sizeof mesh.triangles[0];
  if (!framed || !WIFEXITED(status) || WEXITSTATUS(status) != 0 ||
      reply.size() != 1 + sizeof counts + vertex_bytes + triangle_bytes)
    throw WorkerLost{"poisson: the worker " + worker + " gave no mesh (exit " + std::to_string(WEXITSTATUS(status)) +
                     ", " + std::to_string(reply.size()) + " bytes back" + (sent ? "" : ", the request not all sent") +
                     ")"};
  mesh.vertices.resize(counts[0]);
  mesh.triangles.resize(counts[1]);
  const char* p = reply.data() + 1 + sizeof counts;
  std::memcpy(mesh.vertices.data(), p, vertex_bytes);
  std::memcpy(mesh.triangles.data(), p + vertex_bytes, triangle_bytes);
  return mesh;
}

}  // namespace

io::TriangleMesh poisson_pcl(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                             int depth, PoissonProcess where) {
  if (points.size() != normals.size()) throw Error("poisson: one normal per point is needed");
  if (depth < 1 || depth > 14) throw QuantityError("depth", " must be between 1 and 14");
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
  // One solve at a time in this process (pcl_poisson.hpp), with stdout
  // silenced: PCL's solver printf()s there, where the tools write data. A
  // solve asked for while it runs (survey scores tiles on several threads)
  // goes to a worker process; where none can start, it waits its turn.
  static std::mutex in_process;
  std::unique_lock<std::mutex> lock(in_process, std::defer_lock);
  const auto& worker = poisson_worker_path();
  pid_t pid = 0;
  int connection = -1, messages = -1;
  int not_started = ENOENT;
  if (!(where == PoissonProcess::shared && lock.try_lock()) && worker)
    not_started = start_worker(*worker, pid, connection, messages);
  detail::PoissonMesh solved;
  if (connection >= 0) {
    try {
      solved = solve_in_worker(*worker, pid, connection, messages, *cloud, depth);
    } catch (const WorkerLost& lost) {
      // Once more: a shared solve in this process when its turn comes (the
      // same bytes), a worker-only one in a new worker; a second loss fails
      // the solve with both reasons.
      if (where == PoissonProcess::worker) {
        connection = -1;
        const int again = start_worker(*worker, pid, connection, messages);
        if (again != 0) throw Error(lost.what + "; a new worker cannot start: " + std::strerror(again));
        try {
          solved = solve_in_worker(*worker, pid, connection, messages, *cloud, depth);
        } catch (const WorkerLost& twice) {
          throw Error(lost.what + "; retried: " + twice.what);
        }
      } else {
        if (!lock.owns_lock()) lock.lock();
        const SilencedFd silence(STDOUT_FILENO);
        const StderrWarnings messages_here("poisson: ");
        solved = detail::solve_pcl_poisson(cloud, depth);
      }
    }
  } else if (where == PoissonProcess::worker) {
    throw Error(worker ? "poisson: cannot start " + *worker + ": " + std::strerror(not_started)
                       : "poisson: the worker auvsurvey-poisson is not installed beside the library");
  } else {
    if (!lock.owns_lock()) lock.lock();
    const SilencedFd silence(STDOUT_FILENO);
    const StderrWarnings messages_here("poisson: ");
    solved = detail::solve_pcl_poisson(cloud, depth);
  }
  io::TriangleMesh mesh;
  mesh.vertices.reserve(solved.vertices.size());
  for (const auto& v : solved.vertices) mesh.vertices.emplace_back(v[0], v[1], v[2]);
  mesh.faces.reserve(solved.triangles.size());
  for (const auto& t : solved.triangles) mesh.faces.emplace_back(t[0], t[1], t[2]);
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
    // PCL reports "not enough correspondences" on stderr: the alignment
    // asked for was not made, a warning (core/stderr_warnings.hpp).
    const StderrWarnings messages("icp: ");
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
    throw QuantityError("icp max distance", " must be a positive number of metres");
  if (options.iterations < 1) throw QuantityError("icp iterations", " must be at least 1");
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
