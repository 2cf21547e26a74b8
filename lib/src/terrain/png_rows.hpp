#pragma once
// What the terrain writers in bands share (private to lib/src/terrain):
// the texture's PNG written row by row, and the mesh's room on the disk.

#include <png.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "auvsurvey/io/file.hpp"

namespace auvsurvey::terrain::detail {

// The PNG OpenCV's imencode(".png", image, {IMWRITE_PNG_COMPRESSION, 3})
// makes of an 8-bit RGB image (terrain.cpp's texture encoder), written row by
// row through libpng: compression level 3, zlib's default strategy,
// libpng's default (adaptive) row filters, no other chunk; atomic.
class PngRowWriter {
 public:
  PngRowWriter(const std::string& path, std::size_t width, std::size_t height);
  ~PngRowWriter();
  PngRowWriter(const PngRowWriter&) = delete;
  PngRowWriter& operator=(const PngRowWriter&) = delete;
  void write_row(const std::uint8_t* rgb);  // width RGB pixels
  void commit();

 private:
  static void on_error(png_structp png, png_const_charp message);
  static void on_warning(png_structp, png_const_charp);
  static void on_write(png_structp png, png_bytep data, png_size_t size);
  static void on_flush(png_structp);
  io::AtomicOutput out_;
  std::string path_, message_;
  png_structp png_ = nullptr;
  png_infop info_ = nullptr;
};

// Refuses (Error) a mesh of `bytes` the disk holding `path` cannot take: its
// size is known before the first byte; the rasters compress, and are left to
// their writes.
void check_disk(const std::string& path, std::uint64_t bytes);

}  // namespace auvsurvey::terrain::detail
