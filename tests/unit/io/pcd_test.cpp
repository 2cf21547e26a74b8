// Our PCD reader and writer against PCL's own (the reference), plus the
// malformed headers that crash or exhaust PCL 1.13.
#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <unistd.h>

#include <filesystem>
#include <random>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/io/pcd.hpp"
#include "../scratch_dir.hpp"

using namespace auvsurvey;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  return test_support::process_scratch_dir("auvsurvey-pcd-test-") / name;
}

pcl::PointCloud<pcl::PointXYZRGB> pcl_cloud(std::size_t n) {
  pcl::PointCloud<pcl::PointXYZRGB> c;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<float> u(-5.f, 5.f);
  for (std::size_t i = 0; i < n; ++i) {
    pcl::PointXYZRGB p;
    p.x = u(rng);
    p.y = u(rng);
    p.z = u(rng);
    p.r = static_cast<std::uint8_t>(i);
    p.g = 100;
    p.b = static_cast<std::uint8_t>(255 - i % 256);
    c.push_back(p);
  }
  c.sensor_origin_ = Eigen::Vector4f(1.5f, -2.f, 3.25f, 0.f);
  c.sensor_orientation_ = Eigen::Quaternionf(Eigen::AngleAxisf(0.3f, Eigen::Vector3f::UnitZ()));
  return c;
}

const std::string kHeader =
    "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
    "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n";

}  // namespace

class PcdFromPcl : public ::testing::TestWithParam<int> {};

TEST_P(PcdFromPcl, ReadsWhatPclWrites) {
  const auto reference = pcl_cloud(500);
  const fs::path path = scratch("pcl-" + std::to_string(GetParam()) + ".pcd");
  pcl::PCDWriter writer;
  if (GetParam() == 0) writer.writeASCII(path.string(), reference, 9);
  if (GetParam() == 1) writer.writeBinary(path.string(), reference);
  if (GetParam() == 2) writer.writeBinaryCompressed(path.string(), reference);
  const io::PointCloud cloud = io::read_pcd(path.string());
  ASSERT_EQ(cloud.points.size(), reference.size());
  ASSERT_EQ(cloud.rgb.size(), reference.size());
  for (std::size_t i = 0; i < reference.size(); ++i) {
    EXPECT_NEAR(cloud.points[i].x(), reference[i].x, 1e-6);
    EXPECT_NEAR(cloud.points[i].y(), reference[i].y, 1e-6);
    EXPECT_NEAR(cloud.points[i].z(), reference[i].z, 1e-6);
    EXPECT_EQ(cloud.rgb[i], (std::uint32_t(reference[i].r) << 16) | (std::uint32_t(reference[i].g) << 8) | reference[i].b);
  }
  EXPECT_TRUE(cloud.has_viewpoint);
  EXPECT_NEAR(cloud.viewpoint_position.x(), 1.5, 1e-6);
  EXPECT_NEAR(cloud.viewpoint_position.z(), 3.25, 1e-6);
  EXPECT_NEAR(cloud.viewpoint_orientation.angularDistance(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()))), 0.0, 1e-6);
}
INSTANTIATE_TEST_SUITE_P(Encodings, PcdFromPcl, ::testing::Values(0, 1, 2));

class PcdToPcl : public ::testing::TestWithParam<io::PcdEncoding> {};

TEST_P(PcdToPcl, PclReadsWhatWeWrite) {
  io::PointCloud cloud;
  for (int i = 0; i < 300; ++i) {
    cloud.points.emplace_back(0.01 * i, -0.02 * i, std::sin(i));
    cloud.rgb.push_back(0x00102030u + static_cast<std::uint32_t>(i));
  }
  cloud.viewpoint_position = Eigen::Vector3d(4, 5, 6);
  cloud.viewpoint_orientation = Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitX()));
  const fs::path path = scratch("ours.pcd");
  io::write_pcd_file(path.string(), cloud, GetParam());
  pcl::PointCloud<pcl::PointXYZRGBA> back;
  ASSERT_EQ(pcl::io::loadPCDFile(path.string(), back), 0);
  ASSERT_EQ(back.size(), cloud.points.size());
  for (std::size_t i = 0; i < back.size(); ++i) {
    EXPECT_NEAR(back[i].x, cloud.points[i].x(), 1e-6);
    EXPECT_NEAR(back[i].z, cloud.points[i].z(), 1e-6);
    EXPECT_EQ(back[i].rgba & 0x00FFFFFFu, cloud.rgb[i]);
  }
  EXPECT_NEAR(back.sensor_origin_.y(), 5.0, 1e-6);
  // And our reader reads it back exactly.
  const io::PointCloud again = io::read_pcd(path.string());
  ASSERT_EQ(again.points.size(), cloud.points.size());
  for (std::size_t i = 0; i < again.points.size(); ++i)
    EXPECT_EQ(again.points[i], cloud.points[i].cast<float>().cast<double>());
}
INSTANTIATE_TEST_SUITE_P(Encodings, PcdToPcl,
                         ::testing::Values(io::PcdEncoding::ascii, io::PcdEncoding::binary,
                                           io::PcdEncoding::binary_compressed));

