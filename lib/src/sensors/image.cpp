#include "auvsurvey/sensors/image.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/stderr_warnings.hpp"
#include "auvsurvey/io/file.hpp"

namespace auvsurvey::sensors {
namespace {

std::uint32_t big_endian32(const std::string& b, std::size_t at) {
  return (std::uint32_t(std::uint8_t(b[at])) << 24) | (std::uint32_t(std::uint8_t(b[at + 1])) << 16) |
         (std::uint32_t(std::uint8_t(b[at + 2])) << 8) | std::uint32_t(std::uint8_t(b[at + 3]));
}
std::uint32_t big_endian16(const std::string& b, std::size_t at) {
  return (std::uint32_t(std::uint8_t(b[at])) << 8) | std::uint32_t(std::uint8_t(b[at + 1]));
}

void check_side(std::uint64_t width, std::uint64_t height, const std::string& name) {
  if (width == 0 || height == 0) throw Error(name, "image has no pixels");
  if (width > kMaxImageSide || height > kMaxImageSide)
    throw Error(name, "image of " + std::to_string(width) + " x " + std::to_string(height) +
                          " pixels is larger than the limit of " + std::to_string(kMaxImageSide) + " a side");
  if (width * height > kMaxImagePixels)
    throw Error(name, "image of " + std::to_string(width) + " x " + std::to_string(height) +
                          " pixels is larger than the limit of " + std::to_string(kMaxImagePixels) + " pixels");
}

// Sizes from the header, checked before a decoder allocates what a corrupt
// header claims.
void check_header(const std::string& bytes, const std::string& name) {
  if (bytes.empty()) throw Error(name, "empty file, not an image");
  static const char png_magic[] = "\x89PNG\r\n\x1a\n";
  if (bytes.size() >= 8 && std::memcmp(bytes.data(), png_magic, 8) == 0) {
    if (bytes.size() < 33 || bytes.compare(12, 4, "IHDR") != 0) throw Error(name, "truncated PNG header");
    check_side(big_endian32(bytes, 16), big_endian32(bytes, 20), name);
    // libpng prints its own complaint about a cut file before failing.
    if (bytes.find("IEND", bytes.size() > 64 ? bytes.size() - 64 : 0) == std::string::npos)
      throw Error(name, "truncated PNG (no IEND chunk at its end)");
    return;
  }
  if (bytes.size() >= 3 && std::uint8_t(bytes[0]) == 0xFF && std::uint8_t(bytes[1]) == 0xD8 &&
      std::uint8_t(bytes[2]) == 0xFF) {
    std::size_t at = 2;
    while (at + 4 <= bytes.size()) {
      if (std::uint8_t(bytes[at]) != 0xFF) throw Error(name, "corrupt JPEG marker");
      const std::uint8_t marker = std::uint8_t(bytes[at + 1]);
      if (marker == 0xFF) { ++at; continue; }
      const std::size_t length = big_endian16(bytes, at + 2);
      const bool frame = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
      if (frame) {
        if (at + 9 > bytes.size()) break;
        check_side(big_endian16(bytes, at + 7), big_endian16(bytes, at + 5), name);
        // libjpeg decodes a cut file with a warning and grey filler.
        if (bytes.find("\xff\xd9", bytes.size() > 64 ? bytes.size() - 64 : 0) == std::string::npos)
          throw Error(name, "truncated JPEG (no end-of-image marker)");
        return;
      }
      if (length < 2) throw Error(name, "corrupt JPEG segment");
      at += 2 + length;
    }
    throw Error(name, "truncated JPEG: no frame header");
  }
  const bool tiff = bytes.size() >= 4 && (bytes.compare(0, 4, std::string("II*\0", 4)) == 0 ||
                                          bytes.compare(0, 4, std::string("MM\0*", 4)) == 0);
  const bool bmp = bytes.size() >= 2 && bytes.compare(0, 2, "BM") == 0;
  const bool pnm = bytes.size() >= 2 && bytes[0] == 'P' && bytes[1] >= '1' && bytes[1] <= '6';
  if (!tiff && !bmp && !pnm) throw Error(name, "not an image this tool reads (PNG, JPEG, TIFF, BMP or PNM)");
}

cv::Mat to_mat(const Image8& image) {
  cv::Mat m(image.height, image.width, image.channels == 3 ? CV_8UC3 : CV_8UC1,
            const_cast<std::uint8_t*>(image.pixels.data()));
  if (image.channels != 3) return m.clone();
  cv::Mat bgr;
  cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

std::string encode(const std::string& path, const cv::Mat& mat, const std::vector<int>& params = {}) {
  std::string ext = io::extension(path);
  if (ext.empty()) ext = "png";
  std::vector<unsigned char> buffer;
  try {
    if (!cv::imencode("." + ext, mat, buffer, params)) throw Error(path, "cannot encode the image as ." + ext);
  } catch (const cv::Exception& e) {
    throw Error(path, "cannot encode the image as ." + ext + ": " + e.err);
  }
  return std::string(buffer.begin(), buffer.end());
}

}  // namespace

Image8 read_image(const std::string& path) {
  const std::string bytes = io::read_file(path, std::uint64_t{1} << 30);
  const std::string name = display_name(path);
  check_header(bytes, name);
  cv::Mat decoded;
  // libpng and libjpeg print on stderr: why OpenCV then fails (the error
  // says it), or where a damaged image decodes with a loss ("Corrupt JPEG
  // data: premature end of data segment": the rest is grey), a warning.
  std::string said;
  try {
    std::vector<unsigned char> buffer(bytes.begin(), bytes.end());
    StderrWarnings messages(name + ": ");
    decoded = cv::imdecode(buffer, cv::IMREAD_COLOR);
    said = messages.finish();
  } catch (const cv::Exception& e) {
    throw Error(name, "cannot decode the image: " + e.err);
  }
  if (decoded.empty()) {
    const std::string why = said.substr(0, said.find('\n'));
    throw Error(name, "cannot decode the image" + (why.empty() ? std::string(" (corrupt or truncated)") : ": " + why));
  }
  forward_text_as_warnings(said, name + ": ");
  check_side(decoded.cols, decoded.rows, name);
  Image8 image;
  image.width = decoded.cols;
  image.height = decoded.rows;
  image.channels = 3;
  cv::Mat rgb;
  cv::cvtColor(decoded, rgb, cv::COLOR_BGR2RGB);
  image.pixels.assign(rgb.data, rgb.data + rgb.total() * 3);
  return image;
}

void write_image(const std::string& path, const Image8& image) {
  if (image.channels != 1 && image.channels != 3) throw Error(path, "image must have 1 or 3 channels");
  if (image.pixels.size() != image.size() * image.channels) throw Error(path, "image buffer has the wrong size");
  io::write_file_atomically(path, encode(path, to_mat(image)));
}

FloatImage parse_pfm(const std::string& bytes, const std::string& name) {
  // Header: three whitespace-separated tokens after the magic, then one
  // whitespace byte, then the raster.
  std::size_t at = 0;
  auto token = [&]() {
    while (at < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[at]))) ++at;
    const std::size_t start = at;
    while (at < bytes.size() && !std::isspace(static_cast<unsigned char>(bytes[at])) && at - start < 64) ++at;
    if (start == at) throw Error(name, "truncated PFM header");
    return bytes.substr(start, at - start);
  };
  if (bytes.size() < 2 || bytes[0] != 'P' || (bytes[1] != 'f' && bytes[1] != 'F'))
    throw Error(name, "not a PFM file (no Pf or PF magic)");
  const int channels = bytes[1] == 'F' ? 3 : 1;
  at = 2;
  const std::string w = token(), h = token(), s = token();
  char* end = nullptr;
  const long width = std::strtol(w.c_str(), &end, 10);
  if (*end != '\0') throw Error(name, "PFM width '" + w + "' is not a whole number");
  const long height = std::strtol(h.c_str(), &end, 10);
  if (*end != '\0') throw Error(name, "PFM height '" + h + "' is not a whole number");
  const double scale = std::strtod(s.c_str(), &end);
  if (*end != '\0' || !std::isfinite(scale) || scale == 0.0) throw Error(name, "PFM scale '" + s + "' is not a non-zero number");
  if (width <= 0 || height <= 0) throw Error(name, "PFM image has no pixels");
  check_side(static_cast<std::uint64_t>(width), static_cast<std::uint64_t>(height), name);
  if (at >= bytes.size() || !std::isspace(static_cast<unsigned char>(bytes[at]))) throw Error(name, "truncated PFM header");
  ++at;
  const std::size_t count = static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * channels;
  if (bytes.size() - at != count * 4)
    throw Error(name, "PFM raster holds " + std::to_string(bytes.size() - at) + " bytes, the header needs " +
                          std::to_string(count * 4));
  const bool little = scale < 0.0;
  FloatImage image;
  image.width = static_cast<int>(width);
  image.height = static_cast<int>(height);
  image.values.resize(static_cast<std::size_t>(width) * height);
  for (long row = 0; row < height; ++row) {
    const long y = height - 1 - row;  // rows are stored bottom to top
    for (long x = 0; x < width; ++x) {
      const std::size_t off = at + ((static_cast<std::size_t>(row) * width + x) * channels) * 4;
      unsigned char b[4];
      std::memcpy(b, bytes.data() + off, 4);
      if (!little) std::swap(b[0], b[3]), std::swap(b[1], b[2]);
      float v;
      std::memcpy(&v, b, 4);
      image.values[static_cast<std::size_t>(y) * width + x] = v;
    }
  }
  return image;
}

