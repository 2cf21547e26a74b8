// The writers and the reader that take a raster or a mesh a few rows at a
// time (terrain-make's bands): the same bytes and values as the ones that
// take it whole, and Errors where the pieces do not add up.
#include <gtest/gtest.h>

#include <auvsurvey/core/error.hpp>
#include <auvsurvey/io/file.hpp>
#include <auvsurvey/io/mesh.hpp>
#include <auvsurvey/io/raster.hpp>

#include <cmath>
#include <filesystem>
#include <limits>

#include "../scratch_dir.hpp"

using namespace auvsurvey;

namespace {

class StreamedWriters : public test_support::ScratchDirTest {};

// 300 x 520 cells (2 x 3 tiles of 256, the last ones part tiles), NaN holes.
io::Raster pattern(int bands) {
  io::Raster r;
  r.cols = 300;
  r.rows = 520;
  r.x_min = 500000.0;
  r.y_max = 8700000.0;
  r.dx = 0.1;
  r.dy = 0.2;
  r.metadata = {{"SITE", "test"}};
  for (int b = 0; b < bands; ++b) {
    r.band_names.push_back(b == 0 ? "height_m" : "weight");
    r.band_long_names.push_back(b == 0 ? "height above the datum" : "");
    std::vector<float> v(r.cols * r.rows);
    for (std::size_t i = 0; i < v.size(); ++i)
      v[i] = (i % 97 == 3) ? std::numeric_limits<float>::quiet_NaN()
                           : static_cast<float>(std::sin(0.001 * static_cast<double>(i * (b + 1))) * 10.0);
    r.bands.push_back(std::move(v));
  }
  return r;
}

TEST_F(StreamedWriters, GeoTiffRowsGiveWriteGeotiffsBytes) {
  for (int bands : {1, 2}) {
    const io::Raster r = pattern(bands);
    io::write_geotiff(path("whole.tif"), r);
    const std::string whole = io::read_file(path("whole.tif"));
    for (std::size_t chunk : {std::size_t{1}, std::size_t{7}, std::size_t{256}, std::size_t{1000}}) {
      SCOPED_TRACE("bands " + std::to_string(bands) + ", rows a call " + std::to_string(chunk));
      io::Raster header = r;
      header.bands.clear();
      {
        io::GeoTiffRowWriter out(path("rows.tif"), header, bands);
        for (std::size_t row = 0; row < r.rows; row += chunk) {
          const std::size_t n = std::min(chunk, r.rows - row);
          std::vector<const float*> rows;
          for (const auto& band : r.bands) rows.push_back(band.data() + row * r.cols);
          out.write_rows(n, rows);
        }
        out.commit();
      }
      EXPECT_EQ(io::read_file(path("rows.tif")), whole);
      // No temporary is left beside it.
      std::size_t files = 0;
      for (const auto& entry : std::filesystem::directory_iterator(dir_)) files += entry.is_regular_file();
      EXPECT_EQ(files, 2u);
    }
  }
}

TEST_F(StreamedWriters, GeoTiffRowsThatDoNotAddUpAreErrors) {
  io::Raster header = pattern(1);
  const std::vector<float> data = header.bands[0];
  header.bands.clear();
  {
    io::GeoTiffRowWriter out(path("short.tif"), header);
    out.write_rows(100, {data.data()});
    EXPECT_THROW(out.commit(), Error);
  }
  EXPECT_FALSE(std::filesystem::exists(path("short.tif")));
  {
    io::GeoTiffRowWriter out(path("long.tif"), header);
    out.write_rows(header.rows, {data.data()});
    EXPECT_THROW(out.write_rows(1, {data.data()}), Error);
    EXPECT_THROW(out.write_rows(0, {data.data(), data.data()}), Error);  // two bands for one
  }
  EXPECT_FALSE(std::filesystem::exists(path("long.tif")));
  header.dx = 0.0;
  EXPECT_THROW(io::GeoTiffRowWriter(path("bad.tif"), header), Error);
  for (const auto& entry : std::filesystem::directory_iterator(dir_)) ADD_FAILURE() << entry.path() << " left";
}

TEST_F(StreamedWriters, RasterRowsAreReadRastersRowsNorthUp) {
  const io::Raster r = pattern(2);
  io::write_geotiff(path("a.tif"), r);
  io::RasterRowReader reader(path("a.tif"));
  EXPECT_EQ(reader.header().cols, r.cols);
  EXPECT_EQ(reader.header().rows, r.rows);
  EXPECT_DOUBLE_EQ(reader.header().dy, r.dy);
  EXPECT_EQ(reader.header().band_names, r.band_names);
  EXPECT_TRUE(reader.header().bands.empty());
  const io::Raster whole = io::read_raster(path("a.tif"));
  std::vector<float> rows(13 * r.cols);
  reader.read_rows(200, 13, rows.data());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const float expected = whole.bands[0][200 * r.cols + i];
    if (std::isnan(expected)) EXPECT_TRUE(std::isnan(rows[i])) << i;
    else EXPECT_EQ(rows[i], expected) << i;
  }
  EXPECT_THROW(reader.read_rows(510, 11, rows.data()), Error);
  // A raster whose rows run north is given north-up, as read_raster gives it.
  io::Raster small;
  small.cols = 2;
  small.rows = 3;
  small.bands.assign(1, {1, 2, 3, 4, 5, 6});
  io::write_geotiff(path("data.tif"), small);
  const std::string vrt = file("south.vrt",
                               "<VRTDataset rasterXSize=\"2\" rasterYSize=\"3\">\n"
                               "<GeoTransform>10, 0.5, 0, 20, 0, 0.5</GeoTransform>\n"
                               "<VRTRasterBand dataType=\"Float32\" band=\"1\"><SimpleSource>"
                               "<SourceFilename relativeToVRT=\"1\">data.tif</SourceFilename><SourceBand>1</SourceBand>"
                               "</SimpleSource></VRTRasterBand></VRTDataset>\n");
  io::RasterRowReader south(vrt);
  EXPECT_DOUBLE_EQ(south.header().y_max, 21.5);
  std::vector<float> all(6);
  south.read_rows(0, 3, all.data());
  EXPECT_EQ(all, (std::vector<float>{5, 6, 3, 4, 1, 2}));
}

