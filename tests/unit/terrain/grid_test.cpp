#include <gtest/gtest.h>

#include <auvsurvey/core/error.hpp>
#include <auvsurvey/terrain/grid.hpp>

#include <cmath>

using namespace auvsurvey;
using namespace auvsurvey::terrain;

namespace {

constexpr double kPi = 3.14159265358979323846;

io::Raster dem_of(std::size_t cols, std::size_t rows, double cell, double (*f)(double, double)) {
  io::Raster r;
  r.cols = cols;
  r.rows = rows;
  r.dx = r.dy = cell;
  r.x_min = 0.0;
  r.y_max = static_cast<double>(rows) * cell;
  r.bands.assign(1, std::vector<float>(cols * rows));
  for (std::size_t y = 0; y < rows; ++y)
    for (std::size_t x = 0; x < cols; ++x) r.bands[0][y * cols + x] = static_cast<float>(f(r.x_of(x), r.y_of(y)));
  return r;
}

}  // namespace

TEST(Grid, RugosityOfATiltedPlaneIsOne) {
  const io::Raster dem = dem_of(200, 100, 0.01, [](double x, double y) { return 0.7 * x - 0.4 * y + 3.0; });
  const io::Raster rug = dem_rugosity(dem, 0.5);
  EXPECT_EQ(rug.cols, 4u);
  EXPECT_EQ(rug.rows, 2u);
  for (float v : rug.bands[0]) EXPECT_NEAR(v, 1.0, 1e-5);
}

TEST(Grid, RugosityOfASinusoidMatchesTheClosedForm) {
  // z = a cos(k x): surface ratio (1/2pi) * integral of sqrt(1 + (a k sin t)^2) dt over a period; over
  // whole periods the cosine's best-fit plane is level (a sine's would tilt).
  static const double a = 0.05, k = 2.0 * kPi / 0.25;
  // One column and row more than the windows need, so that the last windows have whole periods of quads too.
  const io::Raster dem = dem_of(401, 401, 0.0025, [](double x, double) { return a * std::cos(k * x); });
  double exact = 0.0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const double t = 2.0 * kPi * (i + 0.5) / n;
    exact += std::sqrt(1.0 + a * a * k * k * std::cos(t) * std::cos(t)) / n;
  }
  const io::Raster rug = dem_rugosity(dem, 0.5);  // two windows of two whole periods each way
  for (float v : rug.bands[0]) EXPECT_NEAR(v, exact, 1e-3 * exact);
  EXPECT_GT(exact, 1.3);
}

TEST(Grid, RugosityIgnoresNoDataAndRefusesMostlyEmptyWindows) {
  io::Raster dem = dem_of(100, 100, 0.01, [](double, double) { return 1.0; });
  for (std::size_t r = 0; r < 100; ++r)
    for (std::size_t c = 0; c < 100; ++c)
      if (c >= 50 || (r < 50 && c >= 30)) dem.bands[0][r * 100 + c] = NAN;
  const io::Raster rug = dem_rugosity(dem, 0.5);
  EXPECT_NEAR(rug.bands[0][0], 1.0, 1e-6);  // 60 % valid
  EXPECT_NEAR(rug.bands[0][2], 1.0, 1e-6);  // full
  EXPECT_TRUE(std::isnan(rug.bands[0][1]));
  EXPECT_TRUE(std::isnan(rug.bands[0][3]));
}

TEST(Grid, MeshFromDemAndRasterisedTopSurfaceRoundTrip) {
  io::Raster dem = dem_of(30, 20, 0.1, [](double x, double y) { return 0.5 * x + 0.1 * y * y; });
  dem.bands[0][5 * 30 + 7] = NAN;
  const io::TriangleMesh mesh = mesh_from_dem(dem);
  EXPECT_EQ(mesh.vertices.size(), 30u * 20u - 1u);
  EXPECT_EQ(mesh.faces.size(), 2u * 29u * 19u - 4u);  // the four quads around the hole lose one triangle each
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d n = (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]);
    ASSERT_GT(n.z(), 0.0);  // counter-clockwise from above
  }
  const io::Raster back = rasterise_top_surface(mesh, dem.x_min, dem.y_max, dem.dx, dem.cols, dem.rows);
  for (std::size_t i = 0; i < dem.bands[0].size(); ++i) {
    if (i == 5 * 30 + 7) continue;  // the hole is covered by the remaining triangles of its neighbourhood or not at all
    ASSERT_NEAR(back.bands[0][i], dem.bands[0][i], 1e-5) << i;
  }
}

TEST(Grid, TopSurfaceTakesTheHighestLayer) {
  io::TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 2}, {1, 0, 2}, {0, 1, 2}};
  m.faces = {{0, 1, 2}, {3, 5, 4}};
  const io::Raster r = rasterise_top_surface(m, 0.0, 1.0, 0.25, 4, 4);
  EXPECT_EQ(r.bands[0][3 * 4 + 0], 2.0f);  // centre (0.125, 0.125)
  EXPECT_TRUE(std::isnan(r.bands[0][0 * 4 + 3]));  // (0.875, 0.875) lies outside both
}

TEST(Grid, SummaryAndRankCorrelation) {
  const Summary s = summarise({3, NAN, 1, 2, 4, 5});
  EXPECT_EQ(s.count, 5u);
  EXPECT_EQ(s.median, 3.0);
  EXPECT_EQ(s.min, 1.0);
  EXPECT_EQ(s.max, 5.0);
  EXPECT_DOUBLE_EQ(s.mean, 3.0);
  EXPECT_NEAR(rank_correlation({1, 2, 3, 4}, {10, 20, 25, 100}), 1.0, 1e-12);
  EXPECT_NEAR(rank_correlation({1, 2, 3, 4}, {4, 3, 2, 1}), -1.0, 1e-12);
  EXPECT_NEAR(rank_correlation({1, 2, 3, NAN}, {1, 2, 3, -5}), 1.0, 1e-12);
}

TEST(Grid, SmoothingAveragesOverTheFootprint) {
  io::Raster dem = dem_of(11, 11, 0.1, [](double, double) { return 0.0; });
  dem.bands[0][5 * 11 + 5] = 9.0f;
  const io::Raster s = smooth_dem(dem, 0.3);  // 3 x 3 cells
  EXPECT_FLOAT_EQ(s.bands[0][5 * 11 + 5], 1.0f);
  EXPECT_FLOAT_EQ(s.bands[0][4 * 11 + 4], 1.0f);
  EXPECT_FLOAT_EQ(s.bands[0][3 * 11 + 3], 0.0f);
}
