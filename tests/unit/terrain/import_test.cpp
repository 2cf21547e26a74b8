#include <gtest/gtest.h>
#include <unistd.h>

#include <auvsurvey/core/error.hpp>
#include <auvsurvey/io/file.hpp>
#include <auvsurvey/io/mesh.hpp>
#include <auvsurvey/terrain/grid.hpp>
#include <auvsurvey/terrain/import.hpp>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <utility>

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

// What the whole import and DemTruth::open each say of `file` ("" where it opens).
std::pair<std::string, std::string> refusals(const std::string& file) {
  std::string whole_error, dem_error;
  try {
    import_truth_surface(file);
  } catch (const Error& e) {
    whole_error = e.what();
  }
  try {
    DemTruth::open(file);
  } catch (const Error& e) {
    dem_error = e.what();
  }
  return {whole_error, dem_error};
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

// DemTruth's blocks are import_truth_surface's mesh, face for face and bit
// for bit, in its order: every face of the whole mesh whose cell lies in the
// block, and no other (a map set's evaluation reads a DEM truth this way).
TEST_F(ImportTest, DemTruthBlocksAreTheWholeMeshFaces) {
  io::Raster r = bowl_depths();
  // Cells of 0.1 m off a round origin: a window's own x_min + c dx would
  // round otherwise than the whole grid's.
  r.dx = r.dy = 0.1;
  r.x_min = 500000.3;
  r.y_max = 8700004.7;
  r.bands[0][3 * 10 + 4] = NAN;  // holes: cells of three corners, and of fewer
  r.bands[0][6 * 10 + 9] = NAN;
  io::write_geotiff(path("bowl.tif"), r);
  const TruthSurface whole = import_truth_surface(path("bowl.tif"));
  std::unique_ptr<DemTruth> dem = DemTruth::open(path("bowl.tif"));
  ASSERT_TRUE(dem);
  EXPECT_EQ(dem->vertices(), whole.mesh.vertices.size());
  double x_lo = INFINITY, x_hi = -INFINITY, y_lo = INFINITY, y_hi = -INFINITY, z_lo = INFINITY, z_hi = -INFINITY;
  for (const auto& v : whole.mesh.vertices) {
    x_lo = std::min(x_lo, v.x()), x_hi = std::max(x_hi, v.x());
    y_lo = std::min(y_lo, v.y()), y_hi = std::max(y_hi, v.y());
    z_lo = std::min(z_lo, v.z()), z_hi = std::max(z_hi, v.z());
  }
  EXPECT_EQ(dem->x_lo(), x_lo);
  EXPECT_EQ(dem->x_hi(), x_hi);
  EXPECT_EQ(dem->y_lo(), y_lo);
  EXPECT_EQ(dem->y_hi(), y_hi);
  EXPECT_EQ(dem->z_lo(), z_lo);
  EXPECT_EQ(dem->z_hi(), z_hi);
  // A face's corners, as numbers, for comparing faces of two meshes.
  auto corners = [](const io::TriangleMesh& m, std::size_t f) {
    std::array<double, 9> c{};
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) c[3 * k + a] = m.vertices[static_cast<std::size_t>(m.faces[f][k])][a];
    return c;
  };
  for (const auto& [r0, r1, c0, c1] : {std::array<std::size_t, 4>{0, 7, 0, 9}, {2, 5, 3, 7}, {0, 1, 8, 9},
                                       {5, 99, 6, 99}, {3, 4, 4, 5}}) {
    const io::TriangleMesh block = dem->cells(r0, r1, c0, c1);
    // The whole mesh's faces whose corners all lie in the block's rows and columns.
    std::vector<std::array<double, 9>> expected;
    for (std::size_t f = 0; f < whole.mesh.faces.size(); ++f) {
      bool inside = true;
      for (int k = 0; k < 3; ++k) {
        const auto& v = whole.mesh.vertices[static_cast<std::size_t>(whole.mesh.faces[f][k])];
        const double c = (v.x() - r.x_min) / r.dx - 0.5, row = (r.y_max - v.y()) / r.dy - 0.5;
        inside = inside && c > static_cast<double>(c0) - 0.1 && c < static_cast<double>(c1) + 0.1 &&
                 row > static_cast<double>(r0) - 0.1 && row < static_cast<double>(r1) + 0.1;
      }
      if (inside) expected.push_back(corners(whole.mesh, f));
    }
    ASSERT_EQ(block.faces.size(), expected.size()) << r0 << " " << c0;
    for (std::size_t f = 0; f < expected.size(); ++f) EXPECT_EQ(corners(block, f), expected[f]) << f;
  }
  // What the whole import refuses, DemTruth refuses with its words.
  io::Raster far = bowl_depths();
  far.bands[0][5] = 2e7f;
  io::write_geotiff(path("far.tif"), far);
  const auto [whole_error, dem_error] = refusals(path("far.tif"));
  EXPECT_FALSE(whole_error.empty());
  EXPECT_EQ(dem_error, whole_error);
  // A mesh is read whole.
  io::TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.faces = {{0, 1, 2}};
  io::write_ply(path("m.ply"), mesh);
  EXPECT_FALSE(DemTruth::open(path("m.ply")));
}

// Valid cells that never make a face (a checkerboard): DemTruth refuses
// such a DEM as the whole import does, in the same words.
TEST_F(ImportTest, DemTruthRefusesADemOfNoFaceAsTheWholeImport) {
  io::Raster sparse = bowl_depths();
  for (std::size_t r = 0; r < sparse.rows; ++r)
    for (std::size_t c = 0; c < sparse.cols; ++c)
      if ((r + c) % 2 == 1) sparse.bands[0][r * sparse.cols + c] = std::nanf("");
  io::write_geotiff(path("sparse.tif"), sparse);
  const auto [whole_error, dem_error] = refusals(path("sparse.tif"));
  EXPECT_NE(whole_error.find("no two adjacent valid cells"), std::string::npos) << whole_error;
  EXPECT_EQ(dem_error, whole_error);
  // One more valid cell makes a face: DemTruth opens it.
  sparse.bands[0][0] = sparse.bands[0][1] = 19.0f;
  io::write_geotiff(path("sparse2.tif"), sparse);
  EXPECT_TRUE(DemTruth::open(path("sparse2.tif")));
}
