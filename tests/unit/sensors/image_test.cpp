#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/sensors/image.hpp"

using namespace auvsurvey;
using namespace auvsurvey::sensors;

namespace {

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("auvsurvey-sensors-" + std::to_string(::getpid()) + "-" + name)).string();
}

std::string pfm_bytes(int w, int h, double scale, const std::vector<float>& bottom_to_top) {
  std::string s = "Pf\n" + std::to_string(w) + " " + std::to_string(h) + "\n" + std::to_string(scale) + "\n";
  for (float v : bottom_to_top) {
    unsigned char b[4];
    std::memcpy(b, &v, 4);
    if (scale > 0) std::swap(b[0], b[3]), std::swap(b[1], b[2]);
    s.append(reinterpret_cast<char*>(b), 4);
  }
  return s;
}

}  // namespace

TEST(Pfm, RowsRunBottomToTopInEitherByteOrder) {
  for (double scale : {-1.0, 1.0}) {
    const FloatImage img = parse_pfm(pfm_bytes(2, 2, scale, {1, 2, 3, 4}), "t.pfm");
    ASSERT_EQ(img.width, 2);
    ASSERT_EQ(img.height, 2);
    EXPECT_EQ(img.at(0, 1), 1.0f);  // first stored row is the bottom one
    EXPECT_EQ(img.at(1, 1), 2.0f);
    EXPECT_EQ(img.at(0, 0), 3.0f);
    EXPECT_EQ(img.at(1, 0), 4.0f);
  }
}

TEST(Pfm, RoundTripKeepsValuesAndMarksMissingAsInfinity) {
  FloatImage img;
  img.width = 3;
  img.height = 2;
  img.values = {0.5f, 1.25f, std::numeric_limits<float>::quiet_NaN(), -7.0f, 1e6f, 3.0f};
  const std::string path = temp_path("rt.pfm");
  write_pfm(path, img);
  const FloatImage back = read_pfm(path);
  std::filesystem::remove(path);
  ASSERT_EQ(back.values.size(), img.values.size());
  for (std::size_t i = 0; i < img.values.size(); ++i) {
    if (std::isnan(img.values[i])) EXPECT_TRUE(std::isinf(back.values[i]));
    else EXPECT_EQ(back.values[i], img.values[i]);
  }
}

TEST(Pfm, MalformedFilesAreErrors) {
  EXPECT_THROW(parse_pfm("", "e"), Error);
  EXPECT_THROW(parse_pfm("P6\n1 1\n255\nabc", "e"), Error);
  EXPECT_THROW(parse_pfm("Pf\n2 2\n-1.0\nabc", "e"), Error);                // truncated raster
  EXPECT_THROW(parse_pfm("Pf\n100000 100000\n-1.0\n", "e"), Error);        // absurd size, nothing allocated
  EXPECT_THROW(parse_pfm("Pf\n-2 2\n-1.0\n", "e"), Error);
  EXPECT_THROW(parse_pfm("Pf\n1 1\nnan\n1234", "e"), Error);
  EXPECT_THROW(parse_pfm("Pf\n1 1\n0\n1234", "e"), Error);
  EXPECT_THROW(parse_pfm("Pf\n1x 1\n-1\n1234", "e"), Error);
  EXPECT_NO_THROW(parse_pfm("Pf\n1 1\n-1\n1234", "e"));
}

TEST(Image, PngRoundTripIsExact) {
  Image8 img;
  img.width = 5;
  img.height = 3;
  img.channels = 3;
  for (int i = 0; i < 45; ++i) img.pixels.push_back(static_cast<std::uint8_t>(i * 5));
  const std::string path = temp_path("rt.png");
  write_image(path, img);
  const Image8 back = read_image(path);
  std::filesystem::remove(path);
  EXPECT_EQ(back.width, 5);
  EXPECT_EQ(back.height, 3);
  EXPECT_EQ(back.pixels, img.pixels);  // R, G, B order kept
}

TEST(Image, BadFilesAreErrorsNotCrashes) {
  const std::string path = temp_path("bad.png");
  auto write = [&](const std::string& bytes) {
    std::ofstream(path, std::ios::binary) << bytes;
  };
  write("");
  EXPECT_THROW(read_image(path), Error);
  write("hello, not an image");
  EXPECT_THROW(read_image(path), Error);
  // A PNG header claiming 100000 x 100000 pixels.
  std::string png("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR\0\x01\x86\xa0\0\x01\x86\xa0\x08\x02\0\0\0\0\0\0\0", 33);
  write(png);
  EXPECT_THROW(read_image(path), Error);
  // A valid image cut short.
  Image8 img;
  img.width = img.height = 64;
  img.channels = 3;
  img.pixels.assign(64 * 64 * 3, 0);
  for (std::size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = static_cast<std::uint8_t>((i * 7919) % 251);
  write_image(path, img);
  std::filesystem::resize_file(path, std::filesystem::file_size(path) / 2);
  EXPECT_THROW(read_image(path), Error);
  write(std::string("\xff\xd8\xff\xe0\x00\x02", 6));  // JPEG without a frame
  EXPECT_THROW(read_image(path), Error);
  std::filesystem::remove(path);
}

TEST(Image, FloatImageAs16BitPng) {
  FloatImage img;
  img.width = 2;
  img.height = 1;
  img.values = {1.5f, std::numeric_limits<float>::quiet_NaN()};
  const std::string path = temp_path("d.png");
  write_float_image(path, img, 256.0);
  EXPECT_TRUE(std::filesystem::file_size(path) > 0);
  std::filesystem::remove(path);
  EXPECT_THROW(write_float_image(temp_path("d.xyz"), img, 1.0), UsageError);
}
