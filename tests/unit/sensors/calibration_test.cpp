#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/sensors/chessboard.hpp"
#include "auvsurvey/sensors/stereo_calibration.hpp"

using namespace auvsurvey;
using namespace auvsurvey::sensors;

namespace {

const char* kMiddlebury =
    "cam0=[994.978 0 311.193; 0 994.978 254.877; 0 0 1]\n"
    "cam1=[994.978 0 342.279; 0 994.978 254.877; 0 0 1]\n"
    "doffs=31.086\nbaseline=193.001\nwidth=741\nheight=500\nndisp=64\n";

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("auvsurvey-calib-" + std::to_string(::getpid()) + "-" + name)).string();
}

// A raw (unrectified) calibration as stereoCalibrate would give it.
std::string raw_yaml(const std::string& t = "[ -0.12, 0.002, 0.001 ]", const std::string& m1_first = "800.") {
  return "%YAML:1.0\n---\n"
         "M1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ " + m1_first + ", 0., 320., 0., 800., 240., 0., 0., 1. ]\n"
         "D1: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ -0.1, 0.01, 0., 0., 0. ]\n"
         "M2: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 805., 0., 318., 0., 805., 243., 0., 0., 1. ]\n"
         "D2: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ -0.12, 0.02, 0., 0., 0. ]\n"
         "R: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 0.9998, -0.0175, 0., 0.0175, 0.9998, 0., 0., 0., 1. ]\n"
         "T: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: " + t + "\n";
}

}  // namespace

TEST(Calibration, MiddleburyGivesItsGeometryInMetres) {
  const StereoCalibration c = parse_stereo_calibration(kMiddlebury, "calib.txt");
  EXPECT_FALSE(needs_rectification(c));
  EXPECT_EQ(c.ndisp, 64);
  const RectifiedGeometry g = rectified_geometry(c, "calib.txt");
  EXPECT_DOUBLE_EQ(g.f, 994.978);
  EXPECT_DOUBLE_EQ(g.cx, 311.193);
  EXPECT_NEAR(g.doffs, 31.086, 1e-9);
  EXPECT_NEAR(g.baseline, 0.193001, 1e-12);
  // Middlebury's own formula: Z = baseline * f / (d + doffs).
  EXPECT_NEAR(g.depth(40.0), 0.193001 * 994.978 / (40.0 + 31.086), 1e-12);
}

