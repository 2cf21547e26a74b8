// Fast rugosity against closed forms: flat and tilted planes and a sinusoid,
// built by inserting synthetic clouds into an OccupancyMap.
#include <auvsurvey/core/error.hpp>
#include <auvsurvey/metrics/rugosity.hpp>
#include <gtest/gtest.h>

#include <cmath>

#include "synthetic.hpp"

using namespace auvsurvey;
using auvsurvey::test::surface_map;

namespace {

// The quantisation bias. Heights are quantised to the voxel lattice, so over a
// plane of slope t in [n, n + 1] (per column step t res) each column-to-column
// step is n or n + 1 voxels, a fraction t - n of them n + 1, and the window mean
// of sqrt(1 + a^2) tends to the chord of that convex function between n and
// n + 1, not to sqrt(1 + t^2). 0 <= chord - sqrt(1 + t^2) <= 0.0899 (at t = 0.455).
double chord(double t) {
  t = std::abs(t);
  const double n = std::floor(t), fraction = t - n;
  return (1.0 - fraction) * std::sqrt(1.0 + n * n) + fraction * std::sqrt(1.0 + (n + 1) * (n + 1));
}

// Simpson's rule over [a, b] with n (even) intervals.
double integrate(const std::function<double(double)>& f, double a, double b, int n = 2000) {
  const double h = (b - a) / n;
  double s = f(a) + f(b);
  for (int k = 1; k < n; ++k) s += f(a + k * h) * (k % 2 ? 4.0 : 2.0);
  return s * h / 3.0;
}

const metrics::Layer& layer(const metrics::Grid& g, const char* name) { return g.layer(name); }

}  // namespace

TEST(ColumnRugosity, ClosedFormOnHandMadeColumns) {
  map::ColumnGrid c;
  c.resolution = 0.1;
  c.nx = 2;
  c.ny = 2;
  c.cells.resize(4);
  c.cells[0].top_occupied_z = 0.0;  // p00
  c.cells[1].top_occupied_z = 0.2;  // p10: dz/du = 2
  c.cells[2].top_occupied_z = 0.1;  // p01: dz/dv = 1
  // p11 unknown.
  const std::vector<double> r = metrics::column_rugosity(c);
  // |(res, 0, 0.2) x (0, res, 0.1)| / res^2 = sqrt(1 + 2^2 + 1^2).
  EXPECT_NEAR(r[0], std::sqrt(6.0), 1e-12);
  // (1, 0): no +u neighbour, backward p10 - p00; no +v neighbour (p11 unknown)
  // and no -v neighbour: undefined.
  EXPECT_TRUE(std::isnan(r[1]));
  // (0, 1): +u p11 unknown, no -u: undefined.
  EXPECT_TRUE(std::isnan(r[2]));
  EXPECT_TRUE(std::isnan(r[3]));
  c.cells[3].top_occupied_z = 0.3;  // now (1, 1): backward u 0.3 - 0.1, backward v 0.3 - 0.2
  const std::vector<double> r2 = metrics::column_rugosity(c);
  EXPECT_NEAR(r2[3], std::sqrt(1.0 + 4.0 + 1.0), 1e-12);
  EXPECT_NEAR(r2[1], std::sqrt(1.0 + 4.0 + 1.0), 1e-12);  // backward u 0.2, forward v 0.1
}

TEST(FastRugosity, FlatPlaneIsOneAndEdgesAverageFewerColumns) {
  const double res = 0.05;
  const auto m = surface_map([](double, double) { return 0.013; }, 0.0, 0.0, 6.0, 6.0, res);
  metrics::RugosityOptions o;
  o.cell = 0.5;
  o.window_m = 1.0;
  const metrics::Grid g = metrics::rugosity_grid(m, o);
  ASSERT_EQ(g.lattice.nx, 12u);
  ASSERT_EQ(g.lattice.ny, 12u);
  const auto& r = layer(g, "rugosity").values;
  const auto& n = layer(g, "rugosity_n").values;
  const auto& top = layer(g, "top_z_m").values;
  for (std::size_t k = 0; k < g.lattice.size(); ++k) {
    EXPECT_NEAR(r[k], 1.0, 1e-9);
    EXPECT_NEAR(top[k], 0.025, 1e-6);  // the centre of voxel [0, 0.05)
  }
  // Interior: a 1 m window holds 20 x 20 columns. Corner cell (0.25, 0.25):
  // the window [-0.25, 0.75)^2 is clipped to the 15 x 15 columns the map has.
  EXPECT_EQ(n[5 * 12 + 5], 400.0);
  EXPECT_EQ(n[0], 225.0);
  EXPECT_EQ(n[5], 300.0);
}

