#pragma once
// PCL's Poisson solve, shared by the library (pcl_ops.cpp) and its worker
// process (poisson_worker.cpp), so that both run the same code on the same
// floats and give the same mesh to the bit; and the worker's wire format.
//
// PCL's solver cannot run twice at once in one process: it keeps the
// allocators of its octree's nodes and of its matrices in statics that every
// reconstruction resets, freeing the nodes of any other in flight
// (pcl/surface/impl/poisson.hpp, poisson4/multi_grid_octree_data.hpp). A
// second solve at the same time runs in the worker, a process of its own.
#include <pcl/Vertices.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/surface/poisson.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdint>
#include <vector>

namespace auvsurvey::eval::detail {

struct PoissonMesh {
  std::vector<std::array<float, 3>> vertices;
  std::vector<std::array<std::int32_t, 3>> triangles;  // PCL's polygons, fanned
};

// Prints diagnostics on stdout: callers point it elsewhere first.
inline PoissonMesh solve_pcl_poisson(const pcl::PointCloud<pcl::PointNormal>::Ptr& cloud, int depth) {
  pcl::Poisson<pcl::PointNormal> poisson;
  poisson.setDepth(depth);
  poisson.setThreads(1);  // byte-identical output whatever the machine
  poisson.setInputCloud(cloud);
  pcl::PointCloud<pcl::PointNormal> vertices;
  std::vector<pcl::Vertices> polygons;
  poisson.reconstruct(vertices, polygons);
  PoissonMesh mesh;
  mesh.vertices.reserve(vertices.size());
  for (const auto& v : vertices) mesh.vertices.push_back({v.x, v.y, v.z});
  const auto n = static_cast<std::uint32_t>(vertices.size());
  for (const auto& polygon : polygons) {
    const auto& idx = polygon.vertices;
    if (idx.size() < 3) continue;
    bool valid = true;
    for (auto i : idx) valid = valid && static_cast<std::uint32_t>(i) < n;
    if (!valid) continue;
    for (std::size_t k = 1; k + 1 < idx.size(); ++k)
      mesh.triangles.push_back({static_cast<std::int32_t>(idx[0]), static_cast<std::int32_t>(idx[k]),
                                static_cast<std::int32_t>(idx[k + 1])});
  }
  return mesh;
}

// The worker reads a request from its standard input, a Unix socket, and
// writes its reply on the same socket:
//   request: kRequestMagic, int32 depth, uint64 n, n x (x y z nx ny nz) float32
//   reply:   uint8 kReplyMesh, uint64 vertices, uint64 triangles,
//            vertices x 3 float32, triangles x 3 int32
//         or uint8 kReplyError and a message up to the end.
// Both ends are built from this header, so the numbers are in this machine's
// own byte order.
constexpr char kRequestMagic[8] = {'A', 'U', 'V', 'P', 'S', 'N', '1', '\n'};
constexpr std::uint8_t kReplyMesh = 0, kReplyError = 1;

// send(2) so that a peer gone away is an error here, not a SIGPIPE.
inline bool send_all(int fd, const void* data, std::size_t size) {
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::send(fd, p, size, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

inline bool read_exactly(int fd, void* data, std::size_t size) {
  char* p = static_cast<char*>(data);
  while (size > 0) {
    const ssize_t n = ::read(fd, p, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace auvsurvey::eval::detail