TEST(Calibration, RawCalibrationIsRectifiedByStereoRectify) {
  StereoCalibration c = parse_stereo_calibration(raw_yaml(), "raw.yml");
  EXPECT_TRUE(c.has_intrinsics);
  EXPECT_FALSE(c.has_rectification);
  EXPECT_TRUE(needs_rectification(c));
  complete_rectification(c, 640, 480, "raw.yml");
  const RectifiedGeometry g = rectified_geometry(c, "raw.yml");
  EXPECT_NEAR(g.baseline, std::sqrt(0.12 * 0.12 + 0.002 * 0.002 + 0.001 * 0.001), 1e-9);
  EXPECT_NEAR(g.doffs, 0.0, 1e-9);  // zero disparity at infinity
  // Rectified rotations are rotations.
  EXPECT_NEAR((c.R1 * c.R1.transpose() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-9);
  EXPECT_THROW(complete_rectification(c, 641, 480, "raw.yml"), Error);  // size differs from the calibration's
}

TEST(Calibration, WrittenYamlReadsBackAndIsOpenCvReadable) {
  StereoCalibration c = parse_stereo_calibration(raw_yaml(), "raw.yml");
  complete_rectification(c, 640, 480, "raw.yml");
  const std::string path = temp_path("out.yml");
  write_stereo_calibration(path, c);
  const StereoCalibration back = read_stereo_calibration(path);
  EXPECT_NEAR((back.M1 - c.M1).norm(), 0.0, 1e-9);
  EXPECT_NEAR((back.P2 - c.P2).norm(), 0.0, 1e-9);
  EXPECT_NEAR((back.R1 - c.R1).norm(), 0.0, 1e-12);
  EXPECT_EQ(back.width, 640);
  cv::FileStorage fs(path, cv::FileStorage::READ);
  cv::Mat Q;
  fs["Q"] >> Q;
  ASSERT_EQ(Q.rows, 4);
  // OpenCV's Q: W = -d / Tx + (cx - cx') / Tx with Tx = -baseline.
  EXPECT_NEAR(Q.at<double>(3, 2), 1.0 / rectified_geometry(c, "c").baseline, 1e-9);
  std::filesystem::remove(path);
}

TEST(Calibration, XmlFileStorageReadsLikeYaml) {
  StereoCalibration c = parse_stereo_calibration(raw_yaml(), "raw.yml");
  complete_rectification(c, 640, 480, "raw.yml");
  const std::string yml = temp_path("c.yml"), xml = temp_path("c.xml");
  write_stereo_calibration(yml, c);
  {
    // Re-save every matrix through OpenCV as XML.
    cv::FileStorage in(yml, cv::FileStorage::READ), out(xml, cv::FileStorage::WRITE);
    for (const char* key : {"M1", "D1", "M2", "D2", "R", "T", "R1", "R2", "P1", "P2", "Q"}) {
      cv::Mat m;
      in[key] >> m;
      out << key << m;
    }
  }
  const StereoCalibration back = read_stereo_calibration(xml);
  EXPECT_NEAR((back.P2 - c.P2).norm(), 0.0, 1e-9);
  EXPECT_NEAR((back.R1 - c.R1).norm(), 0.0, 1e-12);
  EXPECT_EQ(back.D1.size(), 5u);
  std::filesystem::remove(yml);
  std::filesystem::remove(xml);
}

TEST(Calibration, IdealCalibrationNeedsNoRemap) {
  const CameraModel cam = CameraModel::from_fov(256, 192, 60.0 * M_PI / 180.0, 0.12);
  const StereoCalibration c = ideal_calibration(cam);
  EXPECT_FALSE(needs_rectification(c));
  const RectifiedGeometry g = rectified_geometry(c, "ideal");
  EXPECT_DOUBLE_EQ(g.f, cam.fx);
  EXPECT_DOUBLE_EQ(g.baseline, 0.12);
  EXPECT_DOUBLE_EQ(g.doffs, 0.0);
}

TEST(Calibration, BadCalibrationsAreOneLineErrors) {
  EXPECT_THROW(parse_stereo_calibration("", "e"), Error);
  EXPECT_THROW(parse_stereo_calibration("hello", "e"), Error);
  // A matrix missing.
  std::string no_d2 = raw_yaml();
  no_d2.erase(no_d2.find("D2:"), no_d2.find("R:") - no_d2.find("D2:"));
  EXPECT_THROW(parse_stereo_calibration(no_d2, "e"), Error);
  // NaN inside a matrix.
  EXPECT_THROW(parse_stereo_calibration(raw_yaml("[ -0.12, 0.002, 0.001 ]", ".nan"), "e"), Error);
  // Absurd baselines: 120 m (T in mm read as metres) and zero.
  StereoCalibration big = parse_stereo_calibration(raw_yaml("[ -120., 0., 0. ]"), "e");
  complete_rectification(big, 640, 480, "e");
  EXPECT_THROW(rectified_geometry(big, "e"), Error);
  std::string zero = kMiddlebury;
  zero.replace(zero.find("baseline=193.001"), 16, "baseline=0");
  EXPECT_THROW(rectified_geometry(parse_stereo_calibration(zero, "e"), "e"), Error);
  // Malformed FileStorage: OpenCV throws, we report.
  EXPECT_THROW(parse_stereo_calibration("%YAML:1.0\n---\nM1: !!opencv-matrix\n   rows: [[[\n", "e"), Error);
  EXPECT_THROW(parse_stereo_calibration("<?xml version=\"1.0\"?>\n<opencv_storage>\n<M1 type_id=", "e"), Error);
  // A matrix header claiming 10^10 elements: refused before OpenCV allocates them.
  std::string huge = raw_yaml();
  huge.replace(huge.find("rows: 3"), 7, "rows: 100000");
  huge.replace(huge.find("cols: 3"), 7, "cols: 100000");
  EXPECT_THROW(parse_stereo_calibration(huge, "e"), Error);
  // Middlebury with a short matrix.
  EXPECT_THROW(parse_stereo_calibration("cam0=[1 2 3]\ncam1=[1 0 0; 0 1 0; 0 0 1]\nbaseline=1\n", "e"), Error);
}

TEST(Calibration, DeepNestingIsRefusedBeforeOpenCvSeesIt) {
  // OpenCV 4.6's parsers recurse per level and overflow the stack on this.
  EXPECT_THROW(parse_stereo_calibration("%YAML:1.0\n---\na: " + std::string(100000, '[') + "\n", "e"), Error);
  EXPECT_THROW(parse_stereo_calibration("{" + std::string(100000, '{'), "e"), Error);
  std::string xml = "<?xml version=\"1.0\"?>\n<opencv_storage>\n";
  for (int i = 0; i < 100000; ++i) xml += "<a>";
  EXPECT_THROW(parse_stereo_calibration(xml, "e"), Error);
  std::string yaml = "%YAML:1.0\n---\n";
  for (int i = 0; i < 1000; ++i) yaml += std::string(i, ' ') + "k" + std::to_string(i) + ":\n";
  EXPECT_THROW(parse_stereo_calibration(yaml, "e"), Error);
}

TEST(Chessboard, OpenCvSamplePairs) {
  const std::string list = std::string(AUVSURVEY_SHARED_DATA) + "/stereo-opencv-chessboard/stereo_calib.xml";
  if (!std::filesystem::exists(list)) GTEST_SKIP() << "needs ../shared/data";
  ChessboardOptions options;
  options.square_size = 0.025;
  const auto pairs = read_image_list(list);
  ASSERT_EQ(pairs.size(), 13u);
  const ChessboardCalibration r = calibrate_chessboard(pairs, options);
  // Pair 02 has a mis-detected corner (view RMS 1.27 px): dropped, then 0.32 px.
  EXPECT_EQ(r.pairs_used + r.outliers.size(), 13u);
  EXPECT_EQ(r.outliers.size(), 1u);
  EXPECT_LT(r.rms_px, 0.4);
  EXPECT_GT(r.rms_px, 0.2);
  EXPECT_NEAR(r.calibration.M1(0, 0), 530.0, 5.0);
  EXPECT_LT(r.mean_row_error_px, 0.3);
  // The rectified pair is one a stereo matcher can use.
  const RectifiedGeometry g = rectified_geometry(r.calibration, "chessboard");
  EXPECT_GT(g.baseline, 0.01);
  EXPECT_LT(g.baseline, 1.0);
}

TEST(Chessboard, BadListsAreErrors) {
  const std::string path = temp_path("list.xml");
  std::ofstream(path) << "<?xml version=\"1.0\"?>\n<opencv_storage>\n<imagelist>\n\"a.jpg\"\n</imagelist>\n</opencv_storage>\n";
  EXPECT_THROW(read_image_list(path), Error);  // odd count
  std::ofstream(path) << "<?xml version=\"1.0\"?>\n<opencv_storage>\n<other>1</other>\n</opencv_storage>\n";
  EXPECT_THROW(read_image_list(path), Error);
  std::ofstream(path) << std::string(50000, '[');
  EXPECT_THROW(read_image_list(path), Error);
  std::filesystem::remove(path);
  ChessboardOptions bad;
  EXPECT_THROW(bad.validate(), UsageError);  // no square size
}

TEST(Calibration, TranslationsInInches) {
  EXPECT_DOUBLE_EQ(length_unit_to_metres("in"), 0.0254);
  EXPECT_DOUBLE_EQ(length_unit_to_metres("mm"), 0.001);
  EXPECT_DOUBLE_EQ(length_unit_to_metres("auto"), 0.0);
  EXPECT_THROW(length_unit_to_metres("ft"), UsageError);
  // Middlebury's baseline of 193.001 read as inches instead of millimetres.
  const StereoCalibration c = parse_stereo_calibration(kMiddlebury, "calib.txt", length_unit_to_metres("in"));
  EXPECT_NEAR(rectified_geometry(c, "calib.txt").baseline, 193.001 * 0.0254, 1e-9);
}
