#include "auvsurvey/sensors/stereo_calibration.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/io/file.hpp"
#include "cv_eigen.hpp"

namespace auvsurvey::sensors {
namespace {

constexpr std::size_t kMaxCalibrationBytes = 4u << 20;
constexpr int kMaxNesting = 32;

}  // namespace

void detail::check_filestorage_nesting(const std::string& text, const std::string& name, const char* what) {
  // OpenCV 4.6's XML parser reads past a NUL byte into the zero page (found
  // by fuzz_imagelist); no text calibration or image list holds one.
  if (const std::size_t nul = text.find('\0'); nul != std::string::npos)
    throw Error(name, std::string(what) + " holds a NUL byte at offset " + std::to_string(nul) + ": not a text file");
  auto too_deep = [&](int depth) {
    if (depth > kMaxNesting)
      throw Error(name, std::string(what) + " nests deeper than " + std::to_string(kMaxNesting) + " levels");
  };
  // FileStorage skips a byte-order mark and white space before it looks for "<?xml".
  std::size_t first = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  while (first < text.size() && std::isspace(static_cast<unsigned char>(text[first]))) ++first;
  const bool xml = text.compare(first, 1, "<") == 0;
  if (xml) {
    int depth = 0;
    for (std::size_t i = 0; i < text.size(); ++i) {
      if (text[i] != '<') continue;
      if (text.compare(i, 4, "<!--") == 0) {
        const std::size_t end = text.find("-->", i);
        if (end == std::string::npos) throw Error(name, "unterminated XML comment");
        i = end;
        continue;
      }
      const std::size_t end = text.find('>', i);
      if (end == std::string::npos) throw Error(name, "unterminated XML tag");
      if (text[i + 1] == '/') --depth;
      else if (text[i + 1] != '?' && text[i + 1] != '!' && text[end - 1] != '/') too_deep(++depth);
      i = end;
    }
    return;
  }
  int brackets = 0;
  bool quoted = false;
  std::size_t line_start = 0;
  for (std::size_t i = 0; i <= text.size(); ++i) {
    const char c = i < text.size() ? text[i] : '\n';
    if (c == '"') quoted = !quoted;
    if (quoted) continue;
    if (c == '[' || c == '{') too_deep(++brackets);
    if (c == ']' || c == '}') --brackets;
    if (c == '\n') {
      // Block-style YAML nests by indentation and by "- - -" runs.
      std::size_t j = line_start, indent = 0, dashes = 0;
      while (j < i && (text[j] == ' ' || text[j] == '-' || text[j] == '\t')) {
        if (text[j] == '-') ++dashes;
        ++indent;
        ++j;
      }
      if (indent > 4 * kMaxNesting || dashes > static_cast<std::size_t>(kMaxNesting))
        throw Error(name, std::string(what) + " nests deeper than " + std::to_string(kMaxNesting) + " levels");
      line_start = i + 1;
    }
  }
}

namespace {

bool all_finite(const cv::Mat& m) {
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c)
      if (!std::isfinite(m.at<double>(r, c))) return false;
  return true;
}

template <typename Derived>
cv::Mat to_cv(const Eigen::MatrixBase<Derived>& e) {
  cv::Mat m(static_cast<int>(e.rows()), static_cast<int>(e.cols()), CV_64F);
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) m.at<double>(r, c) = e(r, c);
  return m;
}

cv::Mat to_cv(const std::vector<double>& d) {
  cv::Mat m(1, static_cast<int>(d.size()), CV_64F);
  for (std::size_t i = 0; i < d.size(); ++i) m.at<double>(0, static_cast<int>(i)) = d[i];
  return m;
}

