#include <gtest/gtest.h>
#include <unistd.h>

#include <auvsurvey/core/error.hpp>
#include <auvsurvey/io/file.hpp>
#include <auvsurvey/io/raster.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "../scratch_dir.hpp"

using namespace auvsurvey;

namespace {

class RasterTest : public test_support::ScratchDirTest {};

const char* kWgs84 =
    "GEOGCS[\"WGS 84\",DATUM[\"WGS_1984\",SPHEROID[\"WGS 84\",6378137,298.257223563]],PRIMEM[\"Greenwich\",0],"
    "UNIT[\"degree\",0.0174532925199433]]";

}  // namespace

TEST_F(RasterTest, GeoTiffRoundTripKeepsValuesNoDataGeoreferenceAndCrs) {
  io::Raster r;
  r.cols = 5;
  r.rows = 3;
  r.x_min = 500100.25;
  r.y_max = 8700200.5;
  r.dx = 0.5;
  r.dy = 0.25;
  r.crs_wkt = kWgs84;
  r.band_names = {"height_m", "rugosity"};
  r.bands.assign(2, std::vector<float>(15));
  for (std::size_t i = 0; i < 15; ++i) {
    r.bands[0][i] = static_cast<float>(i) * 0.1f - 0.7f;
    r.bands[1][i] = 1.0f + static_cast<float>(i) / 7.0f;
  }
  r.bands[0][4] = NAN;
  io::write_geotiff(path("r.tif"), r);
  io::Raster back = io::read_raster(path("r.tif"));
  EXPECT_EQ(back.cols, 5u);
  EXPECT_EQ(back.rows, 3u);
  EXPECT_EQ(back.x_min, r.x_min);
  EXPECT_EQ(back.y_max, r.y_max);
  EXPECT_EQ(back.dx, r.dx);
  EXPECT_EQ(back.dy, r.dy);
  EXPECT_NE(back.crs_wkt.find("WGS 84"), std::string::npos);
  EXPECT_EQ(back.band_names, r.band_names);
  ASSERT_EQ(back.bands.size(), 2u);
  for (std::size_t i = 0; i < 15; ++i) {
    if (i == 4) {
      EXPECT_TRUE(std::isnan(back.bands[0][i]));
    } else {
      EXPECT_EQ(back.bands[0][i], r.bands[0][i]) << i;
    }
    EXPECT_EQ(back.bands[1][i], r.bands[1][i]) << i;
  }
  EXPECT_DOUBLE_EQ(back.x_of(0), 500100.5);
  EXPECT_DOUBLE_EQ(back.y_of(2), 8700200.5 - 2.5 * 0.25);
  // Same raster, same bytes.
  io::write_geotiff(path("again.tif"), r);
  EXPECT_EQ(io::read_file(path("r.tif")), io::read_file(path("again.tif")));
}

TEST_F(RasterTest, AsciiGridWithNoDataAndLowerLeftCorner) {
  // Esri ASCII grid: row 0 is the northern row; xllcorner/yllcorner is the outer corner.
  const std::string p = file("dem.asc",
                             "ncols 3\nnrows 2\nxllcorner 10\nyllcorner 20\ncellsize 0.5\nNODATA_value -9999\n"
                             "1 2 3\n4 -9999 6\n");
  io::Raster r = io::read_raster(p);
  EXPECT_EQ(r.cols, 3u);
  EXPECT_EQ(r.rows, 2u);
  EXPECT_DOUBLE_EQ(r.x_min, 10.0);
  EXPECT_DOUBLE_EQ(r.y_max, 21.0);
  EXPECT_DOUBLE_EQ(r.dx, 0.5);
  ASSERT_EQ(r.bands.size(), 1u);
  EXPECT_EQ(r.bands[0][0], 1.0f);
  EXPECT_EQ(r.bands[0][5], 6.0f);
  EXPECT_TRUE(std::isnan(r.bands[0][4]));
}

