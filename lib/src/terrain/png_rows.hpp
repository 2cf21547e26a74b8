#pragma once
// What the terrain writers in bands share (private to lib/src/terrain):
// the band size, the rugosity windows carried across bands, the texture's
// PNG written row by row, and the mesh's room on the disk.

#include <png.h>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "auvsurvey/io/file.hpp"
#include "auvsurvey/io/raster.hpp"
#include "auvsurvey/terrain/grid.hpp"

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

// Rows a band of `cols` columns: about kBandCells cells, or what was asked
// (AUVSURVEY_TERRAIN_BAND_ROWS); a multiple of `multiple`, and no more than
// the `rows` there are (rounded up to the multiple), so that a huge band
// asked for holds the site, not gigabytes of rows that are not there.
std::size_t band_rows_for(std::size_t asked, std::size_t cols, std::size_t multiple, std::size_t rows);

// The rugosity windows of `window_m` over `dem`, carried across its bands;
// none without a window, or where the site is smaller than one.
std::optional<BandedWindows> banded_windows(const io::Raster& dem, const std::optional<double>& window_m,
                                            bool weights);

}  // namespace auvsurvey::terrain::detail
