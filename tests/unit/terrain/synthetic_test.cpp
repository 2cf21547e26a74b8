#include <gtest/gtest.h>
#include <unistd.h>

#include <auvsurvey/core/error.hpp>
#include <auvsurvey/core/parallel.hpp>
#include <auvsurvey/io/file.hpp>
#include <auvsurvey/terrain/grid.hpp>
#include <auvsurvey/terrain/realism.hpp>
#include <auvsurvey/terrain/synthetic.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>

using namespace auvsurvey;
using namespace auvsurvey::terrain;

namespace {

SyntheticOptions small(SeafloorKind kind, double side = 6.0) {
  SyntheticOptions o;
  o.kind = kind;
  o.width_m = side;
  o.length_m = side;
  o.resolution_m = 0.04;
  o.mesh_resolution_m = 0.1;
  o.texture_resolution_m = 0.05;
  o.seed = 7;
  return o;
}

}  // namespace

TEST(Synthetic, SameSeedSameBytesOtherSeedOtherSurface) {
  const auto dir = std::filesystem::temp_directory_path() / ("auvsurvey-synth-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const SyntheticOptions o = small(SeafloorKind::uneven);
  save_terrain((dir / "a").string(), make_synthetic_terrain(o));
  save_terrain((dir / "b").string(), make_synthetic_terrain(o));
  for (const char* ext : {".ply", ".tif", ".png"})
    EXPECT_EQ(io::read_file((dir / "a").string() + ext), io::read_file((dir / "b").string() + ext)) << ext;
  SyntheticOptions other = o;
  other.seed = 8;
  save_terrain((dir / "c").string(), make_synthetic_terrain(other));
  for (const char* ext : {".tif", ".png"})
    EXPECT_NE(io::read_file((dir / "a").string() + ext), io::read_file((dir / "c").string() + ext)) << ext;
  std::filesystem::remove_all(dir);
}

TEST(Synthetic, DemMeshAndTextureSampleOneSurface) {
  // Checked against each other and against closed-form placements, never
  // against SyntheticSurface itself, which generates all three.
  SyntheticOptions o = small(SeafloorKind::even, 4.0);
  o.x_min = 100.0;
  o.y_min = -50.0;
  const Terrain t = make_synthetic_terrain(o);
  EXPECT_EQ(t.dem.cols, 100u);
  EXPECT_EQ(t.dem.rows, 100u);
  EXPECT_DOUBLE_EQ(t.x_min(), 100.0);
  EXPECT_DOUBLE_EQ(t.y_min(), -50.0);
  EXPECT_DOUBLE_EQ(t.x_max(), 104.0);
  // DEM cells are sampled at their centres, row 0 at the north edge.
  EXPECT_NEAR(t.dem.x_of(0), 100.02, 1e-12);
  EXPECT_NEAR(t.dem.y_of(0), -46.02, 1e-12);
  ASSERT_EQ(t.mesh.vertices.size(), 40u * 40u);
  EXPECT_EQ(t.mesh.faces.size(), 2u * 39u * 39u);
  // Mesh vertices lie on a regular lattice of the mesh resolution, inside the extent.
  const Eigen::Vector3d& first = t.mesh.vertices.front();
  for (const auto& v : t.mesh.vertices) {
    ASSERT_NEAR(std::remainder(v.x() - first.x(), 0.1), 0.0, 1e-9);
    ASSERT_NEAR(std::remainder(v.y() - first.y(), 0.1), 0.0, 1e-9);
    ASSERT_TRUE(v.x() >= 100.0 && v.x() <= 104.0 && v.y() >= -50.0 && v.y() <= -46.0);
  }
  // The mesh lies on the DEM's surface: the DEM interpolated at each vertex
  // agrees to what 4 cm cells resolve (worst) and to millimetres (typical).
  std::vector<double> gaps;
  for (const auto& v : t.mesh.vertices) {
    const double z = t.height_at(v.x(), v.y());
    if (std::isfinite(z)) gaps.push_back(std::abs(z - v.z()));
  }
  ASSERT_GT(gaps.size(), 1400u);
  std::sort(gaps.begin(), gaps.end());
  EXPECT_LT(gaps.back(), 0.1);
  EXPECT_LT(gaps[gaps.size() / 2], 0.01);
  // Relief there is: a flat DEM would pass the agreement trivially.
  const auto [lo_z, hi_z] = std::minmax_element(t.dem.bands[0].begin(), t.dem.bands[0].end());
  EXPECT_GT(*hi_z - *lo_z, 0.1);
  EXPECT_EQ(t.texture.width, 80u);
  // Not a flat colour: the texture has contrast at every scale.
  double lo = 1, hi = 0;
  for (std::uint8_t v : t.texture.rgb) lo = std::min(lo, v / 255.0), hi = std::max(hi, v / 255.0);
  EXPECT_GT(hi - lo, 0.3);
}

TEST(Synthetic, FlatKindAndZeroRoughness) {
  const Terrain flat = make_synthetic_terrain(small(SeafloorKind::flat));
  for (float z : flat.dem.bands[0]) ASSERT_EQ(z, 0.0f);
  const Summary s = summarise(dem_rugosity(flat.dem, 1.0).bands[0]);
  EXPECT_EQ(s.count, 36u);
  EXPECT_NEAR(s.min, 1.0, 1e-9);
  EXPECT_NEAR(s.max, 1.0, 1e-9);
  SyntheticOptions sand = small(SeafloorKind::even);
  sand.roughness = 0.0;
  const Summary r = summarise(dem_rugosity(make_synthetic_terrain(sand).dem, 1.0).bands[0]);
  EXPECT_GT(r.min, 1.0);
  EXPECT_LT(r.max, 1.03);  // ripples only
}

namespace {

// The model's mean reef weight over a window centred on (x, y), 5 x 5 samples.
double window_weight(const SyntheticSurface& s, double x, double y, double w) {
  double sum = 0.0;
  for (int j = 0; j < 5; ++j)
    for (int i = 0; i < 5; ++i) sum += s.reef_weight(x + (i - 2) * w / 5.0, y + (j - 2) * w / 5.0);
  return sum / 25.0;
}

}  // namespace

TEST(Synthetic, UnevenHasRoughReefAndSmoothSandThatSonarStillRanks) {
  SyntheticOptions o = small(SeafloorKind::uneven, 40.0);
  o.seed = 1;
  const Terrain t = make_synthetic_terrain(o);
  const SyntheticSurface s(o);
  const io::Raster rug = dem_rugosity(t.dem, 1.0);
  // A 0.5 m sonar footprint smooths the coral away, but not the bommies.
  const io::Raster coarse = dem_rugosity(smooth_dem(t.dem, 0.5), 1.0);
  std::vector<float> reef, sand, reef_coarse, sand_coarse;
  for (std::size_t r = 0; r < rug.rows; ++r)
    for (std::size_t c = 0; c < rug.cols; ++c) {
      const double w = window_weight(s, rug.x_of(c), rug.y_of(r), 1.0);
      const std::size_t i = r * rug.cols + c;
      if (w >= 0.7) {
        reef.push_back(rug.bands[0][i]);
        reef_coarse.push_back(coarse.bands[0][i]);
      }
      if (w == 0.0) {
        sand.push_back(rug.bands[0][i]);
        sand_coarse.push_back(coarse.bands[0][i]);
      }
    }
  ASSERT_GT(reef.size(), 100u);
  ASSERT_GT(sand.size(), 400u);
  const Summary rs = summarise(reef), ss = summarise(sand), rc = summarise(reef_coarse), sc = summarise(sand_coarse);
  std::printf("reef %.3f..%.3f median %.3f, sand %.3f..%.3f; smoothed reef %.3f..%.3f median %.3f, sand %.3f..%.3f; "
              "rank correlation of the reef windows, fine against smoothed, %.3f\n",
              rs.p05, rs.p95, rs.median, ss.min, ss.max, rc.p05, rc.p95, rc.median, sc.min, sc.max,
              rank_correlation(reef, reef_coarse));
  // At this 4 cm DEM the reef measured 1.254 (median), the sand at most
  // 1.020; smoothed, 1.027 (median) and 1.001, rank correlation 0.59.
  EXPECT_GT(rs.median, 1.2);
  EXPECT_LT(ss.max, 1.05);
  EXPECT_GT(rs.p05, ss.p95);
  EXPECT_GT(rc.median, 1.015);
  EXPECT_GT(rc.p05, sc.p95);
  EXPECT_GT(rank_correlation(reef, reef_coarse), 0.45);
}

TEST(Synthetic, ReefHasRealisticReliefAtSonarScales) {
  // Bommies 0.3 to 2 m high and 1 to 10 m across on the patch reefs: the
  // reef's height about its local plane spans decimetres where the sand's
  // spans centimetres (the real reef transects: 0.06 to 0.46 m of detrended
  // s.d. in 5 m pieces, tests/tools/terrain_realism.cpp).
  SyntheticOptions o = small(SeafloorKind::uneven, 60.0);
  o.seed = 2;
  const SyntheticSurface s(o);
  std::vector<double> reef_sd, sand_sd;
  for (double y0 = 2.5; y0 + 2.5 <= 60.0; y0 += 5.0)
    for (double x0 = 2.5; x0 + 2.5 <= 60.0; x0 += 5.0) {
      const double w = window_weight(s, x0, y0, 5.0);
      if (w < 0.7 && w > 0.0) continue;
      HeightProfile p;
      for (int i = 0; i < 250; ++i) {
        p.distance_m.push_back(i * 0.02);
        p.height_m.push_back(s.height(x0 - 2.5 + i * 0.02, y0));
      }
      (w >= 0.7 ? reef_sd : sand_sd).push_back(detrended_sd(p, 5.0));
    }
  ASSERT_GT(reef_sd.size(), 5u);
  ASSERT_GT(sand_sd.size(), 20u);
  std::sort(reef_sd.begin(), reef_sd.end());
  std::sort(sand_sd.begin(), sand_sd.end());
  std::printf("detrended s.d. in 5 m: reef median %.3f m (%zu), sand max %.3f m (%zu)\n", reef_sd[reef_sd.size() / 2],
              reef_sd.size(), sand_sd.back(), sand_sd.size());
  EXPECT_GT(reef_sd[reef_sd.size() / 2], 0.05);
  EXPECT_LT(sand_sd.back(), 0.02);
  // No feature is taller than the model allows (2 m bommies with 0.6 m colonies and the framework on top).
  for (double y = 0.0; y < 60.0; y += 0.1)
    for (double x = 0.0; x < 60.0; x += 0.1) ASSERT_LT(std::abs(s.height(x, y)), 3.5);
}

TEST(Synthetic, FeaturesDoNotDependOnTheExtentAskedFor) {
  // Features are drawn per lattice cell: a terrain of another extent holds
  // the same reef where the two overlap.
  SyntheticOptions a = small(SeafloorKind::uneven, 40.0);
  SyntheticOptions b = a;
  b.x_min = 20.0;
  b.y_min = -10.0;
  b.width_m = 30.0;
  const SyntheticSurface sa(a), sb(b);
  for (double y = 0.0; y < 20.0; y += 0.37)
    for (double x = 20.0; x < 40.0; x += 0.41) ASSERT_NEAR(sa.height(x, y), sb.height(x, y), 0.01) << x << "," << y;
}

TEST(Synthetic, EvenIsRoughEverywhere) {
  const SyntheticOptions o = small(SeafloorKind::even, 12.0);
  const Terrain t = make_synthetic_terrain(o);
  const SyntheticSurface s(o);
  const io::Raster rug = dem_rugosity(t.dem, 1.0);
  const Summary r = summarise(rug.bands[0]);
  std::printf("even: 1 m windows %.3f (5%%), %.3f (median), %.3f (95%%)\n", r.p05, r.median, r.p95);
  // Measured at this 4 cm DEM: 1.124, 1.255, 1.534.
  EXPECT_GT(r.p05, 1.08);
  EXPECT_GT(r.median, 1.2);
  for (std::size_t i = 0; i < rug.bands[0].size(); ++i)
    EXPECT_GE(window_weight(s, rug.x_of(i % rug.cols), rug.y_of(i / rug.cols), 1.0), 0.7);
}

TEST(Synthetic, BadOptionsAreUsageErrors) {
  auto bad = [](auto change) {
    SyntheticOptions o;
    change(o);
    return o;
  };
  EXPECT_THROW(bad([](SyntheticOptions& o) { o.width_m = -1; }).validate(), UsageError);
  EXPECT_THROW(bad([](SyntheticOptions& o) { o.length_m = NAN; }).validate(), UsageError);
  EXPECT_THROW(bad([](SyntheticOptions& o) { o.resolution_m = 0; }).validate(), UsageError);
  EXPECT_THROW(bad([](SyntheticOptions& o) { o.resolution_m = 0.001; }).validate(), UsageError);  // 3.75e9 cells
  EXPECT_THROW(bad([](SyntheticOptions& o) { o.mesh_resolution_m = 0.002; }).validate(), UsageError);
  EXPECT_THROW(bad([](SyntheticOptions& o) { o.width_m = 0.01; }).validate(), UsageError);
  EXPECT_THROW(bad([](SyntheticOptions& o) { o.roughness = -1; }).validate(), UsageError);
  EXPECT_THROW(parse_seafloor_kind("bumpy"), UsageError);
  EXPECT_NO_THROW(SyntheticOptions().validate());
}

// The Friedman ratio of a DEM is the surface over its projection onto the
// window's plane: never below 1, whatever the relief (dividing the
// horizontal area by the plane's tilt instead gave 0.97 on the real reef).
TEST(DemRugosity, NeverBelowOneOnRandomDems) {
  std::mt19937 rng(3);
  for (double amplitude : {0.001, 0.05, 1.0}) {
    std::uniform_real_distribution<float> u(0.0f, static_cast<float>(amplitude));
    io::Raster dem;
    dem.cols = dem.rows = 60;
    dem.dx = dem.dy = 0.05;
    dem.y_max = 3.0;
    dem.band_names = {"height_m"};
    dem.bands.assign(1, std::vector<float>(dem.cols * dem.rows));
    for (std::size_t r = 0; r < dem.rows; ++r)
      for (std::size_t c = 0; c < dem.cols; ++c)
        dem.bands[0][r * dem.cols + c] = static_cast<float>(0.4 * dem.x_of(c) - 0.9 * dem.y_of(r)) + u(rng);
    for (double w : {0.25, 0.5, 1.0}) {
      const io::Raster r = dem_rugosity(dem, w);
      for (float v : r.bands[0]) {
        ASSERT_TRUE(std::isfinite(v));
        EXPECT_GE(v, 1.0f - 1e-6f) << "amplitude " << amplitude << " window " << w;
      }
    }
  }
}

// The rows of the DEM, texture and rugosity run on the shared pool: the same
// bytes for any thread count, and a row's exception reaches the caller.
TEST(Synthetic, SameBytesForAnyThreadCount) {
  auto make = [](unsigned threads) {
    set_default_threads(threads);
    Terrain t = make_synthetic_terrain(small(SeafloorKind::uneven, 4.0));
    io::Raster rug = dem_rugosity(t.dem, 0.5);
    set_default_threads(0);
    return std::make_pair(std::move(t), std::move(rug));
  };
  const auto one = make(1);
  for (unsigned threads : {2u, 3u}) {
    const auto many = make(threads);
    ASSERT_EQ(one.first.dem.bands[0].size(), many.first.dem.bands[0].size());
    EXPECT_EQ(0, std::memcmp(one.first.dem.bands[0].data(), many.first.dem.bands[0].data(),
                             one.first.dem.bands[0].size() * sizeof(float)));
    EXPECT_EQ(one.first.texture.rgb, many.first.texture.rgb);
    EXPECT_EQ(one.first.mesh.vertices, many.first.mesh.vertices);
    ASSERT_EQ(one.second.bands[0].size(), many.second.bands[0].size());
    EXPECT_EQ(0, std::memcmp(one.second.bands[0].data(), many.second.bands[0].data(),
                             one.second.bands[0].size() * sizeof(float)));
  }
  set_default_threads(3);
  std::size_t last = 0;
  try {
    for_each_row(
        100, [](std::size_t r) { if (r >= 40) throw Error("row " + std::to_string(r)); },
        [&](const std::string&, std::size_t done, std::size_t) { last = done; }, "rows");
    ADD_FAILURE() << "no exception";
  } catch (const Error& e) {
    EXPECT_STREQ("row 40", e.what());
  }
  set_default_threads(0);
  EXPECT_LE(last, 100u);
}
