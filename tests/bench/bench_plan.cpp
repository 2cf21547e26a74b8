// One replanning step of plan-path's adaptive planners on the paper's site
// size (50 x 75 m at 0.1 m voxels, terrain-make's uneven seafloor), split
// into its parts (2D maps, frontiers, information gain, A*), against the
// vehicle's travel time over one update period (10 m at 0.5 m/s = 20 s):
//   prior:    a sonar prior of the whole site, nothing camera-observed yet
//             beyond a 6 x 5 m patch around the vehicle;
//   half:     the sonar prior, and the camera has surveyed x < 25 m but for
//             a 5 m gap, the vehicle at the frontier;
//   half-far: the same, the vehicle 30 m inside the surveyed half.
// The proposed method at gain stride 8 (the default; and 2, the paper's half
// resolution, for the prior, where it stays under a minute), and FB (no
// gain). Min / median / max of the runs; wall-clock seconds.
// The eager alternative, the gain of every view of the area (one every
// gain cell), is given as an estimate from the measured time a view (it
// would take minutes to run).
//
//   build/bench/bench_plan [runs]
#include <auvsurvey/planning/adaptive.hpp>
#include <auvsurvey/terrain/synthetic.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

using namespace auvsurvey;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// The surface sampled once a column, inserted tile by tile from `height`
// above each tile, over [x0, x1) x [y0, y1).
void add_site(map::OccupancyMap& m, const terrain::SyntheticSurface& surface, double x0, double y0, double x1,
              double y1, double tile, double height, const map::SensorModel& model) {
  const double res = m.resolution();
  for (double ty = y0; ty < y1 - 1e-9; ty += tile)
    for (double tx = x0; tx < x1 - 1e-9; tx += tile) {
      std::vector<Eigen::Vector3d> cloud;
      double top = -1e9;
      for (double y = ty + 0.5 * res; y < std::min(ty + tile, y1); y += res)
        for (double x = tx + 0.5 * res; x < std::min(tx + tile, x1); x += res) {
          cloud.emplace_back(x, y, surface.height(x, y));
          top = std::max(top, cloud.back().z());
        }
      m.insert_scan(cloud, Eigen::Vector3d(tx + 0.5 * tile, ty + 0.5 * tile, top + height), model);
    }
}

struct Stats {
  double min = 0, median = 0, max = 0;
};
Stats stats(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return {v.front(), v[v.size() / 2], v.back()};
}

void run(const char* name, const map::OccupancyMap& m, const planning::VehiclePose& pose, planning::Method method,
         int stride, int runs) {
  planning::AdaptiveOptions o;
  o.area = {0.0, 0.0, 50.0, 75.0};
  o.gain.stride = stride;
  std::vector<double> maps, frontiers, gain, astar, total;
  planning::ReplanStep step;
  for (int r = 0; r < runs; ++r) {
    const auto t0 = Clock::now();
    step = planning::replan(m, pose, method, o);
    total.push_back(seconds_since(t0));
    maps.push_back(step.timings.maps_s);
    frontiers.push_back(step.timings.frontiers_s);
    gain.push_back(step.timings.gain_s);
    astar.push_back(step.timings.astar_s);
  }
  const Stats t = stats(total), a = stats(maps), f = stats(frontiers), g = stats(gain), s = stats(astar);
  const double travel = 10.0 / 0.5;
  std::printf("%-8s %-8s stride %d: step %.3f / %.3f / %.3f s (%.2f %% of the 20 s travel); 2D maps %.3f, "
              "frontiers %.3f, gain %.3f (%zu cells, %zu views), A* %.4f s (%zu cells closed); %zu clusters, path %.1f m\n",
              name, planning::method_name(method), stride, t.min, t.median, t.max, 100.0 * t.median / travel,
              a.median, f.median, g.median, step.grid_path.gain_evaluations, step.views_cast, s.median,
              step.grid_path.expanded,
              step.clusters.size(),
              step.grid_path.length_m);
  if (step.views_cast > 0) {
    // The eager alternative: every view of the area's gain lattice.
    const auto views = static_cast<std::size_t>(std::ceil(50.0 / o.gain_cell) * std::ceil(75.0 / o.gain_cell));
    const double per_view = g.median / static_cast<double>(step.views_cast);
    std::printf("%-8s %-8s stride %d: the eager gain map (all %zu views, one every %g m) would take about %.0f s "
                "(%.4f s a view), %.0f x the %zu views the lazy search cast\n",
                name, planning::method_name(method), stride, views, o.gain_cell, per_view * static_cast<double>(views),
                per_view, static_cast<double>(views) / static_cast<double>(step.views_cast), step.views_cast);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 3;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // a line at a time: the runs take minutes
  terrain::SyntheticOptions so;
  so.kind = terrain::SeafloorKind::uneven;
  so.width_m = 50.0;
  so.length_m = 75.0;
  so.seed = 1;
  const terrain::SyntheticSurface surface(so);

  // The sonar prior over the whole site, and camera scans over the boxes.
  auto build = [&](const std::vector<std::array<double, 4>>& camera) {
    const auto t0 = Clock::now();
    map::OccupancyMap m(0.1);
    add_site(m, surface, 0.0, 0.0, 50.0, 75.0, 10.0, 10.0, map::SensorModel::sonar());
    std::printf("map: 50 x 75 m at 0.1 m, sonar prior + camera over");
    for (const auto& b : camera) {
      add_site(m, surface, b[0], b[1], b[2], b[3], 2.0, 3.0, map::SensorModel::camera());
      std::printf(" [%g, %g) x [%g, %g)", b[0], b[2], b[1], b[3]);
    }
    std::printf(": %zu leaves, built in %.1f s\n", m.leaf_count(), seconds_since(t0));
    return m;
  };
  {
    // The start of the camera pass over a prior: a 6 x 5 m patch seen.
    const map::OccupancyMap m = build({{22.0, 35.0, 28.0, 40.0}});
    const planning::VehiclePose pose{25.0, 37.5, 0.0};
    for (int stride : {8, 2}) run("prior", m, pose, planning::Method::proposed, stride, runs);
    run("prior", m, pose, planning::Method::fb, 8, runs);
  }
  {
    // Half surveyed (x < 25), but for a 5 m gap at y in [35, 40): two
    // frontier clusters, from the vehicle at their edge and from far inside
    // the surveyed half (the A* crosses 30 m of observed ground).
    const map::OccupancyMap m = build({{0.0, 0.0, 25.0, 35.0}, {0.0, 40.0, 25.0, 75.0}});
    const planning::VehiclePose edge{24.0, 20.0, 0.0}, far{5.0, 5.0, 0.0};
    run("half", m, edge, planning::Method::proposed, 8, runs);
    run("half", m, edge, planning::Method::fb, 8, runs);
    run("half-far", m, far, planning::Method::proposed, 8, runs);
    run("half-far", m, far, planning::Method::fb, 8, runs);
  }
  return 0;
}
