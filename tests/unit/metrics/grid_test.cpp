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
  o.area = Area{{500010.0, 8700020.0}, {500012.0, 8700021.0}};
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
  o.area = Area{{500010.0, 8700020.0}, {500012.0, 8700021.0}};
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
  EXPECT_THROW(metrics::lattice_over(Area{{0, 0}, {1e6, 1e6}}, 0.01), Error);
}

namespace {

cv::Mat decode(const std::string& bytes) {
  return cv::imdecode(std::vector<unsigned char>(bytes.begin(), bytes.end()), cv::IMREAD_COLOR);
}

std::size_t pixels_of(const cv::Mat& image, const cv::Vec3b& bgr) {
  std::size_t n = 0;
  for (int r = 0; r < image.rows; ++r)
    for (int c = 0; c < image.cols; ++c) n += image.at<cv::Vec3b>(r, c) == bgr;
  return n;
}

}  // namespace

TEST(GridPng, EachKindOfMarkGetsItsOwnColourInMapAndLegend) {
  const auto m = georeferenced_floor();
  const metrics::Grid g = metrics::rugosity_grid(m, {});
  metrics::PngOptions png;
  png.layer = "top_z_m";
  const cv::Vec3b first(0, 140, 255), second(255, 0, 255);
  const cv::Mat plain = decode(metrics::render_png(g, png));
  EXPECT_EQ(pixels_of(plain, first), 0u);
  png.marks = {{{500010.5, 8700020.5}, "frontier"}, {{500011.0, 8700020.5}, "frontier"}};
  const cv::Mat one = decode(metrics::render_png(g, png));
  const std::size_t one_kind = pixels_of(one, first);
  EXPECT_GT(one_kind, 0u);
  EXPECT_EQ(pixels_of(one, second), 0u);
  png.marks.push_back({{500011.5, 8700020.7}, "goal"});
  const cv::Mat two = decode(metrics::render_png(g, png));
  EXPECT_EQ(pixels_of(two, first), one_kind);  // the frontier marks are unchanged
  EXPECT_GT(pixels_of(two, second), 0u);
}

TEST(GridPng, FrameWidensForPathsOutsideTheGridAndRangeFixesTheScale) {
  const auto m = georeferenced_floor();
  const metrics::Grid g = metrics::rugosity_grid(m, {});
  metrics::PngOptions png;
  png.layer = "top_z_m";
  const cv::Mat plain = decode(metrics::render_png(g, png));
  // A turn 0.5 m east of the 2 m wide grid: the picture grows to hold it.
  png.paths = {{{500010.2, 8700020.2}, {500012.5, 8700020.2}, {500012.5, 8700020.8}, {500010.2, 8700020.8}}};
  png.path_names = {"zamboni.csv"};
  const cv::Mat widened = decode(metrics::render_png(g, png));
  // 2 m of grid drawn 600 px wide (0.1 m cells of 30 px): the 0.5 m turn
  // adds 150 px and a little padding (and the legend may widen by its name).
  EXPECT_GE(widened.cols - plain.cols, 150);
  EXPECT_LE(widened.cols - plain.cols, 250);
  const cv::Vec3b path_colour(40, 40, 230);
  EXPECT_GT(pixels_of(widened, path_colour), 0u);
  // A path far away is clipped, not drawn over a kilometre-wide picture.
  png.paths = {{{500010.2, 8700020.2}, {510000.0, 8700020.2}}};
  const cv::Mat clipped = decode(metrics::render_png(g, png));
  EXPECT_LE(clipped.cols, 3 * plain.cols);

  metrics::PngOptions fixed;
  fixed.layer = "top_z_m";
  const std::string auto_scale = metrics::render_png(g, fixed);
  fixed.min = -45.0;
  fixed.max = -35.0;
  EXPECT_NE(metrics::render_png(g, fixed), auto_scale);
  fixed.min = -39.97;  // the layer's own range (-39.95 .. -39.75) with a margin: still a different picture
  EXPECT_NE(metrics::render_png(g, fixed), auto_scale);
}

TEST(GridPng, MarksTableNeedsXYAndKind) {
  const auto t = io::CsvTable::parse("x_m,y_m,kind,score\n1,2,frontier,0.5\n3,4,chosen_goal,\n", "m.csv");
  const auto marks = metrics::read_marks(t);
  ASSERT_EQ(marks.size(), 2u);
  EXPECT_EQ(marks[1].kind, "chosen_goal");
  EXPECT_DOUBLE_EQ(marks[1].position.y(), 4.0);
  EXPECT_THROW(metrics::read_marks(io::CsvTable::parse("x_m,y_m\n1,2\n", "m.csv")), Error);
  EXPECT_THROW(metrics::read_marks(io::CsvTable::parse("x_m,y_m,kind\n1,2,\n", "m.csv")), Error);
  EXPECT_THROW(metrics::read_marks(io::CsvTable::parse("x_m,y_m,kind\n1,nan,goal\n", "m.csv")), Error);
}
