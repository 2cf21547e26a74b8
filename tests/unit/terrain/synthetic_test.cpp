#include <gtest/gtest.h>
#include <unistd.h>

#include <auvsurvey/core/error.hpp>
#include <auvsurvey/core/parallel.hpp>
#include <auvsurvey/io/file.hpp>
#include <auvsurvey/terrain/grid.hpp>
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

TEST(Synthetic, UnevenHasRoughReefAndSmoothSandThatSonarStillRanks) {
  SyntheticOptions o = small(SeafloorKind::uneven, 40.0);
  o.seed = 1;
  const Terrain t = make_synthetic_terrain(o);
  const SyntheticSurface s(o);
  const io::Raster rug = dem_rugosity(t.dem, 1.0);
  std::vector<float> reef, sand;
  for (std::size_t r = 0; r < rug.rows; ++r)
    for (std::size_t c = 0; c < rug.cols; ++c) {
      const double w = s.reef_weight(rug.x_of(c), rug.y_of(r));
      if (w > 0.5) reef.push_back(rug.bands[0][r * rug.cols + c]);
      if (w == 0.0) sand.push_back(rug.bands[0][r * rug.cols + c]);
    }
  ASSERT_GT(reef.size(), 50u);
  ASSERT_GT(sand.size(), 200u);
  const Summary rs = summarise(reef), ss = summarise(sand);
  // At this 4 cm DEM the real reef DEM (reef-phr, averaged to 4 cm) has a
  // median of 1.139 in 1 m windows; the reef here measured 1.180.
  EXPECT_GT(rs.median, 1.12);
  EXPECT_LT(ss.max, 1.05);
  EXPECT_GT(rs.p05, ss.p95);
  // A 0.5 m sonar footprint smooths the relief away but keeps the ranking.
  const io::Raster coarse = dem_rugosity(smooth_dem(t.dem, 0.5), 1.0);
  const Summary cs = summarise(coarse.bands[0]);
  EXPECT_LT(cs.p95, summarise(rug.bands[0]).p95);
  std::vector<float> reef_fine, reef_coarse, sand_coarse, reef_all;
  for (std::size_t r = 0; r < rug.rows; ++r)
    for (std::size_t c = 0; c < rug.cols; ++c) {
      const double w = s.reef_weight(rug.x_of(c), rug.y_of(r));
      if (w > 0.2) {
        reef_fine.push_back(rug.bands[0][r * rug.cols + c]);
        reef_coarse.push_back(coarse.bands[0][r * rug.cols + c]);
      }
      if (w == 0.0) sand_coarse.push_back(coarse.bands[0][r * rug.cols + c]);
    }
  const Summary rc = summarise(reef_coarse), sc = summarise(sand_coarse);
  std::printf("fine reef %.3f..%.3f median %.3f, sand %.3f..%.3f; smoothed reef %.3f..%.3f median %.3f, sand %.3f..%.3f; "
              "rank correlation all %.3f, reef %.3f\n",
              rs.min, rs.max, rs.median, ss.min, ss.max, rc.min, rc.max, rc.median, sc.min, sc.max,
              rank_correlation(rug.bands[0], coarse.bands[0]), rank_correlation(reef_fine, reef_coarse));
  EXPECT_GT(rc.p05, sc.p95);
  EXPECT_GT(rank_correlation(reef_fine, reef_coarse), 0.6);
}

TEST(Synthetic, EvenIsRoughEverywhere) {
  const Terrain t = make_synthetic_terrain(small(SeafloorKind::even, 12.0));
  const Summary s = summarise(dem_rugosity(t.dem, 1.0).bands[0]);
  // Measured 1.143; the real reef DEM averaged to 4 cm: 1.100 to 1.181.
  EXPECT_GT(s.min, 1.1);
  EXPECT_LT(s.max / s.min, 1.6);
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