TEST(FastRugosity, TiltedPlaneIsSecantWithinQuantisation) {
  const double res = 0.05;
  for (double theta : {0.1, 0.3, 0.6, 0.9}) {
    const double t = std::tan(theta);
    const auto m = surface_map([t](double x, double) { return 0.013 + x * t; }, 0.0, 0.0, 6.0, 4.0, res);
    metrics::RugosityOptions o;
    o.cell = 1.0;
    o.window_m = 2.0;  // 40 columns along the slope
    o.top = metrics::TopSurface::voxel;  // the paper's voxel centres, whose steps this bounds
    o.area = Area{{2.0, 1.0}, {4.0, 3.0}};
    const metrics::Grid g = metrics::rugosity_grid(m, o);
    const double k = 2.0 / res;
    // The fraction of n + 1 steps in a window of k columns is off by at most 1/k.
    const double n = std::floor(t);
    const double sampling = (std::sqrt(1.0 + (n + 1) * (n + 1)) - std::sqrt(1.0 + n * n)) / k;
    // Against the window's best-fit plane the slope is gone: what is left is
    // the quantisation bias, chord(t) cos(theta) - 1, in [0, 0.0899 cos theta].
    for (double r : layer(g, "rugosity_plane").values) {
      EXPECT_NEAR(r, chord(t) * std::cos(theta), sampling + 1e-3) << "theta " << theta;
      EXPECT_GE(r, 1.0 - sampling) << "theta " << theta;
    }
    for (double r : layer(g, "rugosity").values) {
      EXPECT_NEAR(r, chord(t), sampling + 1e-9) << "theta " << theta;
      EXPECT_GE(r, 1.0 / std::cos(theta) - sampling) << "theta " << theta;
      EXPECT_LE(r, 1.0 / std::cos(theta) + 0.0899 + sampling) << "theta " << theta;
    }
  }
}

TEST(FastRugosity, SinusoidMatchesItsSurfaceAreaRatio) {
  const double res = 0.05, amplitude = 0.2, wavelength = 2.0;
  const double kw = 2.0 * M_PI / wavelength;
  const auto m = surface_map([&](double x, double) { return 0.5 + amplitude * std::sin(kw * x); }, 0.0, 0.0, 8.0,
                             4.0, res);
  // Length ratio of one period: (1/L) int sqrt(1 + (A k cos kx)^2) dx, an
  // elliptic integral of the second kind, by Simpson's rule.
  const double slope = amplitude * kw;
  const double analytic =
      integrate([&](double x) { return std::sqrt(1.0 + std::pow(slope * std::cos(kw * x), 2)); }, 0, wavelength) /
      wavelength;
  const double quantised = integrate([&](double x) { return chord(slope * std::cos(kw * x)); }, 0, wavelength) /
                           wavelength;
  metrics::RugosityOptions o;
  o.cell = 1.0;
  o.window_m = wavelength;  // whole periods
  o.top = metrics::TopSurface::voxel;  // the paper's voxel centres, whose steps this bounds
  o.area = Area{{2.0, 1.0}, {6.0, 3.0}};
  const metrics::Grid g = metrics::rugosity_grid(m, o);
  double worst_vs_quantised = 0.0, worst_vs_analytic = 0.0;
  for (double r : layer(g, "rugosity").values) {
    worst_vs_quantised = std::max(worst_vs_quantised, std::abs(r - quantised));
    worst_vs_analytic = std::max(worst_vs_analytic, r - analytic);
    // Beyond the chord model, each monotone half period can lose up to one
    // voxel of rise to quantisation (its extremes fall inside voxels), so a
    // window of k columns over one period is off by at most 2 (sqrt 2 - 1) / k.
    const double extremes = 2.0 * (std::sqrt(2.0) - 1.0) / (wavelength / res) + 1e-6;
    EXPECT_NEAR(r, quantised, extremes);
    EXPECT_GE(r, analytic - extremes);
    EXPECT_LE(r, analytic + 0.0899 + extremes);
  }
  std::cout << "sinusoid A=" << amplitude << " L=" << wavelength << " res=" << res << ": analytic " << analytic
            << ", quantisation model " << quantised << ", worst |R - model| " << worst_vs_quantised
            << ", worst R - analytic " << worst_vs_analytic << "\n";
}

