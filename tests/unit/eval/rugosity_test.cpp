// Multi-scale rugosity against closed forms: a tilted plane (1 against its
// best-fit plane, 1/cos(slope) against XY), a cosine ridge (arc length over
// span), and exact clipping (windows tile the surface without gaps).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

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

TEST(Rugosity, SiteScoreCountsUnseenWindowsAsFlat) {
  // The truth is a bumpy surface over the whole 4 x 4 m area; the estimate is
  // the truth itself, but only over its left half (columns 0 and 1).
  const auto bumps = [](double x, double y) { return 0.2 * std::sin(3.0 * x) * std::cos(2.0 * y); };
  const Area area{{0, 0}, {4, 4}};
  const auto truth = window_rugosity(grid_mesh(0, 0, 16, 16, 0.25, bumps), area, 1.0);
  const auto half = window_rugosity(grid_mesh(0, 0, 8, 16, 0.25, bumps), area, 1.0);
  const auto score = compare_rugosity(half, truth, 0.95);
  EXPECT_EQ(score.windows, 8u);
  EXPECT_EQ(score.mse, 0.0);  // where it claims anything it is right
  EXPECT_EQ(score.site_windows, 16u);
  double unseen = 0.0;
  for (const auto& w : truth)
    if (w.column >= 2) unseen += (w.rugosity - 1.0) * (w.rugosity - 1.0);
  EXPECT_GT(unseen, 0.0);
  EXPECT_NEAR(score.site_mse, unseen / 16.0, 1e-15);
  // A map covering everything scores the same on both.
  const auto whole = compare_rugosity(truth, truth, 0.95);
  EXPECT_EQ(whole.site_windows, whole.windows);
  EXPECT_EQ(whole.site_mse, whole.mse);
  // Nothing at all: the flat-ground score, not NaN.
  const auto nothing = compare_rugosity(window_rugosity(io::TriangleMesh{}, area, 1.0), truth, 0.95);
  EXPECT_EQ(nothing.windows, 0u);
  EXPECT_TRUE(std::isnan(nothing.mse));
  EXPECT_EQ(nothing.site_windows, 16u);
  EXPECT_GT(nothing.site_mse, score.site_mse);
}

namespace {

// Two triangles for the quad a, b, c, d (counter-clockwise seen from outside).
void add_quad(io::TriangleMesh& mesh, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
              const Eigen::Vector3d& d) {
  const int i = static_cast<int>(mesh.vertices.size());
  for (const auto* p : {&a, &b, &c, &d}) mesh.vertices.push_back(*p);
  mesh.faces.emplace_back(i, i + 1, i + 2);
  mesh.faces.emplace_back(i, i + 2, i + 3);
}

// A 2 x 2 m floor at z = 0 with a vertical-sided box of 1 x 1 x h in its middle.
io::TriangleMesh box_on_plane(double h) {
  io::TriangleMesh mesh;
  const double s = 0.5;
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) {
      const bool top = i >= 1 && i <= 2 && j >= 1 && j <= 2;
      const double z = top ? h : 0.0, x = i * s, y = j * s;
      add_quad(mesh, {x, y, z}, {x + s, y, z}, {x + s, y + s, z}, {x, y + s, z});
    }
  // Walls, normals outward.
  add_quad(mesh, {0.5, 0.5, 0}, {1.5, 0.5, 0}, {1.5, 0.5, h}, {0.5, 0.5, h});  // south, -y
  add_quad(mesh, {1.5, 0.5, 0}, {1.5, 1.5, 0}, {1.5, 1.5, h}, {1.5, 0.5, h});  // east, +x
  add_quad(mesh, {1.5, 1.5, 0}, {0.5, 1.5, 0}, {0.5, 1.5, h}, {1.5, 1.5, h});  // north, +y
  add_quad(mesh, {0.5, 1.5, 0}, {0.5, 0.5, 0}, {0.5, 0.5, h}, {0.5, 1.5, h});  // west, -x
  return mesh;
}

}  // namespace

// Walls have no horizontal extent: the height fit stays level (the box is
// centred), and the ratio is exact and finite: (4 + 4 h) / 4.
TEST(Rugosity, VerticalSidedBoxOnAPlaneIsExact) {
  for (double h : {0.1, 0.5, 3.0}) {
    const auto windows = window_rugosity(box_on_plane(h), Area{{0, 0}, {2, 2}}, 2.0);
    ASSERT_EQ(windows.size(), 1u);
    const auto& w = windows[0];
    EXPECT_NEAR(w.surface_area, 4.0 + 4.0 * h, 1e-12);
    EXPECT_NEAR(w.xy_area, 4.0, 1e-12);
    EXPECT_NEAR(w.plane_normal.z(), 1.0, 1e-12) << "h " << h;
    EXPECT_NEAR(w.rugosity, 1.0 + h, 1e-12) << "h " << h;
    EXPECT_NEAR(w.xy_rugosity, 1.0 + h, 1e-12);
  }
}