FloatImage read_pfm(const std::string& path) {
  return parse_pfm(io::read_file(path, std::uint64_t{4} << 30), display_name(path));
}

void write_pfm(const std::string& path, const FloatImage& image) {
  if (image.values.size() != static_cast<std::size_t>(image.width) * image.height || image.width <= 0)
    throw Error(path, "float image buffer has the wrong size");
  std::string out = "Pf\n" + std::to_string(image.width) + " " + std::to_string(image.height) + "\n-1.0\n";
  const std::size_t header = out.size();
  out.resize(header + image.values.size() * 4);
  std::size_t at = header;
  for (int row = image.height - 1; row >= 0; --row)
    for (int x = 0; x < image.width; ++x) {
      float v = image.at(x, row);
      if (!std::isfinite(v)) v = std::numeric_limits<float>::infinity();
      std::uint32_t bits;
      std::memcpy(&bits, &v, 4);
      for (int k = 0; k < 4; ++k) out[at++] = static_cast<char>((bits >> (8 * k)) & 0xFF);
    }
  io::write_file_atomically(path, out);
}

void write_float_image(const std::string& path, const FloatImage& image, double png_scale) {
  const std::string ext = io::extension(path);
  if (ext == "pfm") return write_pfm(path, image);
  if (image.values.size() != static_cast<std::size_t>(image.width) * image.height || image.width <= 0)
    throw Error(path, "float image buffer has the wrong size");
  if (ext == "tif" || ext == "tiff") {
    cv::Mat m(image.height, image.width, CV_32FC1);
    for (int y = 0; y < image.height; ++y)
      for (int x = 0; x < image.width; ++x) {
        const float v = image.at(x, y);
        m.at<float>(y, x) = std::isfinite(v) ? v : std::numeric_limits<float>::quiet_NaN();
      }
    io::write_file_atomically(path, encode(path, m));
    return;
  }
  if (ext != "png") throw UsageError(path + ": a float image is written as .png (16-bit), .tif or .pfm");
  cv::Mat m(image.height, image.width, CV_16UC1);
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const double v = std::round(static_cast<double>(image.at(x, y)) * png_scale);
      m.at<std::uint16_t>(y, x) = (std::isfinite(v) && v > 0.0 && v <= 65535.0) ? static_cast<std::uint16_t>(v) : 0;
    }
  io::write_file_atomically(path, encode(path, m));
}

