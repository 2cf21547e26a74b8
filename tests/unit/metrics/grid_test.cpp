// Grid outputs: world coordinates with the map's frame origin applied, the
// CRS and band names in GeoTIFF (read back through io::read_raster), CSV
// schema, PNG through OpenCV's reader.
#include <auvsurvey/core/error.hpp>
#include <auvsurvey/io/csv.hpp>
#include <auvsurvey/io/file.hpp>
#include <auvsurvey/io/raster.hpp>
#include <auvsurvey/metrics/rugosity.hpp>
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include <unistd.h>

using namespace auvsurvey;

namespace {

// A flat floor 2 x 1 m in UTM zone 58S, far from the octree's origin.
map::OccupancyMap georeferenced_floor() {
  map::MapFrame frame;
  frame.origin = Eigen::Vector3d(500000.0, 8700000.0, -40.0);
  frame.crs = "EPSG:32758";
  map::OccupancyMap m(0.1, frame);
  std::vector<Eigen::Vector3d> points;
  for (int j = 0; j < 10; ++j)
    for (int i = 0; i < 20; ++i) points.emplace_back(500010.05 + 0.1 * i, 8700020.05 + 0.1 * j, -40.0 + 0.03 + 0.2 * (i >= 10));
  m.insert_scan(points, Eigen::Vector3d(500011.0, 8700020.5, -37.0), map::SensorModel::camera());
  return m;
}

struct TempDir {
  std::filesystem::path path = std::filesystem::temp_directory_path() /
                               ("metrics-grid-" + std::to_string(::getpid()));
  TempDir() { std::filesystem::create_directories(path); }
  ~TempDir() { std::filesystem::remove_all(path); }
};

}  // namespace

TEST(GridOutput, GeoTiffCarriesWorldCoordinatesCrsAndBandNames) {
  const auto m = georeferenced_floor();
  metrics::RugosityOptions o;
  o.cell = 0.5;
  o.area = metrics::Area{{500010.0, 8700020.0}, {500012.0, 8700021.0}};
  const metrics::Grid g = metrics::rugosity_grid(m, o);
  TempDir dir;
  const std::string tif = (dir.path / "products.tif").string();
  metrics::write_grid(tif, g);
  const io::Raster r = io::read_raster(tif);
  EXPECT_EQ(r.cols, 4u);
  EXPECT_EQ(r.rows, 2u);
  EXPECT_DOUBLE_EQ(r.x_min, 500010.0);
  EXPECT_DOUBLE_EQ(r.y_max, 8700021.0);
  EXPECT_DOUBLE_EQ(r.dx, 0.5);
  EXPECT_NE(r.crs_wkt.find("32758"), std::string::npos) << r.crs_wkt;
  ASSERT_EQ(r.band_names, (std::vector<std::string>{"occupancy", "state", "top_z_m", "rugosity", "rugosity_n",
                                                    "rugosity_plane", "observed_fraction", "unknown_fraction"}));
  // Row 0 is the north row; the step of 0.2 m lies at x = 500011 (west: 0.05 - 40, east: 0.25 - 40).
  EXPECT_NEAR(r.bands[2][0], -39.95, 1e-4);
  EXPECT_NEAR(r.bands[2][3], -39.75, 1e-4);
  EXPECT_NEAR(r.bands[2][4 + 0], -39.95, 1e-4);
}

TEST(GridOutput, CsvIsLongFormatInWorldCoordinates) {
  const auto m = georeferenced_floor();
  metrics::RugosityOptions o;
  o.cell = 0.5;
  o.area = metrics::Area{{500010.0, 8700020.0}, {500012.0, 8700021.0}};
  const metrics::Grid g = metrics::rugosity_grid(m, o);
  std::ostringstream out;
  metrics::write_grid_csv(out, g);
  const io::CsvTable t = io::CsvTable::parse(out.str(), "grid.csv");
  ASSERT_EQ(t.rows(), 8u);
  EXPECT_EQ(t.header(),
            (std::vector<std::string>{"x_m", "y_m", "occupancy", "state", "top_z_m", "rugosity", "rugosity_n",
                                      "rugosity_plane", "observed_fraction", "unknown_fraction"}));
  EXPECT_DOUBLE_EQ(t.number(0, t.column("x_m")), 500010.25);
  EXPECT_DOUBLE_EQ(t.number(0, t.column("y_m")), 8700020.25);
  EXPECT_DOUBLE_EQ(t.number(7, t.column("x_m")), 500011.75);
  EXPECT_DOUBLE_EQ(t.number(7, t.column("y_m")), 8700020.75);
  EXPECT_EQ(t.field(0, t.column("state")), "observed");
  EXPECT_DOUBLE_EQ(t.number(0, t.column("top_z_m")), -39.95);
}

TEST(GridOutput, PngIsReadableAndFormatsFollowTheName) {
  const auto m = georeferenced_floor();
  const metrics::Grid g = metrics::rugosity_grid(m, {});
  metrics::PngOptions png;
  png.layer = "top_z_m";
  const std::string bytes = metrics::render_png(g, png);
  const cv::Mat image = cv::imdecode(std::vector<unsigned char>(bytes.begin(), bytes.end()), cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  EXPECT_GE(image.cols, 600);
  png.layer = "nope";
  EXPECT_THROW(metrics::render_png(g, png), UsageError);
  EXPECT_EQ(metrics::grid_format_for("-"), metrics::GridFormat::csv);
  EXPECT_EQ(metrics::grid_format_for("a.TIFF"), metrics::GridFormat::geotiff);
  EXPECT_EQ(metrics::grid_format_for("a.png"), metrics::GridFormat::png);
  EXPECT_THROW(metrics::grid_format_for("a.jpg"), UsageError);
  EXPECT_THROW(metrics::lattice_over(metrics::Area{{0, 0}, {1e6, 1e6}}, 0.01), Error);
}
