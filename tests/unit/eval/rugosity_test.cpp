// Multi-scale rugosity against closed forms: a tilted plane (1 against its
// best-fit plane, 1/cos(slope) against XY), a cosine ridge (arc length over
// span), and exact clipping (windows tile the surface without gaps).
#include <gtest/gtest.h>

#include <cmath>

#include "auvsurvey/eval/rugosity.hpp"
#include "synthetic.hpp"

using namespace auvsurvey;
using namespace auvsurvey::eval;
using synthetic::grid_mesh;

TEST(Rugosity, TiltedPlane) {
  const double a = 0.3, b = -0.2;
  const auto mesh = grid_mesh(-1, -1, 14, 12, 0.5, [&](double x, double y) { return a * x + b * y + 4.0; });
  const auto windows = window_rugosity(mesh, Area{{0, 0}, {4, 4}}, 1.0);
  ASSERT_EQ(windows.size(), 16u);
  for (const auto& w : windows) {
    EXPECT_NEAR(w.coverage, 1.0, 1e-12);
    EXPECT_NEAR(w.rugosity, 1.0, 1e-12);
    EXPECT_NEAR(w.xy_rugosity, std::sqrt(1 + a * a + b * b), 1e-12);
  }
}

TEST(Rugosity, CosineRidgeMatchesArcLength) {
  // z = A cos(2 pi x / L): symmetric in every window of edge L, so the
  // best-fit plane is level and both ratios are arc length over L.
  const double amplitude = 0.1, wavelength = 1.0, k = 2 * M_PI / wavelength;
  const auto mesh = grid_mesh(0, 0, 800, 4, 0.005, [&](double x, double) { return amplitude * std::cos(k * x); });
  // The same grid is 4 m x 0.02 m; stretch it in y (the surface is constant in y).
  auto wide = mesh;
  for (auto& v : wide.vertices) v.y() *= 100.0;
  double arc = 0.0;  // Simpson's rule over one period
  const int steps = 20000;
  for (int i = 0; i <= steps; ++i) {
    const double x = wavelength * i / steps;
    const double w = (i == 0 || i == steps) ? 1 : (i % 2 ? 4 : 2);
    arc += w * std::sqrt(1 + std::pow(amplitude * k * std::sin(k * x), 2));
  }
  const double expected = arc * (wavelength / steps) / 3.0 / wavelength;
  EXPECT_GT(expected, 1.09);  // a rough surface, not a trivial 1
  for (double size : {1.0, 2.0}) {
    const auto windows = window_rugosity(wide, Area{{0, 0}, {4, 2}}, size);
    ASSERT_FALSE(windows.empty());
    for (const auto& w : windows) {
      EXPECT_NEAR(w.coverage, 1.0, 1e-9);
      EXPECT_NEAR(w.rugosity, expected, 2e-4) << "window " << w.column << "," << w.row << " size " << size;
      EXPECT_NEAR(w.xy_rugosity, expected, 2e-4);
    }
  }
}

TEST(Rugosity, ClippingTilesTheSurfaceExactly) {
  // Large triangles spanning many windows, windows not aligned with them.
  const auto mesh = grid_mesh(-0.3, -0.7, 4, 3, 3.1, [](double x, double y) { return 0.2 * x - 0.1 * y; });
  const Area area{{0.05, 0.1}, {8.05, 7.1}};
  for (double size : {0.5, 1.0, 3.5}) {
    const auto windows = window_rugosity(mesh, area, size);
    double surface = 0.0;
    for (const auto& w : windows) {
      EXPECT_NEAR(w.xy_area, size * size, 1e-9);
      surface += w.surface_area;
    }
    const double covered = std::floor(area.width() / size + 1e-9) * std::floor(area.height() / size + 1e-9) * size * size;
    EXPECT_NEAR(surface, covered * std::sqrt(1 + 0.04 + 0.01), 1e-8);
  }
}

TEST(Rugosity, PartialAndEmptyWindows) {
  // A mesh covering the left half of the area only.
  const auto mesh = grid_mesh(0, 0, 4, 8, 0.5, [](double, double) { return 0.0; });
  const auto windows = window_rugosity(mesh, Area{{0, 0}, {4, 4}}, 1.0);
  ASSERT_EQ(windows.size(), 16u);
  for (const auto& w : windows) {
    if (w.column < 2) {
      EXPECT_NEAR(w.coverage, 1.0, 1e-12);
      EXPECT_NEAR(w.rugosity, 1.0, 1e-12);
    } else {
      EXPECT_EQ(w.coverage, 0.0);
      EXPECT_TRUE(std::isnan(w.rugosity));
    }
  }
}

TEST(Rugosity, ComparisonIsTheMeanSquaredDifference) {
  const auto flat = grid_mesh(0, 0, 8, 8, 0.5, [](double, double) { return 0.0; });
  const auto tilted = grid_mesh(0, 0, 8, 8, 0.5, [](double x, double) { return 0.5 * x * x / 4.0; });
  const Area area{{0, 0}, {4, 4}};
  const auto truth = window_rugosity(tilted, area, 1.0);
  const auto estimate = window_rugosity(flat, area, 1.0);
  const auto same = compare_rugosity(truth, truth, 0.95);
  EXPECT_EQ(same.windows, 16u);
  EXPECT_EQ(same.mse, 0.0);
  const auto differ = compare_rugosity(estimate, truth, 0.95);
  double expected = 0.0;
  for (const auto& w : truth) expected += (w.rugosity - 1.0) * (w.rugosity - 1.0);
  EXPECT_NEAR(differ.mse, expected / 16.0, 1e-15);
  EXPECT_GT(differ.mse, 0.0);
}
