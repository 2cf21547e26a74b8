// Issue 28: rugosity of a map set, tile by tile with a margin of the
// neighbours, equals the one map's, cell for cell and bit for bit, on both
// top surfaces and several windows; without the margin the seams show.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

#include "../map/scans.hpp"
#include "../scratch_dir.hpp"
#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/io/raster.hpp"
#include "auvsurvey/map/insert.hpp"
#include "auvsurvey/map/map_set.hpp"
#include "auvsurvey/metrics/rugosity.hpp"
#include "auvsurvey/metrics/tiled.hpp"

using namespace auvsurvey;
using auvsurvey::test_support::ScratchDirTest;

namespace {

// Sonar lines both ways, then camera views (coverage, sub-voxel heights),
// over a 6 x 5 m site.
std::vector<map::Scan> site_scans() {
  std::vector<map::Scan> scans;
  for (double x = 0.3; x < 6.0; x += 0.2) {
    const auto ping = synthetic::multibeam_ping(x, 2.5, 4.0, 160);
    scans.push_back({ping.origin, ping.points, {}, map::SensorModel::sonar(), 0.0});
  }
  unsigned seed = 1;
  for (double x = 0.8; x < 5.8; x += 0.9)
    for (double y = 0.8; y < 4.6; y += 0.9) {
      const auto view = synthetic::stereo_view(x, y, 2.0, 64, 48, seed++);
      scans.push_back({view.origin, view.points, {}, map::SensorModel::camera(), 0.0});
    }
  return scans;
}

// A tile runner's row callback that puts each row's parts back into `whole`
// (its lattice and layers taken from the first row).
auto put_back(metrics::Grid& whole) {
  return [&whole](const metrics::Lattice& g, const std::vector<metrics::GridPart>& row) {
    if (whole.layers.empty()) {
      whole.lattice = g;
      for (const auto& l : row.front().grid.layers) whole.add_layer(l.name, l.categories);
    }
    for (const auto& part : row)
      for (std::size_t L = 0; L < whole.layers.size(); ++L)
        for (std::size_t jj = 0; jj < part.grid.lattice.ny; ++jj)
          for (std::size_t ii = 0; ii < part.grid.lattice.nx; ++ii)
            whole.layers[L].values[(part.j0 + jj) * g.nx + part.i0 + ii] =
                part.grid.layers[L].values[jj * part.grid.lattice.nx + ii];
  };
}

// The parts put back on the whole lattice.
metrics::Grid whole_of(const map::MapSet& set, const metrics::RugosityOptions& o, std::optional<double> margin,
                       std::size_t* tiles = nullptr) {
  metrics::Grid whole;
  const auto report = metrics::rugosity_tiles(
      set, o,
      put_back(whole),
      margin);
  if (tiles) *tiles = report.tiles;
  return whole;
}

// Cells where any layer differs (NaN equals NaN).
std::size_t cells_differing(const metrics::Grid& a, const metrics::Grid& b) {
  EXPECT_EQ(a.lattice.nx, b.lattice.nx);
  EXPECT_EQ(a.lattice.ny, b.lattice.ny);
  EXPECT_EQ(a.lattice.x_min, b.lattice.x_min);
  EXPECT_EQ(a.lattice.y_min, b.lattice.y_min);
  EXPECT_EQ(a.layers.size(), b.layers.size());
  if (a.lattice.size() != b.lattice.size() || a.layers.size() != b.layers.size()) return a.lattice.size() + 1;
  std::size_t n = 0;
  for (std::size_t k = 0; k < a.lattice.size(); ++k) {
    bool differs = false;
    for (std::size_t L = 0; L < a.layers.size(); ++L) {
      const double x = a.layers[L].values[k], y = b.layers[L].values[k];
      differs |= !((std::isnan(x) && std::isnan(y)) || x == y);
    }
    n += differs;
  }
  return n;
}

class TiledRugosity : public ScratchDirTest {
 protected:
  void SetUp() override {
    ScratchDirTest::SetUp();
    const auto scans = site_scans();
    one_.emplace(0.1);
    for (const auto& s : scans) map::apply_scan(*one_, s);
    map::MapSetIndex index;
    index.resolution = 0.1;
    index.tile_edge = 1.6;  // 16 columns: the site in 4 x 4 tiles, windows up to 1.5 m cross them
    index.margin = 1.6;
    set_.emplace(map::MapSet::create(path("set"), index));
    map::TiledInserter inserter(*set_, false);
    for (const auto& s : scans) inserter.add(s, "scan");
    inserter.finish();
  }
  std::optional<map::OccupancyMap> one_;
  std::optional<map::MapSet> set_;
};

}  // namespace

