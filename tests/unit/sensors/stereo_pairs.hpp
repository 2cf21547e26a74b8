#pragma once
// What the stereo tests build their synthetic rectified pairs from.
#include <cstdint>
#include <random>

#include <opencv2/imgproc.hpp>

#include "auvsurvey/sensors/image.hpp"
#include "auvsurvey/sensors/stereo.hpp"

namespace auvsurvey::unit {

// A grey image as the RGB image the matcher takes.
inline sensors::Image8 rgb_of(const cv::Mat& grey) {
  sensors::Image8 img;
  img.width = grey.cols;
  img.height = grey.rows;
  img.channels = 3;
  cv::Mat rgb;
  cv::cvtColor(grey, rgb, cv::COLOR_GRAY2RGB);
  img.pixels.assign(rgb.data, rgb.data + rgb.total() * 3);
  return img;
}

// Seeded random grey texture, slightly blurred, 64 columns wider than the
// views cut from it (room for their disparities).
inline cv::Mat random_texture(int width, int height, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> grey(0, 255);
  cv::Mat texture(height, width + 64, CV_8UC1);
  for (int y = 0; y < texture.rows; ++y)
    for (int x = 0; x < texture.cols; ++x) texture.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(grey(rng));
  cv::GaussianBlur(texture, texture, cv::Size(0, 0), 0.8);
  return texture;
}

// SGBM over 32 disparities: enough for the tests' pairs, and fast.
inline sensors::MatcherOptions small_matcher() {
  sensors::MatcherOptions m;
  m.num_disparities = 32;
  return m;
}

}  // namespace auvsurvey::unit
