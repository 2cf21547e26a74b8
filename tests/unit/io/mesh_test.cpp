#include <gtest/gtest.h>
#include <unistd.h>

#include <auvsurvey/core/error.hpp>
#include <auvsurvey/io/file.hpp>
#include <auvsurvey/io/mesh.hpp>
#include <pcl/PolygonMesh.h>
#include <pcl/conversions.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "../scratch_dir.hpp"

using namespace auvsurvey;
using io::TriangleMesh;

namespace {

class MeshTest : public test_support::ScratchDirTest {};

TriangleMesh unit_cube() {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) m.faces.emplace_back(t[0], t[1], t[2]);
  return m;
}

std::string ply_header(const std::string& format, int vertices, int faces, const std::string& vertex_type = "float") {
  return "ply\nformat " + format + " 1.0\nelement vertex " + std::to_string(vertices) + "\nproperty " + vertex_type +
         " x\nproperty " + vertex_type + " y\nproperty " + vertex_type + " z\nelement face " + std::to_string(faces) +
         "\nproperty list uchar int vertex_indices\nend_header\n";
}

template <typename T>
void put(std::string& out, T value, bool big_endian) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  if (big_endian) std::reverse(raw, raw + sizeof(T));
  out.append(raw, sizeof(T));
}

}  // namespace

TEST_F(MeshTest, BinaryRoundTripIsExact) {
  TriangleMesh m = unit_cube();
  m.vertices[3] = {0.1, 1.0 / 3.0, -1e-300};
  for (std::size_t i = 0; i < m.vertices.size(); ++i) m.colors.push_back(static_cast<std::uint32_t>(0x102030 * i));
  io::write_ply(path("a.ply"), m);
  TriangleMesh back = io::read_mesh(path("a.ply"));
  ASSERT_EQ(back.vertices.size(), m.vertices.size());
  ASSERT_EQ(back.faces.size(), m.faces.size());
  for (std::size_t i = 0; i < m.vertices.size(); ++i) EXPECT_EQ(back.vertices[i], m.vertices[i]);
  for (std::size_t i = 0; i < m.faces.size(); ++i) EXPECT_EQ(back.faces[i], m.faces[i]);
  EXPECT_EQ(back.colors, m.colors);
}

TEST_F(MeshTest, AsciiRoundTripIsExact) {
  TriangleMesh m = unit_cube();
  m.vertices[5] = {123456.789, -0.1, 1e-17};
  io::write_ply(path("a.ply"), m, true);
  EXPECT_EQ(io::read_file(path("a.ply")).find("format ascii 1.0"), 4u);
  TriangleMesh back = io::read_mesh(path("a.ply"));
  ASSERT_EQ(back.vertices.size(), 8u);
  for (std::size_t i = 0; i < m.vertices.size(); ++i) EXPECT_EQ(back.vertices[i], m.vertices[i]);
  EXPECT_EQ(back.faces.size(), 12u);
  EXPECT_TRUE(back.colors.empty());
}

TEST_F(MeshTest, CubeAreaAndBounds) {
  TriangleMesh m = unit_cube();
  EXPECT_NEAR(io::surface_area(m), 6.0, 1e-12);
  Eigen::Vector3d lo, hi;
  io::bounding_box(m, lo, hi);
  EXPECT_EQ(lo, Eigen::Vector3d(0, 0, 0));
  EXPECT_EQ(hi, Eigen::Vector3d(1, 1, 1));
}

