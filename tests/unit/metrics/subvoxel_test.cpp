// The plane rugosity's bound, the sub-voxel top surface against closed forms,
// the narrowest window, and coarse cells' fractions of observed and unknown
// columns.
#include <auvsurvey/core/error.hpp>
#include <auvsurvey/metrics/rugosity.hpp>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <sstream>

#include <octomap/OcTree.h>

#include "synthetic.hpp"

using namespace auvsurvey;
using auvsurvey::test::surface_map;

namespace {

metrics::Grid grid_of(const map::OccupancyMap& m, double cell, double window, metrics::TopSurface top,
                      const Area& area) {
  metrics::RugosityOptions o;
  o.cell = cell;
  o.window_m = window;
  o.top = top;
  o.area = area;
  return metrics::rugosity_grid(m, o);
}

// Surface area over horizontal area of f over a window, from a fine
// triangulation (h = 5 mm): the true rugosity R_xy estimates.
double true_rugosity(const test::Surface& f, double x0, double y0, double w, double h = 0.005) {
  const int n = static_cast<int>(std::lround(w / h));
  double area = 0.0;
  auto p = [&](int i, int j) {
    const double x = x0 + i * h, y = y0 + j * h;
    return Eigen::Vector3d(x, y, f(x, y));
  };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d a = p(i, j), b = p(i + 1, j), c = p(i, j + 1), d = p(i + 1, j + 1);
      area += 0.5 * ((b - a).cross(d - a).norm() + (d - a).cross(c - a).norm());
    }
  return area / (w * w);
}

struct Errors {
  double mean = 0.0, max = 0.0, mean_value = 0.0, max_value = 0.0;
};
// Errors of the rugosity layer against the true rugosity of each cell's window.
Errors errors_against_truth(const metrics::Grid& g, const test::Surface& f, double w) {
  Errors e;
  const auto& r = g.layer("rugosity").values;
  for (std::size_t j = 0; j < g.lattice.ny; ++j)
    for (std::size_t i = 0; i < g.lattice.nx; ++i) {
      const double v = r[j * g.lattice.nx + i];
      const double t = true_rugosity(f, g.lattice.x_of(i) - 0.5 * w, g.lattice.y_of(j) - 0.5 * w, w);
      e.mean += std::abs(v - t);
      e.max = std::max(e.max, std::abs(v - t));
      e.mean_value += v;
      e.max_value = std::max(e.max_value, v);
    }
  e.mean /= static_cast<double>(r.size());
  e.mean_value /= static_cast<double>(r.size());
  return e;
}

const char* name(metrics::TopSurface t) { return t == metrics::TopSurface::voxel ? "voxel" : "subvoxel"; }

}  // namespace

// Whatever the surface, the surface over its projection on a plane is at least 1.
TEST(PlaneRugosity, NeverBelowOneOnRandomSurfaces) {
  const double res = 0.1, size = 3.0;
  const int n = static_cast<int>(size / res);
  std::size_t checked = 0;
  for (unsigned seed = 1; seed <= 3; ++seed)
    for (double amplitude : {0.02, 0.3, 2.0})
      for (double slope : {0.0, 0.4, 2.5}) {
        std::mt19937 rng(seed);
        std::uniform_real_distribution<double> u(0.0, amplitude);
        std::vector<double> noise(static_cast<std::size_t>(n * n));
        for (double& v : noise) v = u(rng);
        const test::Surface f = [&](double x, double y) {
          const int i = std::clamp(static_cast<int>(x / res), 0, n - 1), j = std::clamp(static_cast<int>(y / res), 0, n - 1);
          return slope * (0.6 * x + 0.8 * y) + noise[static_cast<std::size_t>(j * n + i)];
        };
        const auto m = surface_map(f, 0.0, 0.0, size, size, res);
        for (auto top : {metrics::TopSurface::voxel, metrics::TopSurface::subvoxel}) {
          const metrics::Grid g = grid_of(m, 0.2, 0.5, top, {{0.0, 0.0}, {size, size}});
          for (double r : g.layer("rugosity_plane").values) {
            ASSERT_TRUE(std::isfinite(r)) << "seed " << seed << " amplitude " << amplitude << " slope " << slope;
            EXPECT_GE(r, 1.0) << name(top) << " seed " << seed << " amplitude " << amplitude << " slope " << slope;
            ++checked;
          }
          for (double r : g.layer("rugosity").values) EXPECT_GE(r, 1.0);
        }
      }
  EXPECT_EQ(checked, 3u * 3u * 3u * 2u * 15u * 15u);
}