void write_false_color(const std::string& path, const FloatImage& image) {
  if (image.values.size() != static_cast<std::size_t>(image.width) * image.height || image.width <= 0)
    throw Error(path, "float image buffer has the wrong size");
  std::vector<float> finite;
  for (float v : image.values)
    if (std::isfinite(v)) finite.push_back(v);
  double lo = 0.0, hi = 1.0;
  if (!finite.empty()) {
    std::sort(finite.begin(), finite.end());
    lo = finite[finite.size() / 100];
    hi = finite[finite.size() - 1 - finite.size() / 100];
    if (!(hi > lo)) hi = lo + 1.0;
  }
  cv::Mat grey(image.height, image.width, CV_8UC1), colour;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const double v = image.at(x, y);
      grey.at<std::uint8_t>(y, x) =
          std::isfinite(v) ? static_cast<std::uint8_t>(std::lround(std::clamp((v - lo) / (hi - lo), 0.0, 1.0) * 255.0)) : 0;
    }
  cv::applyColorMap(grey, colour, cv::COLORMAP_TURBO);
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      if (!std::isfinite(image.at(x, y))) colour.at<cv::Vec3b>(y, x) = cv::Vec3b(0, 0, 0);
  io::write_file_atomically(path, encode(path, colour));
}

}  // namespace auvsurvey::sensors