TEST_F(TiledRugosity, EqualsTheOneMapOnBothTopsAndSeveralWindows) {
  for (const auto top : {metrics::TopSurface::voxel, metrics::TopSurface::subvoxel})
    for (const double window : {0.3, 0.5, 1.0, 1.5})
      for (const double cell : {0.1, 0.3}) {
        metrics::RugosityOptions o;
        o.top = top;
        o.window_m = window;
        o.cell = cell;
        const metrics::Grid single = metrics::rugosity_grid(*one_, o);
        std::size_t tiles = 0;
        const metrics::Grid tiled = whole_of(*set_, o, std::nullopt, &tiles);
        EXPECT_GT(tiles, 9u);
        EXPECT_EQ(cells_differing(single, tiled), 0u)
            << "top " << (top == metrics::TopSurface::voxel ? "voxel" : "subvoxel") << ", window " << window << ", cell "
            << cell;
        // Something to compare: most cells hold a rugosity.
        std::size_t with_value = 0;
        for (double v : single.layer("rugosity").values) with_value += std::isfinite(v);
        EXPECT_GT(with_value, single.lattice.size() / 2);
      }
}

TEST_F(TiledRugosity, WithoutTheMarginTheSeamsDiffer) {
  for (const auto top : {metrics::TopSurface::voxel, metrics::TopSurface::subvoxel}) {
    metrics::RugosityOptions o;
    o.top = top;
    o.window_m = 1.0;
    const metrics::Grid single = metrics::rugosity_grid(*one_, o);
    // No margin: each tile alone. Half a window short: windows near the seams lose columns.
    EXPECT_GT(cells_differing(single, whole_of(*set_, o, 0.0)), single.lattice.size() / 10);
    EXPECT_GT(cells_differing(single, whole_of(*set_, o, 0.3)), 0u);
  }
}

TEST_F(TiledRugosity, CsvIsTheOneMapsAndTilesMakeAMosaic) {
  metrics::RugosityOptions o;
  o.window_m = 0.5;
  o.top = metrics::TopSurface::subvoxel;
  std::ostringstream single;
  metrics::write_grid_csv(single, metrics::rugosity_grid(*one_, o));
  {
    io::CommitGroup group;
    metrics::TiledGridWriter writer(path("tiled.csv"), path("out"));
    metrics::rugosity_tiles(set_.value(), o,
                            [&](const metrics::Lattice& g, const std::vector<metrics::GridPart>& row) { writer.row(g, row); });
    writer.finish();
    EXPECT_GT(writer.tiles_written(), 9u);
    group.commit();
  }
  EXPECT_EQ(io::read_file(path("tiled.csv")), single.str());
  const io::Raster mosaic = io::read_raster(path("out/mosaic.vrt"));
  const io::Raster tile = io::read_raster(path("out/tile_1_1.tif"));
  EXPECT_EQ(mosaic.bands.size(), tile.bands.size());
  EXPECT_NEAR(mosaic.dx, 0.1, 1e-12);
  EXPECT_GT(mosaic.cols, 50u);
}

TEST_F(TiledRugosity, AWindowPastTheSetsMarginIsAUsageError) {
  metrics::RugosityOptions o;
  o.window_m = 4.0;
  EXPECT_THROW(whole_of(*set_, o, std::nullopt), UsageError);
}

namespace {

// The gain map's parts put back on the whole lattice.
metrics::Grid whole_gain(const map::MapSet& set, const metrics::InfoGainOptions& o, double step,
                         std::optional<double> margin, std::size_t* tiles = nullptr) {
  metrics::Grid whole;
  const auto report = metrics::infogain_tiles(
      set, std::nullopt, step, o,
      put_back(whole),
      margin);
  if (tiles) *tiles = report.tiles;
  return whole;
}

metrics::InfoGainOptions small_views(double altitude, double max_range) {
  metrics::InfoGainOptions o;
  o.camera = sensors::CameraModel::from_fov(32, 24, 60.0 * M_PI / 180.0);
  o.stride = 2;
  o.altitude = altitude;
  o.max_range = max_range;
  o.threads = 2;
  return o;
}

}  // namespace

