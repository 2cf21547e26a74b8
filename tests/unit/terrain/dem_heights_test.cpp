// terrain::dem_heights_at (issue 28): the DEM read in bands of rows gives
// Terrain::height_at's heights, across the bands' seams, at the edges and
// next to missing cells.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "../scratch_dir.hpp"
#include "auvsurvey/io/raster.hpp"
#include "auvsurvey/terrain/terrain.hpp"

using namespace auvsurvey;
using auvsurvey::test_support::ScratchDirTest;

class DemHeightsTest : public ScratchDirTest {};

TEST_F(DemHeightsTest, BandsGiveTheWholeDemsHeights) {
  // 700 rows: bands of 256 rows meet twice; some cells missing.
  io::Raster dem;
  dem.cols = 90;
  dem.rows = 700;
  dem.dx = dem.dy = 0.1;
  dem.x_min = 512300.0;
  dem.y_max = 8012400.0;
  dem.band_names = {"height_m"};
  dem.bands.assign(1, std::vector<float>(dem.cols * dem.rows));
  for (std::size_t r = 0; r < dem.rows; ++r)
    for (std::size_t c = 0; c < dem.cols; ++c)
      dem.bands[0][r * dem.cols + c] = static_cast<float>(std::sin(0.07 * r) + 0.3 * std::cos(0.11 * c) - 20.0);
  for (std::size_t r : {10, 255, 256, 511, 699}) dem.bands[0][r * dem.cols + 40] = NAN;
  io::write_geotiff(path("t.tif"), dem);
  const terrain::Terrain whole = terrain::load_terrain_dem(path("t.tif"));

  std::vector<Eigen::Vector2d> points;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> x(dem.x_min - 0.5, dem.x_min + 9.5), y(dem.y_max - 70.5, dem.y_max + 0.5);
  for (int i = 0; i < 4000; ++i) points.emplace_back(x(rng), y(rng));
  // Rows at the bands' seams (row 255/256: y_max - 25.55 m), the edges and corners.
  for (double dy : {25.55, 25.5, 25.6, 51.15, 51.1, 0.0, 0.05, 69.95, 70.0})
    for (double dx : {0.0, 0.05, 4.0, 4.05, 8.95, 9.0}) points.emplace_back(dem.x_min + dx, dem.y_max - dy);

  const std::vector<double> banded = terrain::dem_heights_at(path("t.tif"), points);
  ASSERT_EQ(banded.size(), points.size());
  std::size_t differ = 0, finite = 0, missing = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double h = whole.height_at(points[i].x(), points[i].y());
    differ += !((std::isnan(h) && std::isnan(banded[i])) || h == banded[i]);
    finite += std::isfinite(h);
    missing += std::isnan(h);
  }
  EXPECT_EQ(differ, 0u);
  EXPECT_GT(finite, 3000u);
  EXPECT_GT(missing, 100u);  // off the DEM and next to its missing cells
  const io::Raster grid = terrain::dem_grid(path("t"));
  EXPECT_EQ(grid.cols, dem.cols);
  EXPECT_EQ(grid.rows, dem.rows);
  EXPECT_TRUE(grid.bands.empty());
}