// A plane: the sub-voxel surface recovers it, so R is the secant and the plane
// rugosity 1; the voxel tops carry the quantisation bias (rugosity_test.cpp).
TEST(SubvoxelTop, TiltedPlaneIsSecantAndPlaneRugosityOne) {
  const double res = 0.05;
  for (double theta : {0.05, 0.3, 0.6}) {
    const double t = std::tan(theta);
    const auto m = surface_map([t](double x, double y) { return 0.013 + x * t + 0.2 * t * y; }, 0.0, 0.0, 6.0, 4.0, res);
    const metrics::Grid g = grid_of(m, 0.5, 1.0, metrics::TopSurface::subvoxel, {{1.0, 1.0}, {5.0, 3.0}});
    const double secant = std::sqrt(1.0 + t * t + 0.04 * t * t);
    for (double r : g.layer("rugosity").values) EXPECT_NEAR(r, secant, 2e-3) << "theta " << theta;
    for (double r : g.layer("rugosity_plane").values) {
      EXPECT_NEAR(r, 1.0, 2e-3) << "theta " << theta;
      EXPECT_GE(r, 1.0);
    }
  }
}

// The case: a smooth mound on a 5 % slope, true rugosity 1.000-1.004,
// 0.5 m windows at 0.1 m voxels. The voxel tops draw rings; the sub-voxel
// surface does not.
TEST(SubvoxelTop, MoundOnASlopeReadsSmooth) {
  const double res = 0.1, w = 0.5;
  const test::Surface f = [](double x, double y) {
    const double r2 = (x - 5.0) * (x - 5.0) + (y - 5.0) * (y - 5.0);
    return 0.013 + 0.05 * x + 0.15 * std::exp(-r2 / (2.0 * 1.5 * 1.5));
  };
  const auto m = surface_map(f, 0.0, 0.0, 10.0, 10.0, res);
  Errors e[2];
  for (auto top : {metrics::TopSurface::voxel, metrics::TopSurface::subvoxel}) {
    const metrics::Grid g = grid_of(m, w, w, top, {{1.0, 1.0}, {9.0, 9.0}});
    e[static_cast<int>(top)] = errors_against_truth(g, f, w);
    const Errors& x = e[static_cast<int>(top)];
    std::cout << "mound on 5 % slope, " << name(top) << ": mean R " << x.mean_value << ", max R " << x.max_value
              << ", mean |R - true| " << x.mean << ", max |R - true| " << x.max << "\n";
  }
  EXPECT_GT(e[0].max, 0.1);  // the rings the issue saw
  EXPECT_LT(e[1].max, 0.002);
  EXPECT_LT(e[1].mean, 0.0005);
}

// A map without the surface-heights record (a stock tool rewrote it): the
// sub-voxel top falls back to the smoothest surface inside the top voxels,
// which still removes the rings, but less exactly than the recorded heights.
TEST(SubvoxelTop, WithoutRecordedHeightsTheSmoothestSurface) {
  const double res = 0.1, w = 0.5;
  const test::Surface f = [](double x, double y) {
    const double r2 = (x - 5.0) * (x - 5.0) + (y - 5.0) * (y - 5.0);
    return 0.013 + 0.05 * x + 0.15 * std::exp(-r2 / (2.0 * 1.5 * 1.5));
  };
  const auto m = surface_map(f, 0.0, 0.0, 10.0, 10.0, res);
  std::ostringstream stock;
  ASSERT_TRUE(octomap::OcTree(m.octree()).write(stock));
  const map::OccupancyMap stripped = map::read_map_bytes(stock.str(), "stock.ot");
  ASSERT_TRUE(stripped.surface_heights().empty());
  ASSERT_FALSE(m.surface_heights().empty());
  const Errors recorded = errors_against_truth(grid_of(m, w, w, metrics::TopSurface::subvoxel, {{1.0, 1.0}, {9.0, 9.0}}), f, w);
  const Errors smoothest =
      errors_against_truth(grid_of(stripped, w, w, metrics::TopSurface::subvoxel, {{1.0, 1.0}, {9.0, 9.0}}), f, w);
  const Errors voxel = errors_against_truth(grid_of(stripped, w, w, metrics::TopSurface::voxel, {{1.0, 1.0}, {9.0, 9.0}}), f, w);
  std::cout << "mound on 5 % slope, max |R - true|: voxel " << voxel.max << ", smoothest " << smoothest.max
            << ", recorded heights " << recorded.max << "\n";
  EXPECT_GT(voxel.max, 0.1);
  EXPECT_LT(smoothest.max, 0.01);
  EXPECT_LT(recorded.max, smoothest.max);
}

TEST(SubvoxelTop, SinusoidCloserToItsAreaRatio) {
  const double res = 0.05, amplitude = 0.2, wavelength = 2.0, w = 2.0;
  const double kw = 2.0 * M_PI / wavelength;
  const test::Surface f = [&](double x, double) { return 0.5 + amplitude * std::sin(kw * x); };
  const auto m = surface_map(f, 0.0, 0.0, 8.0, 4.0, res);
  Errors e[2];
  for (auto top : {metrics::TopSurface::voxel, metrics::TopSurface::subvoxel}) {
    const metrics::Grid g = grid_of(m, 1.0, w, top, {{2.0, 1.0}, {6.0, 3.0}});
    e[static_cast<int>(top)] = errors_against_truth(g, f, w);
    std::cout << "sinusoid A=0.2 L=2, " << name(top) << ": mean |R - true| " << e[static_cast<int>(top)].mean
              << ", max " << e[static_cast<int>(top)].max << "\n";
  }
  // Measured 0.053 (voxel) and 0.0002 (sub-voxel, the recorded heights; the
  // least-energy surface alone, which shaves crests and troughs by up to half
  // a voxel, gave 0.016).
  EXPECT_LT(e[1].max, 0.002);
  EXPECT_LT(e[1].max, 0.1 * e[0].max);
}

