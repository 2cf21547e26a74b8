#include "auvsurvey/terrain/terrain.hpp"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <future>
#include <limits>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/parallel.hpp"
#include "auvsurvey/io/file.hpp"
#include "sampling.hpp"

namespace auvsurvey::terrain {
namespace {

// Textures larger than this are refused before decoding (OpenCV would try to
// allocate whatever the PNG header claims).
constexpr std::uint64_t kMaxTexturePixels = std::uint64_t{1} << 30;

std::uint32_t be32(const std::string& b, std::size_t at) {
  return (static_cast<std::uint32_t>(static_cast<unsigned char>(b[at])) << 24) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 1])) << 16) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 2])) << 8) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 3]));
}

Texture read_png_texture(const std::string& path) {
  const std::string name = display_name(path);
  std::string bytes = io::read_file(path);
  static const char kSignature[8] = {'\x89', 'P', 'N', 'G', '\r', '\n', '\x1a', '\n'};
  if (bytes.size() < 33 || std::memcmp(bytes.data(), kSignature, 8) != 0 || bytes.compare(12, 4, "IHDR") != 0)
    throw Error(name, "not a PNG image");
  const std::uint64_t width = be32(bytes, 16), height = be32(bytes, 20);
  if (width == 0 || height == 0 || width * height > kMaxTexturePixels)
    throw Error(name, "PNG size " + std::to_string(width) + " x " + std::to_string(height) + " is empty or too large");
  cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8U, bytes.data());
  cv::Mat image = cv::imdecode(raw, cv::IMREAD_COLOR);
  if (image.empty() || image.type() != CV_8UC3) throw Error(name, "cannot decode the PNG texture");
  Texture t;
  t.width = static_cast<std::size_t>(image.cols);
  t.height = static_cast<std::size_t>(image.rows);
  t.rgb.resize(t.width * t.height * 3);
  for (int r = 0; r < image.rows; ++r) {
    const cv::Vec3b* row = image.ptr<cv::Vec3b>(r);
    std::uint8_t* out = t.rgb.data() + static_cast<std::size_t>(r) * t.width * 3;
    for (int c = 0; c < image.cols; ++c) {
      out[3 * c + 0] = row[c][2];  // OpenCV keeps BGR
      out[3 * c + 1] = row[c][1];
      out[3 * c + 2] = row[c][0];
    }
  }
  return t;
}

std::string encode_png_texture(const std::string& path, const Texture& t) {
  if (t.width == 0 || t.height == 0 || t.rgb.size() != t.width * t.height * 3)
    throw Error(path, "texture size does not match its pixels");
  if (t.width > static_cast<std::size_t>(std::numeric_limits<int>::max() / 3) ||
      t.height > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw Error(path, "texture is too large for PNG");
  cv::Mat image(static_cast<int>(t.height), static_cast<int>(t.width), CV_8UC3);
  for (int r = 0; r < image.rows; ++r) {
    cv::Vec3b* row = image.ptr<cv::Vec3b>(r);
    const std::uint8_t* in = t.rgb.data() + static_cast<std::size_t>(r) * t.width * 3;
    for (int c = 0; c < image.cols; ++c) row[c] = cv::Vec3b(in[3 * c + 2], in[3 * c + 1], in[3 * c + 0]);
  }
  std::vector<unsigned char> encoded;
  // Level 3: noise textures barely compress further, and level 9 is several times slower.
  if (!cv::imencode(".png", image, encoded, {cv::IMWRITE_PNG_COMPRESSION, 3}))
    throw Error(path, "cannot encode the PNG texture");
  return std::string(encoded.begin(), encoded.end());
}

std::string stem_of(const std::string& path) {
  const std::string ext = io::extension(path);
  if (ext == "ply" || ext == "tif" || ext == "tiff" || ext == "png") return path.substr(0, path.size() - ext.size() - 1);
  return path;
}

}  // namespace

