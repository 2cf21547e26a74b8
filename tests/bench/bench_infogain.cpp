// oct-infogain's library calls on a 50 x 75 m map at 0.1 m (the paper's site
// size, a synthetic uneven seafloor inserted as camera scans): seconds a view
// and rays a second for the paper's camera (1024 x 768, 60 degrees) at 3 m,
// at strides 1, 2, 4 and 8, against stride 1 as the baseline; and the whole
// gain map of the site at one view every 5 m. One thread, median of views.
//
//   build-metrics/bench/bench_infogain [views-per-stride]
#include <auvsurvey/metrics/infogain.hpp>
#include <auvsurvey/terrain/synthetic.hpp>

#include "synthetic_site.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

using namespace auvsurvey;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

map::OccupancyMap uneven_site(double width, double length, double res) {
  terrain::SyntheticOptions so;
  so.kind = terrain::SeafloorKind::uneven;
  so.width_m = width;
  so.length_m = length;
  so.seed = 1;
  return bench::site_map(terrain::SyntheticSurface(so), width, length, res);
}

}  // namespace

int main(int argc, char** argv) {
  const int views_per_stride = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
  auto t0 = Clock::now();
  const map::OccupancyMap m = uneven_site(50.0, 75.0, 0.1);
  std::printf("map: 50 x 75 m at 0.1 m, %zu leaves, built in %.1f s\n", m.leaf_count(), seconds_since(t0));

  metrics::InfoGainOptions o;  // the paper's camera at 3 m
  std::vector<Eigen::Vector3d> positions;
  for (int k = 0; k < views_per_stride; ++k) {
    const double x = 5.0 + 40.0 * (k + 0.5) / views_per_stride, y = 7.5 + 60.0 * (k + 0.5) / views_per_stride;
    positions.emplace_back(x, y, *metrics::local_surface_z(m, x, y, o.surface_radius) + o.altitude);
  }
  double baseline = 0.0;
  std::printf("%6s %8s %12s %12s %10s\n", "stride", "rays", "s/view", "rays/s", "vs stride 1");
  for (int stride : {1, 2, 4, 8}) {
    const auto rays = metrics::view_rays(o.camera, stride);
    std::vector<double> times;
    for (const auto& p : positions) {
      t0 = Clock::now();
      volatile double g = metrics::view_gain(m, downward_camera_pose(p, 0.0), rays, o.max_range).gain_nats;
      (void)g;
      times.push_back(seconds_since(t0));
    }
    std::sort(times.begin(), times.end());
    const double t = times[times.size() / 2];
    if (stride == 1) baseline = t;
    std::printf("%6d %8zu %12.4f %12.0f %10.3f\n", stride, rays.size(), t, rays.size() / t, t / baseline);
  }

  o.stride = 2;
  t0 = Clock::now();
  const metrics::Grid g = metrics::infogain_grid(m, metrics::Area{{0.0, 0.0}, {50.0, 75.0}}, 5.0, o);
  const double t = seconds_since(t0);
  std::printf("gain map, one view every 5 m (%zu views), stride 2: %.1f s, %.3f s a view\n", g.lattice.size(), t,
              t / g.lattice.size());
  return 0;
}