StereoCalibration parse_filestorage(const std::string& text, const std::string& name, double unit) {
  detail::check_filestorage_nesting(text, name, "calibration");
  StereoCalibration calib;
  try {
    cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    if (!fs.isOpened()) throw Error(name, "not a readable OpenCV FileStorage calibration");
    auto matrix = [&](const char* key, int rows, int cols) -> std::optional<cv::Mat> {
      cv::FileNode node = fs[key];
      if (node.empty() || node.isNone()) return std::nullopt;
      if (!node.isMap()) throw Error(name, std::string(key) + " is not an OpenCV matrix");
      // cv::read allocates rows x cols before it looks at the data.
      const cv::FileNode r = node["rows"], c = node["cols"];
      if (!r.isInt() || !c.isInt() || static_cast<int>(r) < 1 || static_cast<int>(c) < 1 || static_cast<int>(r) > 16 ||
          static_cast<int>(c) > 16)
        throw Error(name, std::string(key) + " must be a matrix of 1 to 16 rows and columns");
      cv::Mat m;
      node >> m;
      if (m.empty()) throw Error(name, std::string(key) + " is an empty matrix");
      if (m.channels() != 1) throw Error(name, std::string(key) + " has more than one channel");
      m.convertTo(m, CV_64F);
      if (rows > 0 && cols > 0 && (m.rows != rows || m.cols != cols)) {
        if (!(rows == 3 && cols == 1 && m.rows == 1 && m.cols == 3))
          throw Error(name, std::string(key) + " is " + std::to_string(m.rows) + " x " + std::to_string(m.cols) +
                                ", expected " + std::to_string(rows) + " x " + std::to_string(cols));
        m = m.t();
      }
      if (!all_finite(m)) throw Error(name, std::string(key) + " holds a value that is not a finite number");
      return m;
    };
    auto distortion = [&](const char* key) -> std::optional<std::vector<double>> {
      auto m = matrix(key, 0, 0);
      if (!m) return std::nullopt;
      const int n = static_cast<int>(m->total());
      if ((m->rows != 1 && m->cols != 1) || (n != 4 && n != 5 && n != 8 && n != 12 && n != 14))
        throw Error(name, std::string(key) + " must hold 4, 5, 8, 12 or 14 distortion coefficients");
      return std::vector<double>(m->begin<double>(), m->end<double>());
    };
    auto M1 = matrix("M1", 3, 3), M2 = matrix("M2", 3, 3), R = matrix("R", 0, 0), T = matrix("T", 3, 1);
    auto D1 = distortion("D1"), D2 = distortion("D2");
    auto R1 = matrix("R1", 3, 3), R2 = matrix("R2", 3, 3), P1 = matrix("P1", 3, 4), P2 = matrix("P2", 3, 4);
    const bool any_intrinsics = M1 || M2 || D1 || D2, any_extrinsics = R || T;
    const bool any_rect = R1 || R2 || P1 || P2;
    auto require = [&](bool present, const char* key, const char* group) {
      if (!present) throw Error(name, std::string("calibration has ") + group + " but no " + key);
    };
    if (any_intrinsics || any_extrinsics) {
      require(M1.has_value(), "M1", "raw camera matrices");
      require(M2.has_value(), "M2", "raw camera matrices");
      require(D1.has_value(), "D1", "raw camera matrices");
      require(D2.has_value(), "D2", "raw camera matrices");
      calib.has_intrinsics = true;
      calib.M1 = detail::to_eigen<3, 3>(*M1);
      calib.M2 = detail::to_eigen<3, 3>(*M2);
      calib.D1 = *D1;
      calib.D2 = *D2;
      if (any_extrinsics || !any_rect) {
        require(R.has_value(), "R", "raw camera matrices");
        require(T.has_value(), "T", "raw camera matrices");
        cv::Mat rotation = *R;
        if (rotation.total() == 3) cv::Rodrigues(rotation.reshape(1, 3), rotation);
        if (rotation.rows != 3 || rotation.cols != 3) throw Error(name, "R must be 3 x 3 (or a 3-vector)");
        calib.has_extrinsics = true;
        calib.R = detail::to_eigen<3, 3>(rotation);
        calib.T = detail::to_eigen<3, 1>(*T) * unit;
      }
    }
    if (any_rect) {
      require(R1.has_value(), "R1", "rectification matrices");
      require(R2.has_value(), "R2", "rectification matrices");
      require(P1.has_value(), "P1", "rectification matrices");
      require(P2.has_value(), "P2", "rectification matrices");
      calib.has_rectification = true;
      calib.R1 = detail::to_eigen<3, 3>(*R1);
      calib.R2 = detail::to_eigen<3, 3>(*R2);
      calib.P1 = detail::to_eigen<3, 4>(*P1);
      calib.P2 = detail::to_eigen<3, 4>(*P2);
      calib.P2(0, 3) *= unit;
      calib.P2(1, 3) *= unit;
      calib.P1(0, 3) *= unit;
    }
    if (!calib.has_intrinsics && !calib.has_rectification)
      throw Error(name, "calibration holds neither M1 D1 M2 D2 R T nor R1 R2 P1 P2");
    // A size that is there but not a positive whole number (nan, abc, 0,
    // 1e400, empty) is an error, not a reason to skip the image-size check.
    const std::vector<std::string> present = fs.root().keys();
    auto image_side = [&](std::initializer_list<const char*> keys, int& side) {
      for (const char* key : keys) {
        if (std::find(present.begin(), present.end(), key) == present.end()) continue;
        cv::FileNode n = fs[key];
        if (!n.isInt() || static_cast<int>(n) < 1 || static_cast<int>(n) > (1 << 15))
          throw Error(name, std::string(key) + " must be a whole number of pixels, 1 to 32768");
        side = static_cast<int>(n);
      }
    };
    image_side({"image_width", "width", "imageWidth"}, calib.width);
    image_side({"image_height", "height", "imageHeight"}, calib.height);
  } catch (const cv::Exception& e) {
    throw Error(name, "malformed OpenCV FileStorage calibration: " + e.err);
  } catch (const std::logic_error& e) {
    // OpenCV's parser lets some malformed files through to std::string
    // (std::length_error, found by fuzz_calibration).
    throw Error(name, std::string("malformed OpenCV FileStorage calibration: ") + e.what());
  }
  if (calib.width < 0 || calib.height < 0 || calib.width > (1 << 15) || calib.height > (1 << 15))
    throw Error(name, "image size in the calibration is out of range");
  return calib;
}

