// auvsurvey-poisson: one PCL Poisson solve for the library, in a process of
// its own (see pcl_poisson.hpp). Started by eval::poisson_pcl with its
// standard input a Unix socket and its standard output /dev/null, where PCL's
// diagnostics go; not a tool for users.
#include <cstdint>
#include <exception>
#include <string>
#include <vector>

#include "pcl_poisson.hpp"

using namespace auvsurvey::eval::detail;

namespace {

constexpr int kSocket = 0;

int fail(const std::string& message) {
  send_all(kSocket, &kReplyError, 1);
  send_all(kSocket, message.data(), message.size());
  return 1;
}

}  // namespace

int main() {
  try {
    char magic[sizeof kRequestMagic];
    std::int32_t depth = 0;
    std::uint64_t n = 0;
    if (!read_exactly(kSocket, magic, sizeof magic) || std::string(magic, sizeof magic) !=
                                                            std::string(kRequestMagic, sizeof kRequestMagic) ||
        !read_exactly(kSocket, &depth, sizeof depth) || !read_exactly(kSocket, &n, sizeof n))
      return fail("poisson worker: no request on standard input");
    std::vector<float> values(n * 6);
    if (!read_exactly(kSocket, values.data(), values.size() * sizeof(float)))
      return fail("poisson worker: the request ends early");
    pcl::PointCloud<pcl::PointNormal>::Ptr cloud(new pcl::PointCloud<pcl::PointNormal>);
    cloud->reserve(n);
    for (std::uint64_t i = 0; i < n; ++i) {
      const float* v = &values[i * 6];
      pcl::PointNormal p;
      p.x = v[0], p.y = v[1], p.z = v[2];
      p.normal_x = v[3], p.normal_y = v[4], p.normal_z = v[5];
      cloud->push_back(p);
    }
    const PoissonMesh mesh = solve_pcl_poisson(cloud, depth);
    const std::uint64_t counts[2] = {mesh.vertices.size(), mesh.triangles.size()};
    const bool sent = send_all(kSocket, &kReplyMesh, 1) && send_all(kSocket, counts, sizeof counts) &&
                      send_all(kSocket, mesh.vertices.data(), mesh.vertices.size() * sizeof mesh.vertices[0]) &&
                      send_all(kSocket, mesh.triangles.data(), mesh.triangles.size() * sizeof mesh.triangles[0]);
    return sent ? 0 : 1;
  } catch (const std::exception& e) {
    return fail(std::string("poisson worker: ") + e.what());
  }
}
