#include <gtest/gtest.h>

#include <auvsurvey/core/error.hpp>
#include <auvsurvey/io/raster.hpp>
#include <auvsurvey/terrain/mosaic.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "../scratch_dir.hpp"

using namespace auvsurvey;
using namespace auvsurvey::terrain;

namespace {

class MosaicTest : public test_support::ScratchDirTest {
 protected:
  // A tile of cols x rows cells of `cell` m at an arbitrary origin (a tile's
  // own coordinates must not matter), heights from f(u, v) with (u, v) from
  // the tile's centre; NaN from f is no data.
  std::string tile(const std::string& name, std::size_t cols, std::size_t rows, double cell,
                   const std::function<double(double, double)>& f) {
    io::Raster r;
    r.cols = cols;
    r.rows = rows;
    r.dx = r.dy = cell;
    r.x_min = 1000.0;
    r.y_max = 2000.0;
    r.bands.assign(1, std::vector<float>(cols * rows));
    for (std::size_t y = 0; y < rows; ++y)
      for (std::size_t x = 0; x < cols; ++x) {
        const double u = (static_cast<double>(x) + 0.5) * cell - 0.5 * static_cast<double>(cols) * cell;
        const double v = 0.5 * static_cast<double>(rows) * cell - (static_cast<double>(y) + 0.5) * cell;
        r.bands[0][y * cols + x] = static_cast<float>(f(u, v));
      }
    io::write_geotiff(path(name), r);
    return path(name);
  }

  static MosaicOptions site(double width, double length) {
    MosaicOptions o;
    o.site.kind = SeafloorKind::flat;  // z = 0 sand: what is not 0 is the tiles'
    o.site.width_m = width;
    o.site.length_m = length;
    o.site.resolution_m = 0.02;
    o.site.mesh_resolution_m = 0.1;
    o.site.texture_resolution_m = 0.05;
    o.site.seed = 3;
    return o;
  }

  static TilePlacement at(double x, double y, double angle, bool mirror = false) {
    TilePlacement p;
    p.x = x;
    p.y = y;
    p.angle_deg = angle;
    p.mirror = mirror;
    return p;
  }

  // Value of a raster's band 0 at the cell holding (x, y).
  static float value_at(const io::Raster& r, double x, double y) {
    const auto c = static_cast<std::size_t>((x - r.x_min) / r.dx), row = static_cast<std::size_t>((r.y_max - y) / r.dy);
    return r.bands[0][row * r.cols + c];
  }

  // Position of the highest DEM cell.
  static std::pair<double, double> peak(const io::Raster& dem) {
    const auto& h = dem.bands[0];
    const std::size_t i = static_cast<std::size_t>(std::max_element(h.begin(), h.end()) - h.begin());
    return {dem.x_of(i % dem.cols), dem.y_of(i / dem.cols)};
  }
};

double bump(double u, double v, double bu, double bv) {
  const double d2 = (u - bu) * (u - bu) + (v - bv) * (v - bv);
  return 0.2 * std::exp(-d2 / (2 * 0.05 * 0.05));
}

}  // namespace

TEST_F(MosaicTest, LevellingLaysATiltedPlaneFlatOnTheSand) {
  MosaicOptions o = site(6, 6);
  o.tiles = {tile("plane.tif", 100, 60, 0.02, [](double u, double v) { return 7.5 + 0.3 * u - 0.2 * v; })};
  o.places = {at(3, 3, 30)};
  MosaicReport rep;
  const Terrain t = make_mosaic_terrain(o, &rep);
  ASSERT_EQ(rep.placed.size(), 1u);
  EXPECT_NEAR(rep.placed[0].tilt_deg, std::atan(std::hypot(0.3, 0.2)) * 180 / M_PI, 1e-3);
  EXPECT_LT(rep.placed[0].relief_m, 1e-4);
  EXPECT_EQ(rep.placed[0].valid_cells, 6000u);
  for (float z : t.dem.bands[0]) ASSERT_NEAR(z, 0.0, 1e-4);
  for (const auto& v : t.mesh.vertices) ASSERT_NEAR(v.z(), 0.0, 1e-4);
  // Weight 1 in the middle of the data, none far from it.
  EXPECT_FLOAT_EQ(value_at(t.reef, 3.0, 3.0), 1.0f);
  EXPECT_FLOAT_EQ(value_at(t.reef, 0.5, 0.5), 0.0f);
  EXPECT_GT(rep.core_fraction, 0.0);
  EXPECT_GT(rep.reef_fraction, rep.core_fraction);
}

