#include <gtest/gtest.h>

#include <auvsurvey/core/error.hpp>
#include <auvsurvey/terrain/realism.hpp>

#include <cmath>
#include <random>

using namespace auvsurvey;
using namespace auvsurvey::terrain;

namespace {

constexpr double kPi = 3.14159265358979323846;

template <class F>
HeightProfile sampled(double length, double step, F z) {
  HeightProfile p;
  for (double d = 0.0; d <= length + 1e-9; d += step) {
    p.distance_m.push_back(d);
    p.height_m.push_back(z(d));
  }
  return p;
}

}  // namespace

TEST(Realism, ChainRugosityOfAPlaneIsItsSecantAndOfASinusoidItsArcLength) {
  const HeightProfile tilted = sampled(20.0, 0.005, [](double d) { return 0.3 * d; });
  EXPECT_NEAR(chain_rugosity(tilted, 0.1), std::sqrt(1.0 + 0.09), 1e-9);
  // z = a sin(2 pi d / L): a chain much finer than L follows the arc, whose
  // length a period is L * (2/pi) * sqrt(1 + k^2) * E(k^2 / (1 + k^2)), k = 2 pi a / L;
  // here integrated numerically at a far finer step than the chain's.
  const double a = 0.05, L = 1.0;
  auto z = [&](double d) { return a * std::sin(2.0 * kPi * d / L); };
  double arc = 0.0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double d0 = 20.0 * i / n, d1 = 20.0 * (i + 1) / n;
    arc += std::hypot(d1 - d0, z(d1) - z(d0));
  }
  const HeightProfile wave = sampled(20.0, 0.002, z);
  EXPECT_NEAR(chain_rugosity(wave, 0.02), arc / 20.0, 2e-4);
  // A chain of a full period's links lies flat on the crests' line.
  EXPECT_NEAR(chain_rugosity(wave, 1.0), 1.0, 1e-6);
  // A chain finer than the samples is not measured.
  EXPECT_TRUE(std::isnan(chain_rugosity(sampled(20.0, 0.1, z), 0.02)));
}

TEST(Realism, DetrendedSpreadOfASinusoidOnASlope) {
  // Whole periods in every piece, symmetric about its middle (so the wave
  // does not tilt the fitted line): the s.d. is a / sqrt(2) and the range
  // 2 a, whatever the slope.
  const double a = 0.2;
  const HeightProfile p = sampled(20.0, 0.001, [&](double d) { return 0.1 * d + a * std::cos(2.0 * kPi * d / 0.5); });
  EXPECT_NEAR(detrended_sd(p, 5.0), a / std::sqrt(2.0), 2e-3);
  EXPECT_NEAR(detrended_range(p, 5.0), 2.0 * a, 5e-3);
  // A piece longer than the profile has no figure.
  EXPECT_TRUE(std::isnan(detrended_sd(p, 30.0)));
}

TEST(Realism, SpectralSlopeOfSelfAffineProfiles) {
  // Random-phase profiles with power falling as k^-beta.
  for (double beta : {1.5, 2.0, 3.0}) {
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> phase(0.0, 2.0 * kPi);
    const double length = 20.0, step = 0.005;
    std::vector<double> phases(2000);
    for (double& f : phases) f = phase(rng);
    const HeightProfile p = sampled(length, step, [&](double d) {
      double z = 0.0;
      for (int m = 1; m <= 2000; ++m) {
        const double k = m / length;
        z += std::pow(k, -beta / 2.0) * std::cos(2.0 * kPi * k * d + phases[m - 1]);
      }
      return 1e-3 * z;
    });
    EXPECT_NEAR(spectral_slope(p), -beta, 0.25) << beta;
  }
}

TEST(Realism, FiguresOfAProfileAndBadProfiles) {
  const HeightProfile p = sampled(20.0, 0.007, [](double d) { return 0.1 * std::sin(d) + 0.01 * std::sin(40.0 * d); });
  const ProfileFigures f = profile_figures(p);
  EXPECT_GT(f.chain_rugosity_2cm, f.chain_rugosity_50cm);
  EXPECT_GE(f.chain_rugosity_50cm, 1.0);
  EXPECT_LT(f.detrended_sd_05m, f.detrended_sd_5m);
  EXPECT_GT(f.relief_20m, 0.15);
  HeightProfile back = p;
  std::swap(back.distance_m[3], back.distance_m[4]);
  EXPECT_THROW(profile_figures(back), Error);
  HeightProfile tiny;
  tiny.distance_m = {0, 1, 2};
  tiny.height_m = {0, 0, 0};
  EXPECT_THROW(profile_figures(tiny), Error);
  HeightProfile nan = p;
  nan.height_m[5] = NAN;
  EXPECT_THROW(profile_figures(nan), Error);
}

TEST(Realism, DemLinesRunEastAndNorth) {
  io::Raster dem;
  dem.cols = 10;
  dem.rows = 12;
  dem.dx = dem.dy = 0.5;
  dem.x_min = 100.0;
  dem.y_max = 50.0;
  dem.bands.assign(1, std::vector<float>(120));
  for (std::size_t r = 0; r < 12; ++r)
    for (std::size_t c = 0; c < 10; ++c) dem.bands[0][r * 10 + c] = static_cast<float>(c + 100 * r);
  dem.bands[0][3 * 10 + 4] = NAN;
  const HeightProfile row = dem_row_profile(dem, 3);
  ASSERT_EQ(row.distance_m.size(), 9u);
  EXPECT_DOUBLE_EQ(row.distance_m.front(), 100.25);
  const HeightProfile col = dem_column_profile(dem, 2);
  ASSERT_EQ(col.distance_m.size(), 12u);
  EXPECT_LT(col.distance_m.front(), col.distance_m.back());
  EXPECT_EQ(col.height_m.front(), 1102.0f);  // the southern row first
}
