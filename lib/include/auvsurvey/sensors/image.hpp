#pragma once
// Images as the camera tools exchange them, without exposing OpenCV:
// 8-bit RGB (or grey) pictures, and one-channel float images for disparity
// and depth. Every reader checks the file before a decoder sees it.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace auvsurvey::sensors {

// Row-major, top row first; `channels` is 1 (grey) or 3 (R, G, B).
struct Image8 {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<std::uint8_t> pixels;
  std::size_t size() const { return static_cast<std::size_t>(width) * static_cast<std::size_t>(height); }
};

// Row-major, top row first; NaN or infinity marks a pixel without a value.
struct FloatImage {
  int width = 0;
  int height = 0;
  std::vector<float> values;
  float at(int x, int y) const { return values[static_cast<std::size_t>(y) * width + x]; }
  float& at(int x, int y) { return values[static_cast<std::size_t>(y) * width + x]; }
};

// Images larger than this on a side, or in all, are refused before decoding.
inline constexpr int kMaxImageSide = 1 << 15;
inline constexpr std::uint64_t kMaxImagePixels = std::uint64_t{1} << 27;  // 400 MB as RGB

// PNG, JPEG, TIFF, BMP or PNM, told apart by content; always returned as RGB.
Image8 read_image(const std::string& path);
// Writes by the extension of `path` (.png, .jpg, .tif, .ppm, ...), atomically.
void write_image(const std::string& path, const Image8& image);

// PFM (Portable Float Map): "Pf" (one channel) or "PF" (three; the first is
// kept), width height, a scale whose sign gives the byte order (negative:
// little-endian), then rows from the bottom of the image to the top.
FloatImage parse_pfm(const std::string& bytes, const std::string& name);
FloatImage read_pfm(const std::string& path);
// One channel, little-endian, bottom row first; non-finite values are written
// as +infinity (the Middlebury convention for "no value").
void write_pfm(const std::string& path, const FloatImage& image);

// Writes a float image by the extension of `path`:
//   .pfm         32-bit float, as write_pfm;
//   .tif/.tiff   32-bit float TIFF, NaN for no value;
//   .png         16-bit unsigned, value x `png_scale` rounded, 0 for no value
//                (and for values that do not fit).
void write_float_image(const std::string& path, const FloatImage& image, double png_scale);

// An 8-bit picture for looking at: values from the 1st (blue) to the 99th
// percentile (red) of the finite ones on OpenCV's Turbo colour map, black
// where there is no value; atomic.
void write_false_color(const std::string& path, const FloatImage& image);

}  // namespace auvsurvey::sensors