TEST_F(MosaicTest, FeatherRisesSmoothlyFromTheDataEdge) {
  MosaicOptions o = site(4, 2);
  o.feather_m = 0.3;
  // A ridged tile 2 m long: its relief must fade into the sand, never jump.
  o.tiles = {tile("ridges.tif", 100, 50, 0.02, [](double u, double) { return 0.05 * std::cos(2 * M_PI * u / 0.25); })};
  o.places = {at(2, 1, 0)};
  const Terrain t = make_mosaic_terrain(o);
  // Along the middle row, across the tile's west edge at x = 1.
  const io::Raster& w = t.reef;
  const std::size_t row = t.dem.rows / 2;
  double worst_step = 0, previous_w = 0;
  for (std::size_t c = 0; c < w.cols; ++c) {
    const double x = w.x_of(c), wc = w.bands[0][row * w.cols + c];
    if (x < 2.0) {
      EXPECT_GE(wc, previous_w - 1e-6) << "weight falls inward at x = " << x;
      previous_w = wc;
    }
    // Beyond the data none, from the feather's width inside full weight, smoothstep between.
    const double inside = x - 1.0;
    if (inside < -0.03) EXPECT_EQ(wc, 0.0) << x;
    if (inside > 0.31 && x < 3.0 - 0.31) EXPECT_NEAR(wc, 1.0, 1e-6) << x;
    if (inside > 0.05 && inside < 0.25) {
      const double s = std::clamp(inside / 0.3, 0.0, 1.0);
      EXPECT_NEAR(wc, s * s * (3 - 2 * s), 0.06) << x;
    }
    if (c > 0) {
      const double step = std::abs(t.dem.bands[0][row * w.cols + c] - t.dem.bands[0][row * w.cols + c - 1]);
      if (x < 1.0 + 0.3) worst_step = std::max(worst_step, step);
    }
  }
  // The ridges' own steepest step is 0.05 * 2 pi / 0.25 * 0.02 = 0.025 m a
  // cell, and the feather adds at most 0.05 * 1.5 / 0.3 * 0.02 = 0.005: no
  // jump of the ridges' 0.05 m at the edge.
  EXPECT_LT(worst_step, 0.031);
  EXPECT_GT(worst_step, 0.001);
}

TEST_F(MosaicTest, TurnAndMirrorMoveAFeatureWhereTheyShould) {
  // A bump 0.5 m east and 0.2 m north of the data's centre.
  const std::string path = tile("bump.tif", 75, 50, 0.02, [](double u, double v) { return bump(u, v, 0.5, 0.2); });
  auto peak_for = [&](double angle, bool mirror) {
    MosaicOptions o = site(4, 4);
    o.tiles = {path};
    o.places = {at(2, 2, angle, mirror)};
    return peak(make_mosaic_terrain(o).dem);
  };
  auto expect_near = [](std::pair<double, double> p, double x, double y) {
    EXPECT_NEAR(p.first, x, 0.03);
    EXPECT_NEAR(p.second, y, 0.03);
  };
  expect_near(peak_for(0, false), 2.5, 2.2);
  expect_near(peak_for(90, false), 1.8, 2.5);   // counter-clockwise: east goes north
  expect_near(peak_for(180, false), 1.5, 1.8);
  expect_near(peak_for(0, true), 1.5, 2.2);     // mirrored east-west
  expect_near(peak_for(90, true), 1.8, 1.5);    // mirrored, then turned
  expect_near(peak_for(-90, false), 2.2, 1.5);  // angles wrap
}