// Issue 28 item 3: the gain map of the set equals the one map's (both passes:
// the local surfaces, the highest of them for cells with none, and the views'
// rays), and less margin than the rays reach shows at the seams.
TEST_F(TiledRugosity, GainMapEqualsTheOneMapsAndNeedsItsMargin) {
  for (const double altitude : {1.0, 1.8})
    for (const double step : {0.3, 0.5}) {
      const metrics::InfoGainOptions o = small_views(altitude, 2.4);  // rays reach 1.55 m of the 1.6 m margin
      ASSERT_LE(metrics::gain_margin_m(o, 0.1), 1.6);
      const metrics::Grid single =
          metrics::infogain_grid(*one_, metrics::grid_area(*one_, std::nullopt), step, o);
      std::size_t tiles = 0;
      const metrics::Grid tiled = whole_gain(*set_, o, step, std::nullopt, &tiles);
      EXPECT_GT(tiles, 9u);
      EXPECT_EQ(cells_differing(single, tiled), 0u) << "altitude " << altitude << ", step " << step;
      // Something to compare: the views see mapped ground, not only unexplored.
      std::size_t seeing = 0;
      for (double f : single.layer("gain_fraction").values) seeing += f < 0.99;
      EXPECT_GT(seeing, single.lattice.size() / 4);
      EXPECT_GT(cells_differing(single, whole_gain(*set_, o, step, 0.0)), single.lattice.size() / 20);
      EXPECT_GT(cells_differing(single, whole_gain(*set_, o, step, 0.3)), 0u);  // the surface window, not the rays
    }
  // The footprint's sums are the one map's only: refused.
  metrics::InfoGainOptions footprint = small_views(1.0, 2.4);
  footprint.method = metrics::GainMethod::footprint;
  EXPECT_THROW(whole_gain(*set_, footprint, 0.5, std::nullopt), UsageError);
  // Rays that reach past the set's 1.6 m margin.
  EXPECT_THROW(whole_gain(*set_, small_views(2.0, 10.0), 0.5, std::nullopt), UsageError);
}

// Issue 28 item 5: the gain map as one job a row of tiles. Over an area past
// the site, where cells have no surface and their cameras hang from the
// highest surface of the whole grid, each row's job gives the sequential
// run's cells, and highest_surface_z (the tiles' column tops, each tile
// alone) is the one map's highest local surface, also where the surface
// windows leave columns between them (a step wider than the window).
TEST_F(TiledRugosity, GainMapRowsAreTheWholeGridsAndHoldTheWholeGridsHighest) {
  const Area area{{-1.3, -1.1}, {7.1, 6.2}};
  for (const double radius : {0.5, 0.2})
    for (const double step : {0.3, 0.7}) {
      metrics::InfoGainOptions o = small_views(1.2, 2.4);
      o.surface_radius = radius;
      metrics::Grid whole;
      metrics::infogain_tiles(*set_, area, step, o, put_back(whole));
      EXPECT_EQ(cells_differing(metrics::infogain_grid(*one_, area, step, o), whole), 0u)
          << "radius " << radius << ", step " << step;
      metrics::Grid rows;
      std::size_t jobs_with_cells = 0;
      for (int row = -3; row <= 6; ++row) {
        bool any = false;
        auto put = put_back(rows);
        metrics::infogain_tiles(*set_, area, step, o,
                                [&](const metrics::Lattice& g, const std::vector<metrics::GridPart>& parts) {
                                  any = true;
                                  for (const auto& part : parts) EXPECT_EQ(part.key.y, row);
                                  put(g, parts);
                                },
                                std::nullopt, {}, row);
        jobs_with_cells += any;
      }
      EXPECT_EQ(jobs_with_cells, 5u);  // rows -1 to 3 of 1.6 m tiles hold y -1.1 to 6.2
      EXPECT_EQ(cells_differing(whole, rows), 0u) << "radius " << radius << ", step " << step;
      // The highest local surface of the one map's cells, and cells without one.
      const metrics::Lattice& g = whole.lattice;
      std::optional<double> highest;
      std::size_t without = 0;
      for (std::size_t j = 0; j < g.ny; ++j)
        for (std::size_t i = 0; i < g.nx; ++i) {
          const auto z = metrics::local_surface_z(*one_, g.x_of(i), g.y_of(j), radius);
          without += !z;
          if (z && (!highest || *z > *highest)) highest = z;
        }
      ASSERT_TRUE(highest);
      EXPECT_GT(without, g.size() / 10);
      const std::optional<double> tiled = metrics::highest_surface_z(*set_, g, radius);
      ASSERT_TRUE(tiled);
      EXPECT_EQ(*tiled, *highest) << "radius " << radius << ", step " << step;
      // Read in bands of one row, and of a few, as a tile too wide for one grid is.
      for (const std::size_t band : {std::size_t{1}, std::size_t{40}}) {
        const std::optional<double> banded = metrics::highest_surface_z(*set_, g, radius, band);
        ASSERT_TRUE(banded);
        EXPECT_EQ(*banded, *highest) << "radius " << radius << ", step " << step << ", band " << band;
      }
    }
}