// Middlebury's "cam0=[f 0 cx; 0 f cy; 0 0 1]".
Eigen::Matrix3d parse_bracket_matrix(const std::string& value, const std::string& name, long line) {
  std::string body = value;
  if (body.size() < 2 || body.front() != '[' || body.back() != ']')
    throw Error(name, line, "camera matrix must be written [a b c; d e f; g h i]");
  body = body.substr(1, body.size() - 2);
  std::replace(body.begin(), body.end(), ';', ' ');
  std::istringstream in(body);
  std::vector<double> v;
  std::string tok;
  while (in >> tok) {
    auto d = io::parse_double(tok);
    if (!d || !std::isfinite(*d)) throw Error(name, line, "'" + tok + "' is not a finite number");
    v.push_back(*d);
  }
  if (v.size() != 9) throw Error(name, line, "camera matrix must hold 9 numbers");
  Eigen::Matrix3d m;
  m << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
  return m;
}

StereoCalibration parse_middlebury(const std::string& text, const std::string& name, double unit) {
  std::map<std::string, std::pair<std::string, long>> values;
  std::istringstream in(text);
  std::string raw;
  long line = 0;
  while (std::getline(in, raw)) {
    ++line;
    while (!raw.empty() && (raw.back() == '\r' || raw.back() == ' ')) raw.pop_back();
    if (raw.empty()) continue;
    const auto eq = raw.find('=');
    if (eq == std::string::npos) throw Error(name, line, "expected key=value");
    values[raw.substr(0, eq)] = {raw.substr(eq + 1), line};
  }
  auto number = [&](const char* key, bool required) -> std::optional<double> {
    auto it = values.find(key);
    if (it == values.end()) {
      if (required) throw Error(name, std::string("Middlebury calibration has no ") + key);
      return std::nullopt;
    }
    auto d = io::parse_double(it->second.first);
    if (!d || !std::isfinite(*d)) throw Error(name, it->second.second, std::string(key) + " is not a finite number");
    return d;
  };
  for (const char* key : {"cam0", "cam1"})
    if (!values.count(key)) throw Error(name, std::string("Middlebury calibration has no ") + key);
  StereoCalibration calib;
  calib.M1 = parse_bracket_matrix(values["cam0"].first, name, values["cam0"].second);
  calib.M2 = parse_bracket_matrix(values["cam1"].first, name, values["cam1"].second);
  const double baseline = *number("baseline", true) * unit;
  const double doffs = number("doffs", false).value_or(calib.M2(0, 2) - calib.M1(0, 2));
  // A size of 0 would turn the image-size check off: a size given must be a
  // whole positive number of pixels.
  for (auto [key, field] : {std::pair{"width", &calib.width}, {"height", &calib.height}})
    if (auto v = number(key, false)) {
      if (!(*v >= 1.0 && *v <= (1 << 15) && std::floor(*v) == *v))
        throw Error(name, values[key].second, std::string(key) + " must be a whole number of pixels, 1 to 32768");
      *field = static_cast<int>(*v);
    }
  if (auto n = number("ndisp", false)) calib.ndisp = static_cast<int>(std::clamp(*n, 0.0, 65536.0));
  calib.has_intrinsics = true;
  calib.D1.assign(5, 0.0);
  calib.D2.assign(5, 0.0);
  calib.has_extrinsics = true;
  calib.T = Eigen::Vector3d(-baseline, 0.0, 0.0);
  calib.has_rectification = true;
  calib.P1.block<3, 3>(0, 0) = calib.M1;
  calib.P2.block<3, 3>(0, 0) = calib.M1;
  calib.P2(0, 2) = calib.M1(0, 2) + doffs;
  calib.M2 = calib.P2.block<3, 3>(0, 0);
  calib.P2(0, 3) = -calib.M1(0, 0) * baseline;
  if (calib.width < 0 || calib.height < 0 || calib.width > (1 << 15) || calib.height > (1 << 15))
    throw Error(name, "image size in the calibration is out of range");
  return calib;
}