TEST_F(MosaicTest, SeededPlacementsNeverOverlapAndRepeat) {
  MosaicOptions o = site(6, 6);
  o.site.kind = SeafloorKind::uneven;
  o.tiles = {tile("a.tif", 60, 30, 0.02, [](double u, double v) { return 0.03 * std::sin(9 * u) * std::cos(7 * v); }),
             tile("b.tif", 40, 40, 0.02, [](double u, double v) { return u * u + v * v < 0.16 ? 0.05 * u : NAN; })};
  o.count = 9;
  o.feather_m = 0.1;
  MosaicReport rep;
  const Terrain t = make_mosaic_terrain(o, &rep);
  ASSERT_EQ(rep.placed.size(), 9u);
  EXPECT_EQ(rep.placed[4].tile, 0u);
  EXPECT_EQ(rep.placed[5].tile, 1u);
  // Each placement alone, at the place and turn the mosaic drew: their
  // weights add up to the mosaic's, and never above 1.
  std::vector<double> sum(t.reef.bands[0].size(), 0.0);
  for (const auto& p : rep.placed) {
    MosaicOptions one = o;
    one.tiles = {o.tiles[p.tile]};
    one.count = 1;
    one.places = {at(p.x, p.y, p.angle_deg, p.mirror)};
    const Terrain s = make_mosaic_terrain(one);
    for (std::size_t i = 0; i < sum.size(); ++i) sum[i] += s.reef.bands[0][i];
  }
  for (std::size_t i = 0; i < sum.size(); ++i) {
    ASSERT_LE(sum[i], 1.0 + 1e-6);
    ASSERT_NEAR(sum[i], t.reef.bands[0][i], 1e-5);
  }
  // Same options, same surface; another seed, other places.
  const Terrain again = make_mosaic_terrain(o);
  EXPECT_EQ(again.dem.bands[0], t.dem.bands[0]);
  EXPECT_EQ(again.texture.rgb, t.texture.rgb);
  o.site.seed = 4;
  MosaicReport other;
  make_mosaic_terrain(o, &other);
  EXPECT_NE(other.placed[0].x, rep.placed[0].x);
}

TEST_F(MosaicTest, SmallEnclosedHolesAreFilledAndLargeOnesAreSand) {
  MosaicOptions o = site(3, 3);
  o.fill_holes_m2 = 0.01;
  // A 3 x 3 cell hole (0.0036 m2) and a 10 x 10 one (0.04 m2) inside a 1.2 x 1.2 m tile.
  o.tiles = {tile("holes.tif", 60, 60, 0.02, [](double u, double v) {
    if (std::abs(u + 0.29) < 0.03 && std::abs(v - 0.01) < 0.03) return NAN * 1.0;  // on cell centres
    if (std::abs(u - 0.3) < 0.1 && std::abs(v) < 0.1) return NAN * 1.0;            // between them
    return 0.02 * std::sin(20 * u);
  })};
  o.places = {at(1.5, 1.5, 0)};
  MosaicReport rep;
  const Terrain t = make_mosaic_terrain(o, &rep);
  EXPECT_EQ(rep.placed[0].filled_cells, 9u);
  EXPECT_EQ(rep.placed[0].valid_cells, 3600u - 9u - 100u);
  EXPECT_GT(value_at(t.reef, 1.21, 1.51), 0.5f);  // the small hole is reef
  EXPECT_FLOAT_EQ(value_at(t.reef, 1.8, 1.5), 0.0f);  // the large one sand
}

TEST_F(MosaicTest, RefusesWhatCannotFitAndBadOptions) {
  MosaicOptions o = site(3, 3);
  o.tiles = {tile("t.tif", 50, 50, 0.02, [](double u, double) { return u; })};
  o.count = 20;  // 1 m2 each on 9 m2
  EXPECT_THROW(make_mosaic_terrain(o), Error);
  o.count = 0;
  o.places = {at(1, 1, 0), at(1.5, 1.5, 0)};
  EXPECT_THROW(make_mosaic_terrain(o), Error);  // overlap
  o.places = {at(0.2, 1.5, 0)};
  EXPECT_THROW(make_mosaic_terrain(o), Error);  // beyond the edge
  o.places = {at(4, 1.5, 0)};
  EXPECT_THROW(make_mosaic_terrain(o), UsageError);  // outside the site
  o.places.clear();
  o.feather_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(make_mosaic_terrain(o), UsageError);
  o.feather_m = 0.2;
  o.tiles = {path("missing.tif")};
  EXPECT_THROW(make_mosaic_terrain(o), Error);
  o.tiles = {tile("line.tif", 50, 1, 0.02, [](double u, double) { return u; })};
  EXPECT_THROW(make_mosaic_terrain(o), Error);  // one row: no plane to level by
  EXPECT_THROW(parse_placement("1"), UsageError);
  EXPECT_THROW(parse_placement("1,2,3,0.5"), UsageError);
  EXPECT_THROW(parse_placement("1,nan"), UsageError);
  const TilePlacement p = parse_placement("1.5,2,-45,1");
  EXPECT_EQ(p.x, 1.5);
  EXPECT_EQ(*p.angle_deg, -45);
  EXPECT_TRUE(*p.mirror);
  EXPECT_FALSE(parse_placement("1,2").angle_deg.has_value());
  EXPECT_FALSE(*parse_placement("1,2,10").mirror);
}