TEST(Pcd, GeoreferencedCoordinatesKeepDoublePrecision) {
  io::PointCloud cloud;
  cloud.points.emplace_back(500000.123456, 8700000.654321, -4012.5);
  cloud.viewpoint_position = Eigen::Vector3d(500010.5, 8700010.25, -3990.0);
  cloud.has_viewpoint = true;
  const fs::path path = scratch("utm.pcd");
  io::write_pcd_file(path.string(), cloud);
  const io::PointCloud back = io::read_pcd(path.string());
  ASSERT_EQ(back.points.size(), 1u);
  EXPECT_EQ(back.points[0], cloud.points[0]);
  EXPECT_EQ(back.viewpoint_position, cloud.viewpoint_position);
}

TEST(Pcd, NanPointsAreDroppedAndCountedInfiniteOnesRefused) {
  auto c = io::parse_pcd(kHeader + "1 2 3\nnan 0 0\n", "t.pcd");
  EXPECT_EQ(c.points.size(), 1u);
  EXPECT_EQ(c.dropped_nan, 1u);
  EXPECT_THROW(io::parse_pcd(kHeader + "1 2 3\ninf 0 0\n", "t.pcd"), Error);
}

TEST(Pcd, MalformedFilesAreErrorsNotCrashes) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"empty file", ""},
      {"no fields", "VERSION 0.7\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n"},
      {"empty FIELDS", "FIELDS\nSIZE\nTYPE\nWIDTH 0\nDATA ascii\n"},
      {"no xyz", "FIELDS a b c\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n"},
      {"SIZE count mismatch", "FIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n"},
      {"bad type", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F Q\nWIDTH 1\nDATA ascii\n1 2 3\n"},
      {"float of size 2", "FIELDS x y z\nSIZE 4 4 2\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n"},
      {"POINTS not WIDTH x HEIGHT", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nPOINTS 3\nDATA ascii\n"},
      {"huge POINTS, no data", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2000000000\nHEIGHT 1\nPOINTS 2000000000\nDATA binary\n"},
      {"overflowing WIDTH x HEIGHT", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 4294967296\nHEIGHT 4294967296\nDATA binary\n"},
      {"truncated binary", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nDATA binary\n" + std::string(20, '\0')},
      {"truncated ascii", kHeader + "1 2 3\n"},
      {"too many ascii rows", kHeader + "1 2 3\n4 5 6\n7 8 9\n"},
      {"short ascii row", kHeader + "1 2 3\n4 5\n"},
      {"text in ascii data", kHeader + "1 2 3\n4 five 6\n"},
      {"unknown encoding", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA zip\n"},
      {"no DATA line", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\n"},
      {"garbage", std::string("\x89PNG\r\n\x1a\n\0\0\0", 11)},
      {"compressed, lying sizes",
       "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA binary_compressed\n" +
           std::string("\x05\0\0\0\x0c\0\0\0\x01\x02", 10)},
      {"compressed, wrong unpacked size",
       "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA binary_compressed\n" +
           std::string("\x01\0\0\0\xff\xff\xff\x7f\x00", 9)},
      {"bad VIEWPOINT", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 0\nVIEWPOINT 0 0 0 0 0 0 0\nDATA ascii\n"},
  };
  for (const auto& [what, bytes] : cases) {
    EXPECT_THROW(io::parse_pcd(bytes, "bad.pcd"), Error) << what;
  }
}

// Headers and bodies that the reader once took, each now an error (issue 11).
TEST(Pcd, IncompleteHeadersAndMismatchedBodiesAreRefused) {
  const std::string fields = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n";
  const std::string good = fields + "COUNT 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n";
  ASSERT_EQ(io::parse_pcd(good, "good.pcd").points.size(), 2u);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"no POINTS", fields + "COUNT 1 1 1\nWIDTH 2\nHEIGHT 1\nDATA ascii\n1 2 3\n4 5 6\n"},
      {"no COUNT", fields + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n"},
      {"no HEIGHT", fields + "COUNT 1 1 1\nWIDTH 2\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n"},
      {"WIDTH twice", fields + "COUNT 1 1 1\nWIDTH 2\nWIDTH 1\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n"},
      {"ascii body declared binary", fields + "COUNT 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary\n1 2 3\n4 5 6\n"},
      {"trailing bytes after binary",
       fields + "COUNT 1 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary\n" + std::string(12, '\0') + "x"},
      {"cut last ascii row", fields + "COUNT 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6.2"},
  };
  for (const auto& [what, bytes] : cases) EXPECT_THROW(io::parse_pcd(bytes, "bad.pcd"), Error) << what;
}

TEST(Pcd, OversizedHeaderIsRefused) {
  std::string bytes;
  while (bytes.size() < (2u << 20)) bytes += "# comment comment comment comment\n";
  EXPECT_THROW(io::parse_pcd(bytes, "big.pcd"), Error);
}

TEST(Pcd, EmptyCloudIsValid) {
  auto c = io::parse_pcd("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 0\nHEIGHT 1\nPOINTS 0\nDATA binary\n", "e.pcd");
  EXPECT_TRUE(c.points.empty());
  EXPECT_FALSE(c.has_viewpoint);
}

TEST(Pcd, WriteIsAtomic) {
  const fs::path path = scratch("atomic.pcd");
  io::write_file_atomically(path.string(), "old");
  io::PointCloud bad;
  bad.points.emplace_back(1, 2, 3);
  bad.rgb = {1, 2};  // mismatched: the writer must fail
  EXPECT_THROW(io::write_pcd_file(path.string(), bad), Error);
  EXPECT_EQ(io::read_file(path.string()), "old");
}

TEST(Pcd, StereoSourceLineRoundTripsAndPclSkipsIt) {
  io::PointCloud cloud;
  cloud.points.emplace_back(1.0, 2.0, 3.0);
  cloud.stereo = io::StereoSource{886.8, 0.12, 0.2};
  const fs::path path = scratch("stereo.pcd");
  io::write_pcd_file(path.string(), cloud, io::PcdEncoding::ascii);
  const io::PointCloud back = io::read_pcd(path.string());
  ASSERT_TRUE(back.stereo);
  EXPECT_EQ(back.stereo->focal_px, 886.8);
  EXPECT_EQ(back.stereo->baseline_m, 0.12);
  EXPECT_EQ(back.stereo->disparity_sigma_px, 0.2);
  pcl::PointCloud<pcl::PointXYZ> stock;
  ASSERT_EQ(pcl::io::loadPCDFile(path.string(), stock), 0);
  EXPECT_EQ(stock.size(), 1u);
  // A matcher's cloud: no disparity error known, none written.
  cloud.stereo->disparity_sigma_px = -1.0;
  io::write_pcd_file(path.string(), cloud, io::PcdEncoding::ascii);
  EXPECT_EQ(io::read_pcd(path.string()).stereo->disparity_sigma_px, -1.0);
  EXPECT_FALSE(io::parse_pcd(kHeader + "1 2 3\n4 5 6\n", "t.pcd").stereo);
  for (const std::string bad : {"# auvsurvey-stereo focal_px 0 baseline_m 0.1\n",
                                "# auvsurvey-stereo focal_px 500\n", "# auvsurvey-stereo focal_px x baseline_m 0.1\n",
                                "# auvsurvey-stereo focal_px 500 baseline_m 0.1 colour 3\n",
                                "# auvsurvey-stereo focal_px 500 baseline_m\n"})
    EXPECT_THROW(io::parse_pcd(bad + kHeader + "1 2 3\n4 5 6\n", "t.pcd"), Error) << bad;
}