// A step with an overhanging lip, constant along y. Profile (x, z):
// floor (0,0)-(1,0), wall up to (1,0.8), underside back to (0.7,0.8), lip
// front up to (0.7,1), top out to (2,1). The plane is the horizontal-area
// weighted least-squares fit of z = a x + c over the floor, the underside and
// the top (the walls weigh nothing); the rugosity is the surface over the
// projection of the vector area on it.
TEST(Rugosity, OverhangUsesTheHeightFitAndStaysAtLeastOne) {
  io::TriangleMesh mesh;
  const std::vector<Eigen::Vector2d> profile = {{0, 0}, {1, 0}, {1, 0.8}, {0.7, 0.8}, {0.7, 1}, {2, 1}};
  for (std::size_t k = 0; k + 1 < profile.size(); ++k) {
    const auto& p = profile[k];
    const auto& q = profile[k + 1];
    add_quad(mesh, {p.x(), 0, p.y()}, {q.x(), 0, q.y()}, {q.x(), 2, q.y()}, {p.x(), 2, p.y()});
  }
  const auto windows = window_rugosity(mesh, Area{{0, 0}, {2, 2}}, 2.0);
  ASSERT_EQ(windows.size(), 1u);
  const auto& w = windows[0];
  // Horizontal pieces (x0, x1, z), each weighted by its length in x.
  const double pieces[3][3] = {{0, 1, 0}, {0.7, 1, 0.8}, {0.7, 2, 1}};
  double sw = 0, sx = 0, sxx = 0, sz = 0, sxz = 0;
  for (const auto& p : pieces) {
    const double len = p[1] - p[0], mx = (p[1] * p[1] - p[0] * p[0]) / 2, mxx = (std::pow(p[1], 3) - std::pow(p[0], 3)) / 3;
    sw += len, sx += mx, sxx += mxx, sz += len * p[2], sxz += mx * p[2];
  }
  const double a = (sw * sxz - sx * sz) / (sw * sxx - sx * sx);
  const double surface = 2.0 * (1 + 0.8 + 0.3 + 0.2 + 1.3);
  // Vector area: 2 x (sum of -dz, 0, sum of dx) = (-2, 0, 4).
  const double expected = surface * std::sqrt(1 + a * a) / std::abs(2 * a + 4);
  EXPECT_NEAR(w.surface_area, surface, 1e-12);
  EXPECT_NEAR(w.xy_rugosity, surface / 4.0, 1e-12);
  EXPECT_NEAR(w.rugosity, expected, 1e-9);
  EXPECT_NEAR(w.plane_normal.x(), -a / std::sqrt(1 + a * a), 1e-9);
  EXPECT_NEAR(w.plane_normal.y(), 0.0, 1e-12);
  EXPECT_GE(w.rugosity, 1.0);
  EXPECT_TRUE(std::isfinite(w.rugosity));
}

// Random rough meshes, some with walls: never below 1.
TEST(Rugosity, NeverBelowOneOnRandomMeshes) {
  std::mt19937 rng(7);
  for (double amplitude : {0.01, 0.3, 3.0}) {
    std::uniform_real_distribution<double> u(0.0, amplitude);
    std::vector<double> z(21 * 21);
    for (double& v : z) v = u(rng);
    const auto mesh = grid_mesh(0, 0, 20, 20, 0.2, [&](double x, double y) {
      return 0.7 * x + z[static_cast<std::size_t>(std::lround(y / 0.2) * 21 + std::lround(x / 0.2))];
    });
    for (double size : {0.4, 1.0, 2.0})
      for (const auto& w : window_rugosity(mesh, Area{{0, 0}, {4, 4}}, size)) {
        ASSERT_TRUE(std::isfinite(w.rugosity));
        EXPECT_GE(w.rugosity, 1.0) << "amplitude " << amplitude << " size " << size;
        EXPECT_GE(w.xy_rugosity, 1.0);
      }
  }
  EXPECT_GE(window_rugosity(box_on_plane(5.0), Area{{0.3, 0.3}, {1.3, 1.3}}, 1.0)[0].rugosity, 1.0);
}