TEST_F(MeshTest, BinaryBothEndiannessesWithExtraProperties) {
  for (bool big : {false, true}) {
    std::string b = "ply\nformat " + std::string(big ? "binary_big_endian" : "binary_little_endian") +
                    " 1.0\ncomment x\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                    "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty float quality\n"
                    "element face 1\nproperty list uchar uint vertex_indices\nproperty int flags\n"
                    "element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n";
    const float xyz[4][3] = {{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {0, 1, 0.5f}};
    for (const auto& v : xyz) {
      for (float c : v) put(b, c, big);
      b.push_back(static_cast<char>(255));
      b.push_back(static_cast<char>(128));
      b.push_back(0);
      put(b, 7.5f, big);
    }
    b.push_back(4);  // a quad, fanned into two triangles
    for (std::uint32_t i : {0u, 1u, 2u, 3u}) put(b, i, big);
    put(b, std::int32_t{9}, big);
    put(b, std::int32_t{0}, big);
    put(b, std::int32_t{1}, big);
    TriangleMesh m = io::read_mesh(file(big ? "be.ply" : "le.ply", b));
    ASSERT_EQ(m.vertices.size(), 4u);
    EXPECT_EQ(m.vertices[3], Eigen::Vector3d(0, 1, 0.5));
    ASSERT_EQ(m.faces.size(), 2u);
    EXPECT_EQ(m.faces[0], Eigen::Vector3i(0, 1, 2));
    EXPECT_EQ(m.faces[1], Eigen::Vector3i(0, 2, 3));
    ASSERT_EQ(m.colors.size(), 4u);
    EXPECT_EQ(m.colors[0], 0xff8000u);
  }
}

TEST_F(MeshTest, ObjWithQuadsSlashesAndNegativeIndices) {
  TriangleMesh m = io::read_mesh(file("a.obj",
                                      "# comment\nmtllib x.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n"
                                      "f 1/1/1 2/1/1 3//1 4\nf -4 -2 -1\n"));
  ASSERT_EQ(m.vertices.size(), 4u);
  ASSERT_EQ(m.faces.size(), 3u);
  EXPECT_EQ(m.faces[1], Eigen::Vector3i(0, 2, 3));
  EXPECT_EQ(m.faces[2], Eigen::Vector3i(0, 2, 3));
  EXPECT_NEAR(io::surface_area(m), 1.5, 1e-12);
}

TEST_F(MeshTest, OffWithCommentsAndColours) {
  TriangleMesh m = io::read_mesh(file("a.off", "OFF\n# cube corner\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 1\n3 0 1 2 255 0 0\n3 0 2 3\n"));
  ASSERT_EQ(m.vertices.size(), 4u);
  ASSERT_EQ(m.faces.size(), 2u);
  EXPECT_EQ(m.faces[1], Eigen::Vector3i(0, 2, 3));
}

TEST_F(MeshTest, MalformedFilesAreErrors) {
  const std::pair<std::string, std::string> bad[] = {
      {"empty.ply", ""},
      {"text.ply", "hello world\n"},
      {"index.ply", ply_header("ascii", 3, 1) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"},
      {"negative.ply", ply_header("ascii", 3, 1) + "0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n"},
      {"nan.ply", ply_header("ascii", 3, 1) + "0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n"},
      {"inf.ply", ply_header("ascii", 3, 1) + "0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n"},
      {"short.ply", ply_header("ascii", 3, 1) + "0 0 0\n1 0 0\n"},
      {"absurd.ply", ply_header("binary_little_endian", 2000000000, 1) + std::string(64, '\0')},
      {"hugecount.ply", ply_header("ascii", 3, 1).replace(ply_header("ascii", 3, 1).find("vertex 3"), 8,
                                                             "vertex 99999999999999999999")},
      {"noend.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"},
      {"twocorners.ply", ply_header("ascii", 3, 1) + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n"},
      {"badtype.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n0\n"},
      {"noxyz.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n0\n"},
      {"off-index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n"},
      {"off-count.off", "OFF\n300000000 1 0\n0 0 0\n"},
      {"off-short.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n"},
      {"off-nan.off", "OFF\n3 1 0\n0 0 0\n1 0 nan\n0 1 0\n3 0 1 2\n"},
      {"obj-index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n"},
      {"obj-zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"},
      {"obj-nan.obj", "v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"},
      {"obj-empty.obj", "# nothing\n"},
      {"mesh.stl", "solid x\nendsolid x\n"},
  };
  for (const auto& [name, bytes] : bad) {
    EXPECT_THROW(io::read_mesh(file(name, bytes)), Error) << name;
  }
  // Truncated binary: every possible cut of a valid file fails cleanly.
  TriangleMesh m = unit_cube();
  io::write_ply(path("cube.ply"), m);
  const std::string whole = io::read_file(path("cube.ply"));
  const std::size_t header = whole.find("end_header\n") + 11;
  for (std::size_t cut = header + 1; cut < whole.size(); cut += 7)
    EXPECT_THROW(io::read_mesh(file("cut.ply", whole.substr(0, cut))), Error) << cut;
  // A binary NaN coordinate.
  std::string b = ply_header("binary_little_endian", 3, 1, "double");
  for (double v : {0.0, 0.0, 0.0, 1.0, std::nan(""), 0.0, 0.0, 1.0, 0.0}) put(b, v, false);
  b.push_back(3);
  for (int i : {0, 1, 2}) put(b, std::int32_t{i}, false);
  EXPECT_THROW(io::read_mesh(file("bnan.ply", b)), Error);
  EXPECT_THROW(io::read_mesh(path("missing.ply")), Error);
}

TEST_F(MeshTest, WriteRefusesBadMeshes) {
  TriangleMesh m = unit_cube();
  m.faces.emplace_back(0, 1, 8);
  EXPECT_THROW(io::write_ply(path("bad.ply"), m), Error);
  EXPECT_FALSE(std::filesystem::exists(path("bad.ply")));
  m = unit_cube();
  m.vertices[0].x() = NAN;
  EXPECT_THROW(io::write_ply(path("bad.ply"), m), Error);
}

TEST_F(MeshTest, RealCoralScan) {
  const std::string real = std::string(AUVSURVEY_SHARED_DATA) + "/coral-mcap/mcap.ply";
  if (!std::filesystem::exists(real)) GTEST_SKIP() << "no ../shared/data";
  TriangleMesh m = io::read_mesh(real);
  EXPECT_EQ(m.vertices.size(), 5568u);
  EXPECT_EQ(m.faces.size(), 10939u);
  Eigen::Vector3d lo, hi;
  io::bounding_box(m, lo, hi);
  const Eigen::Vector3d size = hi - lo;
  EXPECT_NEAR(size.x(), 0.37, 0.02);
  EXPECT_NEAR(size.y(), 0.38, 0.02);
  EXPECT_NEAR(size.z(), 0.22, 0.02);
  // The binary rewrite reads back bit for bit.
  io::write_ply(path("m.ply"), m);
  TriangleMesh back = io::read_mesh(path("m.ply"));
  EXPECT_EQ(back.vertices, m.vertices);
  EXPECT_EQ(io::surface_area(back), io::surface_area(m));
}

TEST_F(MeshTest, MutatedFilesGiveAMeshOrAnErrorNeverACrash) {
  // Seeded byte mutations of small valid files in every format: whatever the
  // reader returns must be a consistent mesh.
  TriangleMesh cube = unit_cube();
  for (std::size_t i = 0; i < cube.vertices.size(); ++i) cube.colors.push_back(0x334455);
  io::write_ply(path("b.ply"), cube);
  io::write_ply(path("a.ply"), cube, true);
  const std::string sources[] = {
      io::read_file(path("b.ply")), io::read_file(path("a.ply")),
      "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 1\n4 0 1 2 3\n3 0 2 3\n",
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\nf -1 -2 -3\n"};
  const char* names[] = {"m.ply", "m.ply", "m.off", "m.obj"};
  std::mt19937_64 rng(42);
  int errors = 0, meshes = 0;
  for (int s = 0; s < 4; ++s)
    for (int trial = 0; trial < 400; ++trial) {
      std::string bytes = sources[s];
      const int edits = 1 + static_cast<int>(rng() % 4);
      for (int e = 0; e < edits; ++e) {
        const std::size_t at = rng() % bytes.size();
        switch (rng() % 4) {
          case 0: bytes[at] = static_cast<char>(rng() & 0xff); break;
          case 1: bytes[at] = "0123456789-. \n"[rng() % 14]; break;
          case 2: bytes.erase(at, 1 + rng() % 8); break;
          default: bytes.resize(at); break;
        }
        if (bytes.empty()) bytes = "x";
      }
      try {
        TriangleMesh m = io::read_mesh(file(names[s], bytes));
        for (const auto& v : m.vertices) ASSERT_TRUE(v.allFinite());
        for (const auto& f : m.faces)
          for (int k = 0; k < 3; ++k) ASSERT_TRUE(f[k] >= 0 && static_cast<std::size_t>(f[k]) < m.vertices.size());
        ASSERT_TRUE(m.colors.empty() || m.colors.size() == m.vertices.size());
        ++meshes;
      } catch (const Error&) {
        ++errors;
      }
    }
  EXPECT_GT(errors, 100);
  EXPECT_GT(meshes, 10);
}

TEST_F(MeshTest, InterchangeWithPclsPlyReaderAndWriter) {
  // Our binary PLY read by PCL (a stock reader) ...
  TriangleMesh m = unit_cube();
  m.vertices[6] = {1.0 / 3.0, 2.5, -7.25};
  io::write_ply(path("ours.ply"), m);
  pcl::PolygonMesh theirs;
  ASSERT_EQ(pcl::io::loadPLYFile(path("ours.ply"), theirs), 0);
  ASSERT_EQ(theirs.cloud.width * theirs.cloud.height, 8u);
  ASSERT_EQ(theirs.polygons.size(), 12u);
  for (std::size_t f = 0; f < 12; ++f)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(static_cast<int>(theirs.polygons[f].vertices[k]), m.faces[f][k]);
  int xi = -1;
  for (std::size_t i = 0; i < theirs.cloud.fields.size(); ++i)
    if (theirs.cloud.fields[i].name == "x") xi = static_cast<int>(i);
  ASSERT_GE(xi, 0);
  ASSERT_EQ(theirs.cloud.fields[xi].datatype, pcl::PCLPointField::FLOAT64);
  double x6 = 0.0;
  std::memcpy(&x6, theirs.cloud.data.data() + 6 * theirs.cloud.point_step + theirs.cloud.fields[xi].offset, 8);
  EXPECT_EQ(x6, 1.0 / 3.0);
  // ... and PCL's ascii and binary PLY (with its camera element) read by ours.
  pcl::PointCloud<pcl::PointXYZ> cloud;
  for (const auto& v : m.vertices) cloud.push_back(pcl::PointXYZ(static_cast<float>(v.x()), static_cast<float>(v.y()),
                                                                   static_cast<float>(v.z())));
  pcl::PolygonMesh written;
  pcl::toPCLPointCloud2(cloud, written.cloud);
  for (const auto& f : m.faces) {
    pcl::Vertices p;
    using Index = decltype(p.vertices)::value_type;
    p.vertices = {static_cast<Index>(f[0]), static_cast<Index>(f[1]), static_cast<Index>(f[2])};
    written.polygons.push_back(p);
  }
  ASSERT_EQ(pcl::io::savePLYFile(path("pcl-ascii.ply"), written), 0);
  ASSERT_EQ(pcl::io::savePLYFileBinary(path("pcl-binary.ply"), written), 0);
  for (const char* name : {"pcl-ascii.ply", "pcl-binary.ply"}) {
    const TriangleMesh back = io::read_mesh(path(name));
    ASSERT_EQ(back.vertices.size(), 8u) << name;
    ASSERT_EQ(back.faces.size(), 12u) << name;
    EXPECT_EQ(back.faces, m.faces) << name;
    EXPECT_EQ(back.vertices[6].z(), -7.25) << name;
    EXPECT_NEAR(back.vertices[6].x(), 1.0 / 3.0, 1e-5) << name;  // PCL writes ascii with 5 decimals
  }
}
