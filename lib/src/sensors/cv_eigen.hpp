#pragma once
// OpenCV matrices to Eigen through OpenCV's own converter, with the size
// checked first (cv::cv2eigen checks it only in debug builds). Private to the
// sensors stage.

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include <string>

#include "auvsurvey/core/error.hpp"

namespace auvsurvey::sensors::detail {

// OpenCV 4.6's FileStorage parsers recurse once per nesting level and
// overflow the stack on deeply nested input, and the XML one crashes on a NUL
// byte: throws Error when `text` (XML, YAML or JSON) nests too deep or holds
// a NUL byte.
void check_filestorage_nesting(const std::string& text, const std::string& name, const char* what);

template <int R, int C>
Eigen::Matrix<double, R, C> to_eigen(const cv::Mat& m) {
  if (m.rows != R || m.cols != C || m.channels() != 1)
    throw Error("expected a " + std::to_string(R) + " x " + std::to_string(C) + " matrix, got " +
                std::to_string(m.rows) + " x " + std::to_string(m.cols));
  Eigen::Matrix<double, R, C> e;
  cv::cv2eigen(m, e);
  return e;
}

}  // namespace auvsurvey::sensors::detail