TEST(SubvoxelTop, FlatGroundStaysOneAndParsesItsName) {
  const auto m = surface_map([](double, double) { return 0.013; }, 0.0, 0.0, 3.0, 3.0, 0.1);
  const metrics::Grid g = grid_of(m, 0.5, 1.0, metrics::TopSurface::subvoxel, {{0.0, 0.0}, {3.0, 3.0}});
  for (double r : g.layer("rugosity").values) EXPECT_NEAR(r, 1.0, 1e-12);
  EXPECT_EQ(metrics::parse_top_surface("voxel"), metrics::TopSurface::voxel);
  EXPECT_EQ(metrics::parse_top_surface("subvoxel"), metrics::TopSurface::subvoxel);
  EXPECT_THROW(metrics::parse_top_surface("sub-voxel"), UsageError);
}

TEST(FastRugosity, RefusesWindowsUnderThreeColumns) {
  const auto m = surface_map([](double, double) { return 0.03; }, 0.0, 0.0, 2.0, 2.0, 0.1);
  metrics::RugosityOptions o;
  o.window_m = 0.29;
  EXPECT_THROW(metrics::rugosity_grid(m, o), UsageError);
  o.window_m = 0.3;  // three columns: accepted
  const metrics::Grid g = metrics::rugosity_grid(m, o);
  EXPECT_EQ(g.layer("rugosity_n").values[10 * g.lattice.nx + 10], 9.0);
  EXPECT_DOUBLE_EQ(metrics::min_window_m(0.1), 0.30000000000000004);
}

// A coarse cell: the fractions of its columns observed and unknown, as counted
// on the map's own lattice, and the state from them.
TEST(CoarseCells, FractionsOfObservedAndUnknownColumns) {
  const double res = 0.1;
  // Camera ground over x in [0, 1.7): coarse cells [0, 1) are seen, [1, 2)
  // hold 7 seen columns of 10 across and 3 unknown, [2, 3) nothing.
  const auto m = surface_map([](double, double) { return 0.03; }, 0.0, 0.0, 1.7, 2.0, res);
  const Area area{{0.0, 0.0}, {3.0, 2.0}};
  const metrics::Grid fine = grid_of(m, res, 1.0, metrics::TopSurface::voxel, area);
  const metrics::Grid coarse = grid_of(m, 1.0, 1.0, metrics::TopSurface::voxel, area);
  ASSERT_EQ(coarse.lattice.nx, 3u);
  ASSERT_EQ(coarse.lattice.ny, 2u);
  const auto& fine_state = fine.layer("state").values;
  for (std::size_t cj = 0; cj < 2; ++cj)
    for (std::size_t ci = 0; ci < 3; ++ci) {
      double observed = 0, unknown = 0, n = 0;
      for (std::size_t j = cj * 10; j < cj * 10 + 10; ++j)
        for (std::size_t i = ci * 10; i < ci * 10 + 10; ++i) {
          const double s = fine_state[j * fine.lattice.nx + i];
          observed += s == static_cast<double>(metrics::ColumnState::observed);
          unknown += s == static_cast<double>(metrics::ColumnState::unknown);
          ++n;
        }
      const std::size_t k = cj * 3 + ci;
      EXPECT_DOUBLE_EQ(coarse.layer("observed_fraction").values[k], observed / n);
      EXPECT_DOUBLE_EQ(coarse.layer("unknown_fraction").values[k], unknown / n);
      const auto expected = observed / n >= 0.5 ? metrics::ColumnState::observed
                            : unknown / n > 0.5 ? metrics::ColumnState::unknown
                                                : metrics::ColumnState::uncertain;
      EXPECT_EQ(coarse.layer("state").values[k], static_cast<double>(expected)) << "cell " << ci << "," << cj;
    }
  // The cell on the edge of the ground is observed although 3 of its 10
  // columns across are unknown (the least observed state made it unknown).
  EXPECT_NEAR(coarse.layer("unknown_fraction").values[1], 0.3, 1e-12);
  EXPECT_EQ(coarse.layer("state").values[1], static_cast<double>(metrics::ColumnState::observed));
  EXPECT_EQ(coarse.layer("unknown_fraction").values[2], 1.0);
  EXPECT_EQ(coarse.layer("state").values[2], static_cast<double>(metrics::ColumnState::unknown));
  // A cell of one column keeps that column's state.
  for (std::size_t k = 0; k < fine.lattice.size(); ++k) {
    const double f = fine.layer("observed_fraction").values[k];
    EXPECT_TRUE(f == 0.0 || f == 1.0);
    EXPECT_EQ(f == 1.0, fine_state[k] == static_cast<double>(metrics::ColumnState::observed));
  }
}
