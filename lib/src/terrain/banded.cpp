#include "auvsurvey/terrain/banded.hpp"

#include <png.h>
#include <sys/statvfs.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <vector>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/io/mesh.hpp"
#include "auvsurvey/terrain/grid.hpp"
#include "png_rows.hpp"
#include "sampling.hpp"

namespace auvsurvey::terrain {
namespace {

std::size_t cells_along(double extent, double cell) { return static_cast<std::size_t>(std::round(extent / cell)); }

}  // namespace

namespace detail {

std::size_t band_rows_for(std::size_t asked, std::size_t cols, std::size_t multiple, std::size_t rows) {
  std::size_t n = asked > 0 ? asked : std::max<std::size_t>(1, kBandCells / std::max<std::size_t>(cols, 1));
  n = std::min(n, std::max<std::size_t>(rows, 1));
  return (n + multiple - 1) / multiple * multiple;
}

std::optional<BandedWindows> banded_windows(const io::Raster& dem, const std::optional<double>& window_m,
                                            bool weights) {
  Terrain view;
  view.dem = dem;
  if (!window_m || view.x_max() - view.x_min() < *window_m || view.y_max() - view.y_min() < *window_m)
    return std::nullopt;
  return std::make_optional<BandedWindows>(dem, *window_m, weights);
}

PngRowWriter::PngRowWriter(const std::string& path, std::size_t width, std::size_t height) : out_(path), path_(path) {
  if (width > 0x7fffffff / 3 || height > 0x7fffffff) throw Error(path, "texture is too large for PNG");
  png_ = png_create_write_struct(PNG_LIBPNG_VER_STRING, this, &PngRowWriter::on_error, &PngRowWriter::on_warning);
  if (!png_) throw Error(path, "cannot start libpng");
  // A constructor that throws runs no destructor: libpng's structures go here.
  auto fail = [&](const std::string& message) {
    png_destroy_write_struct(&png_, &info_);
    throw Error(path, message);
  };
  info_ = png_create_info_struct(png_);
  if (!info_) fail("cannot start libpng");
  if (setjmp(png_jmpbuf(png_))) fail("cannot encode the PNG texture: " + message_);
  png_set_write_fn(png_, this, &PngRowWriter::on_write, &PngRowWriter::on_flush);
  png_set_compression_level(png_, 3);
  png_set_compression_strategy(png_, 0);  // Z_DEFAULT_STRATEGY
  png_set_IHDR(png_, info_, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8, PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png_, info_);
}

PngRowWriter::~PngRowWriter() { png_destroy_write_struct(&png_, &info_); }

void PngRowWriter::write_row(const std::uint8_t* rgb) {
  if (setjmp(png_jmpbuf(png_))) throw Error(path_, "cannot encode the PNG texture: " + message_);
  png_write_row(png_, const_cast<png_bytep>(rgb));
}

void PngRowWriter::commit() {
  if (setjmp(png_jmpbuf(png_))) throw Error(path_, "cannot encode the PNG texture: " + message_);
  png_write_end(png_, info_);
  out_.commit();
}

void PngRowWriter::on_error(png_structp png, png_const_charp message) {
  auto* self = static_cast<PngRowWriter*>(png_get_error_ptr(png));
  self->message_ = message ? message : "libpng error";
  png_longjmp(png, 1);
}

void PngRowWriter::on_warning(png_structp, png_const_charp) {}

void PngRowWriter::on_write(png_structp png, png_bytep data, png_size_t size) {
  auto* self = static_cast<PngRowWriter*>(png_get_io_ptr(png));
  self->out_.stream().write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

void PngRowWriter::on_flush(png_structp) {}

void check_disk(const std::string& path, std::uint64_t bytes) {
  std::filesystem::path p(path);
  const std::string dir = p.parent_path().empty() ? std::string(".") : p.parent_path().string();
  struct statvfs st {};
  if (::statvfs(dir.c_str(), &st) != 0) return;  // the write reports what is wrong
  const std::uint64_t free = static_cast<std::uint64_t>(st.f_bavail) * st.f_frsize;
  if (bytes > free)
    // What it takes rounded up, what is free rounded down.
    throw Error(path, "the mesh takes " + std::to_string((bytes + 999999) / 1000000) + " MB and the disk has " +
                          std::to_string(free / 1000000) + " MB free");
}

}  // namespace detail

io::Raster synthetic_dem_grid(const SyntheticOptions& o) {
  return detail::dem_grid(o.x_min, o.y_min, o.width_m, o.length_m, cells_along(o.width_m, o.resolution_m),
                          cells_along(o.length_m, o.resolution_m));
}

BandedTerrain write_synthetic_terrain(const std::string& stem, const SyntheticOptions& o, const BandedOptions& banded,
                                      const ProgressFn& progress) {
  o.validate(kMaxStreamedMeshVertices);
  const SyntheticSurface surface(o);
  BandedTerrain result;

  io::Raster& dem = result.dem;
  dem = synthetic_dem_grid(o);
  io::Raster reef_header = dem;
  reef_header.band_names = {"reef_weight"};

  // The mesh's grid (detail::sample_mesh's) and size, checked against the disk before any work.
  const io::Raster grid =
      detail::mesh_grid(dem, cells_along(o.width_m, o.mesh_resolution_m), cells_along(o.length_m, o.mesh_resolution_m));
  result.mesh_vertices = static_cast<std::uint64_t>(grid.cols) * grid.rows;
  result.mesh_faces = 2 * static_cast<std::uint64_t>(grid.cols - 1) * (grid.rows - 1);
  detail::check_disk(stem + ".ply", 300 + 24 * result.mesh_vertices + 13 * result.mesh_faces);

  // DEM and reef weight, with the rugosity windows, a band at a time. A band
  // holds its rows and the next one (the windows' last quads reach it),
  // which the next band then starts from.
  std::optional<BandedWindows> windows = detail::banded_windows(dem, banded.window_m, true);
  const std::size_t k = windows ? windows->window_rows() : 1;
  const std::size_t band = detail::band_rows_for(banded.band_rows, dem.cols, k, dem.rows);
  io::GeoTiffRowWriter dem_out(stem + ".tif", dem);
  std::optional<io::GeoTiffRowWriter> reef_out;
  if (!banded.reef_mask_path.empty()) reef_out.emplace(banded.reef_mask_path, reef_header);
  if (banded.keep_reef) {
    result.reef = reef_header;
    result.reef->bands.assign(1, {});
    result.reef->bands[0].reserve(dem.cols * dem.rows);
  }
  std::vector<float> h((band + 1) * dem.cols), w((band + 1) * dem.cols);
  std::size_t have = 0;  // rows of the band already made (the previous band's last)
  for (std::size_t row0 = 0; row0 < dem.rows; row0 += band) {
    const std::size_t rows = std::min(band, dem.rows - row0), made = std::min(rows + 1, dem.rows - row0);
    for_each_row(
        made - have,
        [&](std::size_t i) {
          const std::size_t r = row0 + have + i;
          const double y = dem.y_of(r);
          float* hr = h.data() + (have + i) * dem.cols;
          float* wr = w.data() + (have + i) * dem.cols;
          for (std::size_t c = 0; c < dem.cols; ++c) {
            hr[c] = static_cast<float>(surface.height(dem.x_of(c), y));
            wr[c] = static_cast<float>(surface.reef_weight(dem.x_of(c), y));
          }
        },
        {}, "DEM");
    dem_out.write_rows(rows, {h.data()});
    if (reef_out) reef_out->write_rows(rows, {w.data()});
    if (result.reef) result.reef->bands[0].insert(result.reef->bands[0].end(), w.data(), w.data() + rows * dem.cols);
    if (windows) windows->add_band(row0, rows, h.data(), w.data());
    have = made - rows;  // 1 where the next band's first row was made
    if (have) {
      std::copy_n(h.data() + rows * dem.cols, dem.cols, h.data());
      std::copy_n(w.data() + rows * dem.cols, dem.cols, w.data());
    }
    report_progress(progress, "DEM", row0 + rows, dem.rows);
  }
  h = {};
  w = {};
  dem_out.commit();
  if (reef_out) reef_out->commit();
  if (windows) {
    result.rugosity = std::move(windows->rugosity);
    result.reef_windows = std::move(windows->weight);
  }

  // The mesh: its vertices a band of rows at a time (double heights, as
  // detail::sample_mesh keeps them), then the faces mesh_from_dem makes of
  // a grid with every cell valid, two a cell quad, by formula.
  {
    io::PlyStreamWriter ply(stem + ".ply", result.mesh_vertices, result.mesh_faces);
    const std::size_t mesh_band = detail::band_rows_for(banded.band_rows, grid.cols, 1, grid.rows);
    std::vector<double> z(mesh_band * grid.cols);
    for (std::size_t row0 = 0; row0 < grid.rows; row0 += mesh_band) {
      const std::size_t rows = std::min(mesh_band, grid.rows - row0);
      for_each_row(
          rows,
          [&](std::size_t i) {
            const double y = grid.y_of(row0 + i);
            for (std::size_t c = 0; c < grid.cols; ++c) z[i * grid.cols + c] = surface.height(grid.x_of(c), y);
          },
          {}, "mesh");
      for (std::size_t i = 0; i < rows; ++i) {
        const double y = grid.y_of(row0 + i);
        for (std::size_t c = 0; c < grid.cols; ++c) ply.add_vertex(grid.x_of(c), y, z[i * grid.cols + c]);
      }
      report_progress(progress, "mesh", row0 + rows, grid.rows);
    }
    const auto cols = static_cast<std::int64_t>(grid.cols);
    for (std::int64_t r = 0; r + 1 < static_cast<std::int64_t>(grid.rows); ++r)
      for (std::int64_t c = 0; c + 1 < cols; ++c) {
        // Row r is north of row r + 1: nw, ne above sw, se.
        const std::int64_t nw = r * cols + c, ne = nw + 1, sw = nw + cols, se = sw + 1;
        ply.add_face(sw, se, ne);
        ply.add_face(sw, ne, nw);
      }
    ply.commit();
  }

  // The texture, as detail::sample_texture samples it (texture_row), a band of rows at a time.
  result.texture_width = cells_along(o.width_m, o.texture_resolution_m);
  result.texture_height = cells_along(o.length_m, o.texture_resolution_m);
  {
    const std::size_t width = result.texture_width, height = result.texture_height;
    detail::PngRowWriter png(stem + ".png", width, height);
    const auto albedo = [&](double x, double y) { return surface.albedo(x, y); };
    const std::size_t tex_band = detail::band_rows_for(banded.band_rows, width, 1, height);
    std::vector<std::uint8_t> rgb(tex_band * width * 3);
    for (std::size_t row0 = 0; row0 < height; row0 += tex_band) {
      const std::size_t rows = std::min(tex_band, height - row0);
      for_each_row(
          rows,
          [&](std::size_t i) { detail::texture_row(dem, width, height, row0 + i, albedo, rgb.data() + i * width * 3); },
          {}, "texture");
      for (std::size_t i = 0; i < rows; ++i) png.write_row(rgb.data() + i * width * 3);
      report_progress(progress, "texture", row0 + rows, height);
    }
    png.commit();
  }
  return result;
}

}  // namespace auvsurvey::terrain
