#include "sampling.hpp"

#include <cmath>
#include <vector>

#include "auvsurvey/terrain/grid.hpp"

namespace auvsurvey::terrain::detail {

io::Raster dem_grid(double x_min, double y_min, double width, double length, std::size_t cols, std::size_t rows) {
  io::Raster dem;
  dem.cols = cols;
  dem.rows = rows;
  dem.dx = width / static_cast<double>(cols);
  dem.dy = length / static_cast<double>(rows);
  dem.x_min = x_min;
  dem.y_max = y_min + length;
  dem.band_names = {"height_m"};
  return dem;
}

io::Raster mesh_grid(const io::Raster& dem, std::size_t cols, std::size_t rows) {
  io::Raster grid;
  grid.cols = cols;
  grid.rows = rows;
  grid.dx = static_cast<double>(dem.cols) * dem.dx / static_cast<double>(cols);
  grid.dy = static_cast<double>(dem.rows) * dem.dy / static_cast<double>(rows);
  grid.x_min = dem.x_min;
  grid.y_max = dem.y_max;
  return grid;
}

void texture_row(const io::Raster& dem, std::size_t width, std::size_t height, std::size_t r,
                 const std::function<Eigen::Vector3d(double, double)>& albedo, std::uint8_t* out) {
  const double px = static_cast<double>(dem.cols) * dem.dx / static_cast<double>(width);
  const double py = static_cast<double>(dem.rows) * dem.dy / static_cast<double>(height);
  const double y = dem.y_max - (static_cast<double>(r) + 0.5) * py;
  for (std::size_t c = 0; c < width; ++c) {
    const Eigen::Vector3d a = albedo(dem.x_min + (static_cast<double>(c) + 0.5) * px, y);
    for (int k = 0; k < 3; ++k) out[3 * c + k] = static_cast<std::uint8_t>(std::lround(a[k] * 255.0));
  }
}

void sample_dem(Terrain& t, double x_min, double y_min, double width, double length, std::size_t cols,
                std::size_t rows, const std::function<void(double, double, double&, double&)>& sample,
                const ProgressFn& progress) {
  io::Raster& dem = t.dem;
  dem = dem_grid(x_min, y_min, width, length, cols, rows);
  dem.bands.assign(1, std::vector<float>(cols * rows));
  t.reef = dem;
  t.reef.band_names = {"reef_weight"};
  auto& h = dem.bands[0];
  auto& w = t.reef.bands[0];
  for_each_row(
      rows,
      [&](std::size_t r) {
        const double y = dem.y_of(r);
        for (std::size_t c = 0; c < cols; ++c) {
          double z = 0.0, weight = 0.0;
          sample(dem.x_of(c), y, z, weight);
          h[r * cols + c] = static_cast<float>(z);
          w[r * cols + c] = static_cast<float>(weight);
        }
      },
      progress, "DEM");
}

io::TriangleMesh sample_mesh(const io::Raster& dem, std::size_t cols, std::size_t rows,
                             const std::function<double(double, double)>& height, const ProgressFn& progress) {
  io::Raster grid = mesh_grid(dem, cols, rows);
  grid.bands.assign(1, std::vector<float>(cols * rows, 0.0f));
  std::vector<double> z(cols * rows);
  for_each_row(
      rows,
      [&](std::size_t r) {
        const double y = grid.y_of(r);
        for (std::size_t c = 0; c < cols; ++c) z[r * cols + c] = height(grid.x_of(c), y);
      },
      progress, "mesh");
  io::TriangleMesh mesh = mesh_from_dem(grid);  // topology and x, y from the grid; z in double below
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) mesh.vertices[i].z() = z[i];
  return mesh;
}

Texture sample_texture(const io::Raster& dem, std::size_t width, std::size_t height,
                       const std::function<Eigen::Vector3d(double, double)>& albedo, const ProgressFn& progress) {
  Texture tex;
  tex.width = width;
  tex.height = height;
  tex.rgb.resize(width * height * 3);
  for_each_row(
      height, [&](std::size_t r) { texture_row(dem, width, height, r, albedo, tex.rgb.data() + r * width * 3); },
      progress, "texture");
  return tex;
}

}  // namespace auvsurvey::terrain::detail
