#include <gtest/gtest.h>
#include <unistd.h>

#include <auvsurvey/core/error.hpp>
#include <auvsurvey/io/file.hpp>
#include <auvsurvey/terrain/terrain.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "../scratch_dir.hpp"

using namespace auvsurvey;

namespace {

class TerrainTest : public test_support::ScratchDirTest {};

// A DEM of the plane z = 0.3 x - 0.2 y + 1 on a 4 x 3 grid of 0.5 m cells.
terrain::Terrain plane_terrain() {
  terrain::Terrain t;
  t.dem.cols = 4;
  t.dem.rows = 3;
  t.dem.x_min = 10.0;
  t.dem.y_max = 21.5;
  t.dem.dx = t.dem.dy = 0.5;
  t.dem.band_names = {"height_m"};
  t.dem.bands.assign(1, std::vector<float>(12));
  for (std::size_t r = 0; r < 3; ++r)
    for (std::size_t c = 0; c < 4; ++c)
      t.dem.bands[0][r * 4 + c] = static_cast<float>(0.3 * t.dem.x_of(c) - 0.2 * t.dem.y_of(r) + 1.0);
  t.texture.width = 2;
  t.texture.height = 1;
  t.texture.rgb = {0, 0, 0, 255, 255, 51};
  t.mesh.vertices = {{10, 20, 0}, {12, 20, 0}, {12, 21.5, 0}};
  t.mesh.faces = {{0, 1, 2}};
  return t;
}

}  // namespace

TEST_F(TerrainTest, HeightIsBilinearAndExactOnAPlane) {
  terrain::Terrain t = plane_terrain();
  EXPECT_DOUBLE_EQ(t.x_max(), 12.0);
  EXPECT_DOUBLE_EQ(t.y_min(), 20.0);
  for (double x : {10.25, 10.6, 11.0, 11.75})
    for (double y : {20.25, 20.9, 21.25}) EXPECT_NEAR(t.height_at(x, y), 0.3 * x - 0.2 * y + 1.0, 1e-5) << x << "," << y;
  // Between the outermost cell centres and the extent the edge value holds.
  EXPECT_NEAR(t.height_at(10.0, 20.25), 0.3 * 10.25 - 0.2 * 20.25 + 1.0, 1e-5);
  EXPECT_TRUE(std::isnan(t.height_at(9.99, 21.0)));
  EXPECT_TRUE(std::isnan(t.height_at(11.0, 21.51)));
  EXPECT_TRUE(std::isnan(t.height_at(NAN, 21.0)));
  t.dem.bands[0][1 * 4 + 1] = NAN;  // centre (10.75, 20.75)
  EXPECT_TRUE(std::isnan(t.height_at(10.6, 20.9)));
  EXPECT_TRUE(std::isnan(t.height_at(10.75, 20.75)));
  EXPECT_FALSE(std::isnan(t.height_at(11.75, 21.25)));
}

TEST_F(TerrainTest, TextureIsBilinearBetweenPixelCentres) {
  terrain::Terrain t = plane_terrain();
  // Pixel centres at x = 10.5 and 11.5.
  EXPECT_NEAR(t.albedo_at(10.5, 21.0).x(), 0.0, 1e-12);
  EXPECT_NEAR(t.albedo_at(11.5, 21.0).x(), 1.0, 1e-12);
  EXPECT_NEAR(t.albedo_at(11.0, 21.0).x(), 0.5, 1e-12);
  EXPECT_NEAR(t.albedo_at(10.75, 20.1).z(), 0.25 * 0.2, 1e-12);
  EXPECT_NEAR(t.albedo_at(5.0, 0.0).y(), 0.0, 1e-12);  // outside: the edge pixel
}

TEST_F(TerrainTest, SaveLoadRoundTrip) {
  terrain::Terrain t = plane_terrain();
  terrain::save_terrain(path("t"), t);
  for (const char* ext : {".ply", ".tif", ".png"}) EXPECT_TRUE(std::filesystem::exists(path(std::string("t") + ext)));
  for (const std::string& name : {path("t"), path("t.tif"), path("t.ply")}) {
    terrain::Terrain back = terrain::load_terrain(name);
    EXPECT_EQ(back.mesh.vertices, t.mesh.vertices);
    EXPECT_EQ(back.dem.cols, 4u);
    EXPECT_EQ(back.dem.bands[0], t.dem.bands[0]);
    EXPECT_EQ(back.dem.band_names, std::vector<std::string>{"height_m"});
    EXPECT_EQ(back.texture.rgb, t.texture.rgb);
    EXPECT_EQ(back.texture.width, 2u);
    EXPECT_DOUBLE_EQ(back.height_at(11.0, 21.0), t.height_at(11.0, 21.0));
  }
}

TEST_F(TerrainTest, MissingOrBadPartsAreErrors) {
  terrain::Terrain t = plane_terrain();
  terrain::save_terrain(path("t"), t);
  std::filesystem::remove(path("t.png"));
  EXPECT_THROW(terrain::load_terrain(path("t")), Error);
  std::ofstream(path("t.png")) << "\x89PNG\r\n\x1a\n garbage that is not a png image at all";
  EXPECT_THROW(terrain::load_terrain(path("t")), Error);
  EXPECT_THROW(terrain::load_terrain(path("none")), Error);
  EXPECT_THROW(terrain::save_terrain("-", t), UsageError);
}