TEST(ColumnState, CameraSurfaceObservedSonarUncertainNothingUnknown) {
  const double res = 0.1;
  const auto flat = [](double, double) { return 0.03; };
  const auto camera = surface_map(flat, 0.0, 0.0, 4.0, 4.0, res);
  const auto sonar = surface_map(flat, 0.0, 0.0, 4.0, 4.0, res, 1, 2.0, map::SensorModel::sonar());
  metrics::RugosityOptions o;
  o.area = Area{{0.0, 0.0}, {4.0, 4.0}};
  auto count = [](const metrics::Grid& g, metrics::ColumnState s) {
    std::size_t n = 0;
    for (double v : g.layer("state").values) n += (v == static_cast<double>(s));
    return n;
  };
  const metrics::Grid gc = metrics::rugosity_grid(camera, o);
  const metrics::Grid gs = metrics::rugosity_grid(sonar, o);
  // Camera rays from 2 m above carve the water just above every column.
  EXPECT_EQ(count(gc, metrics::ColumnState::observed), gc.lattice.size());
  // Higher up, the water above the columns at a tile's edge is crossed by no
  // ray (they slant outward from the tile centre): a 0.5 m clearance leaves a
  // ring two columns wide around each 2 m tile uncertain.
  metrics::RugosityOptions tall = o;
  tall.observed.clearance_m = 0.5;
  const metrics::Grid gt = metrics::rugosity_grid(camera, tall);
  EXPECT_EQ(count(gt, metrics::ColumnState::observed), 4u * 16u * 16u);
  EXPECT_EQ(count(gs, metrics::ColumnState::observed), 0u);
  EXPECT_EQ(count(gs, metrics::ColumnState::uncertain), gs.lattice.size());
  // Outside the map, in an area that overlaps it: unknown columns, no occupancy.
  o.area = Area{{3.0, 3.0}, {6.0, 6.0}};
  const metrics::Grid ge = metrics::rugosity_grid(camera, o);
  const std::size_t far = (ge.lattice.ny - 1) * ge.lattice.nx + ge.lattice.nx - 1;
  EXPECT_EQ(ge.layer("state").values[far], 0.0);
  EXPECT_TRUE(std::isnan(ge.layer("occupancy").values[far]));
  EXPECT_TRUE(std::isnan(ge.layer("rugosity").values[far]));
}

TEST(ColumnState, ObservedMeansSeenByTheCameraHoweverOftenTheSonarHit) {
  const double res = 0.1;
  const auto flat = [](double, double) { return 0.03; };
  metrics::RugosityOptions o;
  o.area = Area{{0.0, 0.0}, {4.0, 4.0}};
  auto observed = [](const metrics::Grid& g) {
    std::size_t n = 0;
    for (double v : g.layer("state").values) n += (v == static_cast<double>(metrics::ColumnState::observed));
    return n;
  };
  for (int scans : {1, 3, 10, 40}) {
    const auto sonar = surface_map(flat, 0.0, 0.0, 4.0, 4.0, res, scans, 2.0, map::SensorModel::sonar());
    const metrics::Grid g = metrics::rugosity_grid(sonar, o);
    EXPECT_EQ(observed(g), 0u) << scans << " sonar scans";
    // From three scans on, the sonar alone pushes the surface past observed_p:
    // only the provenance keeps those columns from reading as observed.
    if (scans >= 3) {
      double highest = 0.0;
      for (double p : g.layer("occupancy").values) highest = std::max(highest, p);
      EXPECT_GE(highest, o.observed.observed_p);
    }
  }
  // Then one camera view over the west half: exactly its footprint turns observed.
  auto fused = surface_map(flat, 0.0, 0.0, 4.0, 4.0, res, 10, 2.0, map::SensorModel::sonar());
  std::vector<Eigen::Vector3d> points;
  for (int j = 0; j < 40; ++j)
    for (int i = 0; i < 20; ++i) points.emplace_back((i + 0.5) * res, (j + 0.5) * res, 0.03);
  fused.insert_scan(points, Eigen::Vector3d(1.0, 2.0, 2.0), map::SensorModel::camera());
  const metrics::Grid g = metrics::rugosity_grid(fused, o);
  std::size_t west = 0, east = 0;
  const auto& state = g.layer("state").values;
  for (std::size_t j = 0; j < g.lattice.ny; ++j)
    for (std::size_t i = 0; i < g.lattice.nx; ++i)
      if (state[j * g.lattice.nx + i] == static_cast<double>(metrics::ColumnState::observed))
        (g.lattice.x_of(i) < 2.0 ? west : east) += 1;
  EXPECT_EQ(west, 20u * 40u);
  EXPECT_EQ(east, 0u);
}

TEST(FastRugosity, RefusesEmptyMapsAndAreasOutsideTheMap) {
  map::OccupancyMap empty(0.1);
  EXPECT_THROW(metrics::rugosity_grid(empty, {}), Error);
  const auto m = surface_map([](double, double) { return 0.03; }, 0.0, 0.0, 2.0, 2.0, 0.1);
  metrics::RugosityOptions o;
  o.area = Area{{10.0, 10.0}, {12.0, 12.0}};
  EXPECT_THROW(metrics::rugosity_grid(m, o), Error);
  o.area.reset();
  o.window_m = 0.0;
  EXPECT_THROW(metrics::rugosity_grid(m, o), UsageError);
}
