#include <gtest/gtest.h>
#include <unistd.h>

#include <auvsurvey/core/error.hpp>
#include <auvsurvey/io/file.hpp>
#include <auvsurvey/terrain/grid.hpp>
#include <auvsurvey/terrain/import.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "../scratch_dir.hpp"

using namespace auvsurvey;
using namespace auvsurvey::terrain;

namespace {

class ImportTest : public test_support::ScratchDirTest {};

// Depths of a bowl, positive down, on 10 x 8 cells of 0.5 m at a UTM-like origin.
io::Raster bowl_depths() {
  io::Raster r;
  r.cols = 10;
  r.rows = 8;
  r.dx = r.dy = 0.5;
  r.x_min = 500000.0;
  r.y_max = 8700004.0;
  r.crs_wkt = "LOCAL_CS[\"test\",UNIT[\"metre\",1]]";
  r.bands.assign(1, std::vector<float>(80));
  for (std::size_t y = 0; y < 8; ++y)
    for (std::size_t x = 0; x < 10; ++x) {
      const double dx = r.x_of(x) - 500002.5, dy = r.y_of(y) - 8700002.0;
      r.bands[0][y * 10 + x] = static_cast<float>(20.0 - 0.1 * (dx * dx + dy * dy));
    }
  r.bands[0][0] = NAN;
  return r;
}

}  // namespace

TEST_F(ImportTest, DemDepthsCropAndRecentre) {
  io::write_geotiff(path("bowl.tif"), bowl_depths());
  ImportOptions o;
  o.depth_positive_down = true;
  ImportReport rep;
  Terrain t = import_terrain(path("bowl.tif"), o, &rep);
  EXPECT_FALSE(rep.from_mesh);
  EXPECT_TRUE(rep.negated);
  EXPECT_EQ(rep.valid_cells, 79u);
  EXPECT_EQ(t.dem.cols, 10u);
  EXPECT_NE(t.dem.crs_wkt.find("test"), std::string::npos);
  EXPECT_FLOAT_EQ(t.dem.bands[0][1], -bowl_depths().bands[0][1]);
  EXPECT_EQ(t.mesh.vertices.size(), 79u);
  EXPECT_EQ(t.mesh.faces.size(), 2u * 9u * 7u - 1u);
  for (const auto& v : t.mesh.vertices) ASSERT_LT(v.z(), -17.0);
  // Texture covers the extent, dark where no data.
  EXPECT_EQ(t.texture.width, 500u);  // 5 m at 0.01 m
  EXPECT_EQ(t.texture.rgb[0], 51);

  o.crop = std::array<double, 4>{500001.0, 8700001.0, 500004.0, 8700003.0};
  o.recentre = true;
  t = import_terrain(path("bowl.tif"), o, &rep);
  EXPECT_EQ(t.dem.cols, 6u);
  EXPECT_EQ(t.dem.rows, 4u);
  EXPECT_DOUBLE_EQ(rep.offset.x(), 500002.5);
  EXPECT_DOUBLE_EQ(rep.offset.y(), 8700002.0);
  EXPECT_DOUBLE_EQ(t.x_min(), -1.5);
  EXPECT_DOUBLE_EQ(t.y_max(), 1.0);
  EXPECT_TRUE(t.dem.crs_wkt.empty());
  std::vector<float> h = t.dem.bands[0];
  std::nth_element(h.begin(), h.begin() + 12, h.end());
  EXPECT_FLOAT_EQ(h[12], 0.0f);  // median at zero
  // The bowl's deepest point is at the extent's centre after recentring.
  EXPECT_NEAR(t.height_at(0.0, 0.0), -20.0 + 0.1 * 0.25 * 0.25 * 2 - rep.offset.z(), 0.02);
}

TEST_F(ImportTest, AllNoDataAndBadOptions) {
  io::Raster r = bowl_depths();
  for (float& v : r.bands[0]) v = NAN;
  io::write_geotiff(path("void.tif"), r);
  EXPECT_THROW(import_terrain(path("void.tif"), {}), Error);
  io::write_geotiff(path("bowl.tif"), bowl_depths());
  ImportOptions o;
  o.crop = std::array<double, 4>{0, 0, 1, 1};
  EXPECT_THROW(import_terrain(path("bowl.tif"), o), UsageError);
  o.crop = std::array<double, 4>{500003, 8700001, 500001, 8700003};
  EXPECT_THROW(import_terrain(path("bowl.tif"), o), UsageError);
  ImportOptions res;
  res.resolution_m = 0.1;  // a DEM keeps its cells
  EXPECT_THROW(import_terrain(path("bowl.tif"), res), UsageError);
  std::ofstream(path("notes.txt")) << "not a raster\n";
  EXPECT_THROW(import_terrain(path("notes.txt"), {}), Error);
  EXPECT_THROW(import_terrain(path("absent.tif"), {}), Error);
}