Eigen::Vector3d Texture::sample(double x, double y, double x_min, double x_max, double y_min, double y_max) const {
  if (width == 0 || height == 0 || rgb.size() != width * height * 3 || !(x_max > x_min) || !(y_max > y_min) ||
      !std::isfinite(x) || !std::isfinite(y))
    return Eigen::Vector3d::Constant(0.5);
  // Pixel centres sit at half-pixel offsets; beyond the outermost centres the edge pixel holds.
  const double u = std::clamp((x - x_min) / (x_max - x_min) * static_cast<double>(width) - 0.5, 0.0,
                              static_cast<double>(width - 1));
  const double v = std::clamp((y_max - y) / (y_max - y_min) * static_cast<double>(height) - 0.5, 0.0,
                              static_cast<double>(height - 1));
  const std::size_t c0 = static_cast<std::size_t>(u), r0 = static_cast<std::size_t>(v);
  const std::size_t c1 = std::min(c0 + 1, width - 1), r1 = std::min(r0 + 1, height - 1);
  const double fu = u - static_cast<double>(c0), fv = v - static_cast<double>(r0);
  auto px = [&](std::size_t c, std::size_t r) {
    const std::uint8_t* p = rgb.data() + (r * width + c) * 3;
    return Eigen::Vector3d(p[0], p[1], p[2]);
  };
  const Eigen::Vector3d top = px(c0, r0) * (1.0 - fu) + px(c1, r0) * fu;
  const Eigen::Vector3d bottom = px(c0, r1) * (1.0 - fu) + px(c1, r1) * fu;
  return (top * (1.0 - fv) + bottom * fv) / 255.0;
}

double Terrain::height_at(double x, double y) const {
  if (dem.cols == 0 || dem.rows == 0 || dem.bands.empty() || dem.bands[0].size() != dem.cols * dem.rows)
    return std::numeric_limits<double>::quiet_NaN();
  const auto& h = dem.bands[0];
  return detail::bilinear_height(dem, x, y, [&](std::size_t r, std::size_t c) { return h[r * dem.cols + c]; });
}

std::vector<std::string> terrain_files(const std::string& path) {
  const std::string stem = stem_of(path);
  return {stem + ".ply", stem + ".tif", stem + ".png"};
}

namespace {

// The DEM's height band.
io::Raster read_dem(const std::string& stem) {
  io::Raster dem = io::read_raster(stem + ".tif");
  if (dem.bands.size() > 1) {
    // Keep the height band only.
    std::size_t keep = 0;
    for (std::size_t b = 0; b < dem.band_names.size(); ++b)
      if (dem.band_names[b] == "height_m") keep = b;
    dem.bands = {std::move(dem.bands[keep])};
    dem.band_names = {dem.band_names[keep]};
  }
  return dem;
}

}  // namespace

Terrain load_terrain(const std::string& path) {
  const std::string stem = stem_of(path);
  Terrain t;
  t.mesh = io::read_mesh(stem + ".ply");
  t.dem = read_dem(stem);
  t.texture = read_png_texture(stem + ".png");
  return t;
}

Terrain load_terrain_dem(const std::string& path) {
  Terrain t;
  t.dem = read_dem(stem_of(path));
  return t;
}

void save_terrain(const std::string& stem_or_path, const Terrain& terrain) {
  const std::string stem = stem_of(stem_or_path);
  if (stem.empty() || stem == "-") throw UsageError("a terrain is three files and needs a file stem, not '" + stem + "'");
  io::Raster dem = terrain.dem;
  if (dem.band_names.empty()) dem.band_names = {"height_m"};
  // libpng encodes the texture on one thread for about a second: it runs
  // beside the mesh's and the DEM's writes (unless -j 1). The files are all
  // written here, on the calling thread, whose CommitGroup (if any) makes
  // them all-or-nothing.
  const std::string png_path = stem + ".png";
  // OpenCV sets up its codecs on first use, and with them its GDAL decoder,
  // which calls GDALAllRegister(): that must not run on the encoding thread
  // while this one writes the GeoTIFF through GDAL (it crashed so).
  cv::haveImageWriter(png_path);
  std::future<std::string> png =
      std::async(default_threads() > 1 ? std::launch::async : std::launch::deferred,
                 [&] { return encode_png_texture(png_path, terrain.texture); });
  io::write_ply(stem + ".ply", terrain.mesh);
  io::write_geotiff(stem + ".tif", dem);
  io::write_file_atomically(png_path, png.get());
}

}  // namespace auvsurvey::terrain