TEST_F(StreamedWriters, PlyStreamGivesWritePlysBytes) {
  io::TriangleMesh mesh;
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 7; ++c) mesh.vertices.emplace_back(0.1 * c + 1e6, 0.2 * r, std::sin(c * 0.3 + r));
  for (int r = 0; r + 1 < 5; ++r)
    for (int c = 0; c + 1 < 7; ++c) {
      const int nw = r * 7 + c;
      mesh.faces.emplace_back(nw + 7, nw + 8, nw + 1);
      mesh.faces.emplace_back(nw + 7, nw + 1, nw);
    }
  io::write_ply(path("whole.ply"), mesh);
  {
    io::PlyStreamWriter out(path("stream.ply"), mesh.vertices.size(), mesh.faces.size());
    for (const auto& v : mesh.vertices) out.add_vertex(v.x(), v.y(), v.z());
    for (const auto& f : mesh.faces) out.add_face(f[0], f[1], f[2]);
    out.commit();
  }
  EXPECT_EQ(io::read_file(path("stream.ply")), io::read_file(path("whole.ply")));
}

TEST_F(StreamedWriters, PlyStreamThatDoesNotAddUpIsAnError) {
  {
    io::PlyStreamWriter out(path("a.ply"), 3, 1);
    out.add_vertex(0, 0, 0);
    EXPECT_THROW(out.add_face(0, 1, 2), Error);  // before every vertex
    EXPECT_THROW(out.add_vertex(0, std::nan(""), 0), Error);
    out.add_vertex(1, 0, 0);
    out.add_vertex(0, 1, 0);
    EXPECT_THROW(out.add_vertex(1, 1, 0), Error);  // one more than counted
    EXPECT_THROW(out.add_face(0, 1, 3), Error);     // past the vertices
    EXPECT_THROW(out.commit(), Error);             // the face is missing
  }
  EXPECT_FALSE(std::filesystem::exists(path("a.ply")));
  EXPECT_THROW(io::PlyStreamWriter(path("b.ply"), std::uint64_t{1} << 31, 0), Error);
  EXPECT_FALSE(std::filesystem::exists(path("b.ply")));
}

}  // namespace
