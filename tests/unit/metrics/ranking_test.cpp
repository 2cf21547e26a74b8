// Fast rugosity must rank places as true surface rugosity does (the paper's
// claim). An analytic seafloor whose roughness varies smoothly over metres:
// the true rugosity of each window is the area of a fine triangulation of the
// surface over the window divided by the window's area.
#include <auvsurvey/metrics/rugosity.hpp>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "synthetic.hpp"

using namespace auvsurvey;

namespace {

double amplitude(double x, double y) {
  return 0.01 + 0.05 * (1.0 + std::sin(2.0 * M_PI * x / 9.0 + 0.3)) * (1.0 + std::cos(2.0 * M_PI * y / 13.0 + 1.1)) / 2.0;
}
double seafloor(double x, double y) {
  const double relief = std::sin(2.0 * M_PI * x / 0.7) * std::sin(2.0 * M_PI * y / 0.9) +
                        0.5 * std::sin(2.0 * M_PI * x / 0.31 + 1.0) * std::cos(2.0 * M_PI * y / 0.43);
  return 0.5 + amplitude(x, y) * relief;
}

// Surface area of each h x h quad of the seafloor over [0, size)^2, two triangles a quad.
struct QuadAreas {
  double h;
  int n;
  std::vector<double> area;
  QuadAreas(double size, double h_) : h(h_), n(static_cast<int>(std::lround(size / h_))) {
    std::vector<double> z(static_cast<std::size_t>(n + 1) * (n + 1));
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) z[static_cast<std::size_t>(j) * (n + 1) + i] = seafloor(i * h, j * h);
    area.resize(static_cast<std::size_t>(n) * n);
    auto p = [&](int i, int j) { return Eigen::Vector3d(i * h, j * h, z[static_cast<std::size_t>(j) * (n + 1) + i]); };
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d a = p(i, j), b = p(i + 1, j), c = p(i, j + 1), d = p(i + 1, j + 1);
        area[static_cast<std::size_t>(j) * n + i] = 0.5 * ((b - a).cross(d - a).norm() + (d - a).cross(c - a).norm());
      }
  }
  double rugosity(double x0, double y0, double w) const {
    const int i0 = static_cast<int>(std::lround(x0 / h)), j0 = static_cast<int>(std::lround(y0 / h));
    const int k = static_cast<int>(std::lround(w / h));
    double sum = 0.0;
    for (int j = j0; j < j0 + k; ++j)
      for (int i = i0; i < i0 + k; ++i) sum += area[static_cast<std::size_t>(j) * n + i];
    return sum / (w * w);
  }
};

std::vector<double> ranks(const std::vector<double>& v) {
  std::vector<std::size_t> order(v.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return v[a] < v[b]; });
  std::vector<double> r(v.size());
  for (std::size_t k = 0; k < order.size();) {
    std::size_t e = k;
    while (e + 1 < order.size() && v[order[e + 1]] == v[order[k]]) ++e;
    for (std::size_t t = k; t <= e; ++t) r[order[t]] = 0.5 * (k + e);  // ties share their mean rank
    k = e + 1;
  }
  return r;
}

double spearman(const std::vector<double>& a, const std::vector<double>& b) {
  const std::vector<double> ra = ranks(a), rb = ranks(b);
  const double ma = std::accumulate(ra.begin(), ra.end(), 0.0) / ra.size();
  const double mb = std::accumulate(rb.begin(), rb.end(), 0.0) / rb.size();
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t k = 0; k < ra.size(); ++k) {
    sab += (ra[k] - ma) * (rb[k] - mb);
    saa += (ra[k] - ma) * (ra[k] - ma);
    sbb += (rb[k] - mb) * (rb[k] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

}  // namespace

TEST(FastRugosity, RanksWindowsLikeTrueSurfaceRugosity) {
  const double size = 16.0, res = 0.05;
  const auto m = test::surface_map(seafloor, 0.0, 0.0, size, size, res);
  const QuadAreas quads(size, 0.01);
  // Measured: 0.77, 0.89 and 0.99. Small windows rank worse: neighbouring
  // 1 m windows differ little in true rugosity, and a window holds a
  // fraction of a relief period whose phase and voxel quantisation move it.
  const std::vector<std::pair<double, double>> windows = {{1.0, 0.7}, {2.0, 0.85}, {4.0, 0.95}};
  // The sub-voxel top surface must rank at least as well.
  for (const auto top : {metrics::TopSurface::voxel, metrics::TopSurface::subvoxel})
    for (const auto& [w, least] : windows) {
      metrics::RugosityOptions o;
      o.cell = w;
      o.window_m = w;
      o.top = top;
      o.area = Area{{0.0, 0.0}, {size, size}};
      const metrics::Grid g = metrics::rugosity_grid(m, o);
      std::vector<double> fast = g.layer("rugosity").values, truth;
      for (std::size_t j = 0; j < g.lattice.ny; ++j)
        for (std::size_t i = 0; i < g.lattice.nx; ++i) truth.push_back(quads.rugosity(i * w, j * w, w));
      const double rho = spearman(fast, truth);
      std::cout << (top == metrics::TopSurface::voxel ? "voxel" : "subvoxel") << " window " << w << " m: "
                << fast.size() << " windows, Spearman " << rho << "\n";
      EXPECT_GT(rho, least) << "window " << w;
    }
}