TEST_F(RasterTest, SouthUpRastersAreTurnedNorthUp) {
  io::Raster r;
  r.cols = 2;
  r.rows = 3;
  r.bands.assign(1, {1, 2, 3, 4, 5, 6});
  io::write_geotiff(path("data.tif"), r);
  // A VRT over the same cells whose geotransform has rows running north (dy > 0).
  const std::string vrt = file("south.vrt",
                               "<VRTDataset rasterXSize=\"2\" rasterYSize=\"3\">\n"
                               "<GeoTransform>10, 0.5, 0, 20, 0, 0.5</GeoTransform>\n"
                               "<VRTRasterBand dataType=\"Float32\" band=\"1\"><SimpleSource>"
                               "<SourceFilename relativeToVRT=\"1\">data.tif</SourceFilename><SourceBand>1</SourceBand>"
                               "</SimpleSource></VRTRasterBand></VRTDataset>\n");
  const io::Raster back = io::read_raster(vrt);
  EXPECT_DOUBLE_EQ(back.y_max, 21.5);
  EXPECT_DOUBLE_EQ(back.dy, 0.5);
  EXPECT_EQ(back.bands[0], (std::vector<float>{5, 6, 3, 4, 1, 2}));
}

TEST_F(RasterTest, HeaderClaimingMoreThanTheFileHoldsFailsEarly) {
  // 1.6e9 cells claimed, three values present: an error, not 6 GB of zeros.
  EXPECT_THROW(io::read_raster(file("huge.asc", "ncols 40000\nnrows 40000\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n")),
               Error);
  EXPECT_THROW(io::read_raster(file("huger.asc", "ncols 100000\nnrows 100000\nxllcorner 0\nyllcorner 0\ncellsize 1\n1\n")),
               Error);
}

TEST_F(RasterTest, BadFilesAreErrors) {
  EXPECT_THROW(io::read_raster(path("missing.tif")), Error);
  EXPECT_THROW(io::read_raster(file("empty.tif", "")), Error);
  EXPECT_THROW(io::read_raster(file("text.tif", "this is not a raster\n")), Error);
  EXPECT_THROW(io::read_raster(file("header.tif", std::string("II*\0\x08\0\0\0\x10\0", 10))), Error);
  EXPECT_THROW(io::read_raster(dir_.string()), Error);
  // A truncated GeoTIFF.
  io::Raster r;
  r.cols = r.rows = 64;
  r.bands.assign(1, std::vector<float>(64 * 64, 1.5f));
  io::write_geotiff(path("ok.tif"), r);
  const std::string whole = io::read_file(path("ok.tif"));
  EXPECT_THROW(io::read_raster(file("cut.tif", whole.substr(0, whole.size() / 2))), Error);
}

TEST_F(RasterTest, WriteRefusesInconsistentRasters) {
  io::Raster r;
  r.cols = 4;
  r.rows = 4;
  r.bands.assign(1, std::vector<float>(15));
  EXPECT_THROW(io::write_geotiff(path("bad.tif"), r), Error);
  EXPECT_FALSE(std::filesystem::exists(path("bad.tif")));
  r.bands[0].resize(16);
  r.dx = 0.0;
  EXPECT_THROW(io::write_geotiff(path("bad.tif"), r), Error);
}

TEST_F(RasterTest, RealReefDem) {
  const std::string real = std::string(AUVSURVEY_SHARED_DATA) + "/reef-phr/PHR_080619PM_DEM_1cm.tif";
  if (!std::filesystem::exists(real)) GTEST_SKIP() << "no ../shared/data";
  io::Raster r = io::read_raster(real);
  EXPECT_EQ(r.cols, 415u);
  EXPECT_EQ(r.rows, 2512u);
  EXPECT_NEAR(r.dx, 0.01, 1e-12);
  EXPECT_NEAR(r.x_min, -2.331327245060520, 1e-12);
  std::size_t valid = 0;
  float lo = INFINITY, hi = -INFINITY;
  for (float v : r.bands[0])
    if (!std::isnan(v)) {
      ++valid;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  EXPECT_NEAR(static_cast<double>(valid) / r.bands[0].size(), 0.24, 0.01);
  EXPECT_NEAR(lo, 7.85, 0.01);
  EXPECT_NEAR(hi, 10.27, 0.01);
}