TEST_F(ImportTest, MeshIsKeptAndItsTopSurfaceRasterised) {
  // A tilted plane's mesh: its rasterised DEM is the plane.
  io::Raster plane;
  plane.cols = 21;
  plane.rows = 11;
  plane.dx = plane.dy = 0.1;
  plane.x_min = 1.0;
  plane.y_max = 2.0;
  plane.bands.assign(1, std::vector<float>(21 * 11));
  for (std::size_t y = 0; y < 11; ++y)
    for (std::size_t x = 0; x < 21; ++x)
      plane.bands[0][y * 21 + x] = static_cast<float>(0.3 * plane.x_of(x) + 0.2 * plane.y_of(y));
  const io::TriangleMesh mesh = mesh_from_dem(plane);
  io::write_ply(path("plane.ply"), mesh);
  ImportOptions o;
  o.resolution_m = 0.05;
  ImportReport rep;
  const Terrain t = import_terrain(path("plane.ply"), o, &rep);
  EXPECT_TRUE(rep.from_mesh);
  EXPECT_EQ(t.mesh.vertices, mesh.vertices);
  EXPECT_EQ(t.dem.cols, 40u);
  EXPECT_EQ(t.dem.rows, 20u);
  for (std::size_t r = 0; r < t.dem.rows; ++r)
    for (std::size_t c = 0; c < t.dem.cols; ++c) {
      const float z = t.dem.bands[0][r * t.dem.cols + c];
      ASSERT_TRUE(std::isnan(z) || std::abs(z - (0.3 * t.dem.x_of(c) + 0.2 * t.dem.y_of(r))) < 1e-5);
    }
  EXPECT_GT(rep.valid_cells, 700u);
  // Depths: negated; faces that were counter-clockwise from above still are.
  o.depth_positive_down = true;
  const Terrain d = import_terrain(path("plane.ply"), o);
  const auto& f = d.mesh.faces[0];
  const Eigen::Vector3d n = (d.mesh.vertices[f[1]] - d.mesh.vertices[f[0]]).cross(d.mesh.vertices[f[2]] - d.mesh.vertices[f[0]]);
  EXPECT_GT(n.z(), 0.0);
  EXPECT_DOUBLE_EQ(d.mesh.vertices[5].z(), -mesh.vertices[5].z());
}

TEST_F(ImportTest, RealReefAndCoral) {
  const std::string shared = AUVSURVEY_SHARED_DATA;
  if (!std::filesystem::exists(shared + "/reef-phr/PHR_080619PM_DEM_1cm.tif")) GTEST_SKIP() << "no ../shared/data";
  ImportOptions o;
  o.crop = std::array<double, 4>{-1.0, 5.0, 1.0, 7.0};
  const Terrain reef = import_terrain(shared + "/reef-phr/PHR_080619PM_DEM_1cm.tif", o);
  EXPECT_EQ(reef.dem.cols, 200u);
  EXPECT_EQ(reef.dem.rows, 200u);
  const Summary s = summarise(dem_rugosity(reef.dem, 1.0).bands[0]);
  EXPECT_GT(s.count, 0u);
  EXPECT_GT(s.min, 1.2);  // real reef at 1 cm
  EXPECT_LT(s.max, 2.9);
  const Terrain coral = import_terrain(shared + "/coral-mcap/mcap.ply", {});
  EXPECT_EQ(coral.mesh.faces.size(), 10939u);
  EXPECT_DOUBLE_EQ(coral.dem.dx, 0.005);
  Eigen::Vector3d lo, hi;
  io::bounding_box(coral.mesh, lo, hi);
  float top = -INFINITY;
  for (float z : coral.dem.bands[0])
    if (!std::isnan(z)) top = std::max(top, z);
  EXPECT_LE(top, hi.z() + 1e-6);
  EXPECT_GT(top, hi.z() - 0.01);
}