bool near(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() <= 1e-9 * std::max(1.0, b.cwiseAbs().maxCoeff());
}

}  // namespace

CameraModel RectifiedGeometry::camera() const {
  CameraModel c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = f;
  c.cx = cx;
  c.cy = cy;
  c.baseline = baseline;
  return c;
}

StereoCalibration parse_stereo_calibration(const std::string& text, const std::string& name, double unit_to_metres) {
  if (text.empty()) throw Error(name, "empty calibration file");
  if (text.size() > kMaxCalibrationBytes) throw Error(name, "calibration file is implausibly large");
  if (text.find('\0') != std::string::npos) throw Error(name, "calibration is not text");
  std::size_t start = text.find_first_not_of(" \t\r\n");
  const std::string body = text.substr(start == std::string::npos ? text.size() : start);
  if (body.compare(0, 5, "cam0=") == 0 || body.find("\ncam1=") != std::string::npos)
    return parse_middlebury(body, name, unit_to_metres > 0.0 ? unit_to_metres : 1e-3);
  if (body.compare(0, 5, "%YAML") == 0 || body.compare(0, 5, "<?xml") == 0 || body.compare(0, 15, "<opencv_storage") == 0 ||
      body.compare(0, 1, "{") == 0)
    return parse_filestorage(body, name, unit_to_metres > 0.0 ? unit_to_metres : 1.0);
  throw Error(name, "not a stereo calibration (OpenCV FileStorage YAML/XML or Middlebury calib.txt)");
}

double length_unit_to_metres(const std::string& unit) {
  if (unit == "auto") return 0.0;
  if (unit == "m") return 1.0;
  if (unit == "cm") return 0.01;
  if (unit == "mm") return 0.001;
  if (unit == "in") return 0.0254;
  throw UsageError("unknown length unit '" + unit + "' (m, cm, mm, in or auto)");
}

StereoCalibration read_stereo_calibration(const std::string& path, double unit_to_metres) {
  return parse_stereo_calibration(io::read_file(path, kMaxCalibrationBytes + 1), display_name(path), unit_to_metres);
}

void complete_rectification(StereoCalibration& calib, int width, int height, const std::string& name) {
  if ((calib.width && calib.width != width) || (calib.height && calib.height != height))
    throw Error(name, "calibration is for " + std::to_string(calib.width) + " x " + std::to_string(calib.height) +
                          " images, the images are " + std::to_string(width) + " x " + std::to_string(height));
  calib.width = width;
  calib.height = height;
  if (calib.has_rectification) return;
  if (!calib.has_intrinsics || !calib.has_extrinsics)
    throw Error(name, "calibration needs M1 D1 M2 D2 R T to rectify the images");
  cv::Mat R1, R2, P1, P2, Q;
  try {
    cv::stereoRectify(to_cv(calib.M1), to_cv(calib.D1), to_cv(calib.M2), to_cv(calib.D2), cv::Size(width, height),
                      to_cv(calib.R), to_cv(calib.T), R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, 0.0);
  } catch (const cv::Exception& e) {
    throw Error(name, "stereoRectify failed on this calibration: " + e.err);
  }
  if (!all_finite(R1) || !all_finite(R2) || !all_finite(P1) || !all_finite(P2))
    throw Error(name, "rectification of this calibration is degenerate");
  calib.R1 = detail::to_eigen<3, 3>(R1);
  calib.R2 = detail::to_eigen<3, 3>(R2);
  calib.P1 = detail::to_eigen<3, 4>(P1);
  calib.P2 = detail::to_eigen<3, 4>(P2);
  calib.has_rectification = true;
}