// The hold height computed once (hold_surface_z, what --print-hold-z prints)
// is the one map's and the set's, bit for bit; given to every row's job
// (options.hold_z, --hold-z) the rows are the sequential run's cells. Another
// height given holds the cells without a surface there (plus the altitude),
// the same over one map and over the set, and moves no other cell.
TEST_F(TiledRugosity, GainMapRowsGivenTheHoldHeightAreTheWholeGrids) {
  const Area area{{-1.3, -1.1}, {7.1, 6.2}};
  const double step = 0.3;
  metrics::InfoGainOptions o = small_views(1.2, 2.4);
  const double held = metrics::hold_surface_z(*one_, area, step, o);
  EXPECT_EQ(metrics::hold_surface_z(*set_, area, step, o), held);
  metrics::Grid whole;
  metrics::infogain_tiles(*set_, area, step, o, put_back(whole));
  const metrics::Lattice& g = whole.lattice;
  std::size_t without = 0;
  for (std::size_t k = 0; k < g.size(); ++k)
    if (!metrics::local_surface_z(*one_, g.x_of(k % g.nx), g.y_of(k / g.nx), o.surface_radius)) {
      ++without;
      EXPECT_EQ(whole.layer("camera_z_m").values[k], held + o.altitude);
    }
  EXPECT_GT(without, g.size() / 10);
  metrics::InfoGainOptions given = o;
  given.hold_z = held;
  EXPECT_EQ(metrics::hold_surface_z(*set_, area, step, given), held);
  metrics::Grid rows;
  for (int row = -1; row <= 3; ++row)
    metrics::infogain_tiles(*set_, area, step, given, put_back(rows), std::nullopt, {}, row);
  EXPECT_EQ(cells_differing(whole, rows), 0u);
  EXPECT_EQ(cells_differing(metrics::infogain_grid(*one_, area, step, given), whole), 0u);
  // Half a metre higher: only the cells without a surface move, to it.
  given.hold_z = held + 0.5;
  metrics::Grid higher;
  metrics::infogain_tiles(*set_, area, step, given, put_back(higher));
  const metrics::Grid higher_one = metrics::infogain_grid(*one_, area, step, given);
  EXPECT_EQ(cells_differing(higher_one, higher), 0u);
  EXPECT_EQ(cells_differing(whole, higher), without);
  for (std::size_t k = 0; k < g.size(); ++k) {
    const double z = higher.layer("camera_z_m").values[k];
    if (z != whole.layer("camera_z_m").values[k]) EXPECT_EQ(z, held + 0.5 + o.altitude);
  }
  // A height that is not a finite number is refused.
  for (const double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    given.hold_z = bad;
    EXPECT_THROW(metrics::infogain_grid(*one_, area, step, given), UsageError);
    EXPECT_THROW(metrics::hold_surface_z(*set_, area, step, given), UsageError);
  }
}