bool needs_rectification(const StereoCalibration& calib) {
  if (!calib.has_intrinsics) return false;
  for (const auto* d : {&calib.D1, &calib.D2})
    for (double v : *d)
      if (v != 0.0) return true;
  if (!calib.has_rectification) return true;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  return !near(calib.R1, I) || !near(calib.R2, I) || !near(calib.P1.block<3, 3>(0, 0), calib.M1) ||
         !near(calib.P2.block<3, 3>(0, 0), calib.M2);
}

RectifiedGeometry rectified_geometry(const StereoCalibration& calib, const std::string& name) {
  if (!calib.has_rectification) throw Error(name, "calibration has no rectification (R1 R2 P1 P2)");
  RectifiedGeometry g;
  g.width = calib.width;
  g.height = calib.height;
  g.f = calib.P1(0, 0);
  g.cx = calib.P1(0, 2);
  g.cy = calib.P1(1, 2);
  g.doffs = calib.P2(0, 2) - calib.P1(0, 2);
  if (!(g.f > 0.0 && g.f < 1e6)) throw Error(name, "rectified focal length P1(0,0) is not a plausible positive number");
  if (std::abs(calib.P1(1, 1) - g.f) > 1e-6 * g.f || std::abs(calib.P2(0, 0) - g.f) > 1e-6 * g.f)
    throw Error(name, "P1 and P2 do not share one focal length: not a rectified pair");
  if (std::abs(calib.P2(1, 3)) > 1e-9 * g.f || std::abs(calib.P2(1, 2) - g.cy) > 1e-6 * g.f)
    throw Error(name, "vertical stereo (P2 row offset) is not supported");
  g.baseline = -calib.P2(0, 3) / calib.P2(0, 0);
  if (!std::isfinite(g.baseline) || g.baseline <= 0.0)
    throw Error(name, "baseline " + human_number(g.baseline) +
                          " m is not positive: is the right camera to the right of the left one?");
  if (g.baseline < 1e-4 || g.baseline > 100.0)
    throw Error(name, "baseline of " + human_number(g.baseline) +
                          " m is absurd (expected 0.1 mm to 100 m; check the units of T)");
  if (!std::isfinite(g.doffs) || std::abs(g.doffs) > 1e5) throw Error(name, "principal points are absurd");
  return g;
}

StereoCalibration ideal_calibration(const CameraModel& camera) {
  StereoCalibration c;
  c.width = camera.width;
  c.height = camera.height;
  c.has_intrinsics = true;
  c.M1 << camera.fx, 0.0, camera.cx, 0.0, camera.fy, camera.cy, 0.0, 0.0, 1.0;
  c.M2 = c.M1;
  c.D1.assign(5, 0.0);
  c.D2.assign(5, 0.0);
  c.has_extrinsics = true;
  c.T = Eigen::Vector3d(-camera.baseline, 0.0, 0.0);
  c.has_rectification = true;
  c.P1.block<3, 3>(0, 0) = c.M1;
  c.P2.block<3, 3>(0, 0) = c.M1;
  c.P2(0, 3) = -camera.fx * camera.baseline;
  return c;
}

void write_stereo_calibration(const std::string& path, const StereoCalibration& calib) {
  if (!calib.has_intrinsics || !calib.has_extrinsics || !calib.has_rectification)
    throw Error(path, "calibration to write is incomplete");
  const RectifiedGeometry g = rectified_geometry(calib, path);
  Eigen::Matrix4d Q = Eigen::Matrix4d::Zero();
  const double tx = -g.baseline;
  Q(0, 0) = Q(1, 1) = 1.0;
  Q(0, 3) = -g.cx;
  Q(1, 3) = -g.cy;
  Q(2, 3) = g.f;
  Q(3, 2) = -1.0 / tx;
  Q(3, 3) = -g.doffs / tx;
  std::string text;
  try {
    cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    fs << "image_width" << calib.width << "image_height" << calib.height;
    fs << "M1" << to_cv(calib.M1) << "D1" << to_cv(calib.D1) << "M2" << to_cv(calib.M2) << "D2" << to_cv(calib.D2);
    fs << "R" << to_cv(calib.R) << "T" << to_cv(calib.T);
    fs << "R1" << to_cv(calib.R1) << "R2" << to_cv(calib.R2) << "P1" << to_cv(calib.P1) << "P2" << to_cv(calib.P2);
    fs << "Q" << to_cv(Q);
    text = fs.releaseAndGetString();
  } catch (const cv::Exception& e) {
    throw Error(path, "cannot write the calibration: " + e.err);
  }
  io::write_file_atomically(path, text);
}

}  // namespace auvsurvey::sensors
