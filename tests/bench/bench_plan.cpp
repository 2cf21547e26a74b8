// One replanning step of plan-path's adaptive planners on the paper's site
// size (50 x 75 m at 0.1 m voxels, terrain-make's uneven seafloor), split
// into its parts (2D maps, information gain, A*), against the vehicle's
// travel time over one update period (10 m at 0.5 m/s = 20 s):
//   prior:    a sonar prior of the whole site, nothing camera-observed yet
//             beyond a 6 x 5 m patch around the vehicle;
//   half:     the sonar prior, and the camera has surveyed x < 25 m but for
//             a 5 m gap, the vehicle at the frontier;
//   half-far: the same, the vehicle 30 m inside the surveyed half.
// Side by side in one run, for the proposed method (and FB, which needs no
// gain): the step as it was (exact ray-cast gain at stride 8, the 2D maps
// read afresh), the footprint gain read afresh (plan-path's step), and the
// footprint gain with a ReplanCache kept across steps after each next 10 m
// of camera views (survey's step). The old 2D maps (one rugosity_grid over
// the whole area, before they were read by tiles) are timed beside them.
// Min / median / max of the runs; wall-clock seconds.
//
//   build/bench/bench_plan [runs]
#include <auvsurvey/metrics/rugosity.hpp>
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

#include "synthetic_site.hpp"
#include "timing.hpp"

using namespace auvsurvey;
using bench::Clock;
using bench::seconds_since;

namespace {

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

struct Timed {
  std::vector<double> total, maps, gain, astar;
  planning::ReplanStep step;
  void add(const planning::ReplanStep& s, double t) {
    total.push_back(t);
    maps.push_back(s.timings.maps_s);
    gain.push_back(s.timings.gain_s);
    astar.push_back(s.timings.astar_s);
    step = s;
  }
};

void print(const char* name, const char* method, const char* how, const Timed& t, double baseline_median) {
  const Stats a = stats(t.total), m = stats(t.maps), g = stats(t.gain), s = stats(t.astar);
  std::printf("%-8s %-8s %-26s step %.3f / %.3f / %.3f s (%5.2f %% of the 20 s travel; %6.1fx faster than exact)"
              "  2D maps %.3f, gain %.3f (%zu cells, %zu views cast), A* %.4f; path %.1f m\n",
              name, method, how, a.min, a.median, a.max, 100.0 * a.median / 20.0, baseline_median / a.median, m.median,
              g.median, t.step.grid_path.gain_evaluations, t.step.views_cast, s.median, t.step.grid_path.length_m);
}

planning::AdaptiveOptions bench_options(metrics::GainMethod gain) {
  planning::AdaptiveOptions o;
  o.area = {{0.0, 0.0}, {50.0, 75.0}};
  o.gain.method = gain;
  return o;
}

// One scenario: the step as it was (exact gain, every map read afresh), the
// footprint gain afresh (plan-path's step), and the footprint gain with a
// ReplanCache after one update period of camera views (survey's step): each
// run inserts the next 10 m of a lane of views near the vehicle.
void run(const char* name, map::OccupancyMap& m, const planning::VehiclePose& pose, planning::Method method, int runs,
         const terrain::SyntheticSurface& surface, double lane_x) {
  Timed exact, fresh, cached;
  for (int r = 0; r < runs; ++r) {
    auto t0 = Clock::now();
    planning::ReplanStep s = planning::replan(m, pose, method, bench_options(metrics::GainMethod::exact));
    exact.add(s, seconds_since(t0));
    t0 = Clock::now();
    s = planning::replan(m, pose, method, bench_options(metrics::GainMethod::footprint));
    fresh.add(s, seconds_since(t0));
  }
  // The old 2D maps, one rugosity_grid over the whole area.
  std::vector<double> whole;
  for (int r = 0; r < runs; ++r) {
    metrics::RugosityOptions ro;
    ro.cell = 0.5;
    ro.area = Area{{0.0, 0.0}, {50.0, 75.0}};
    ro.window_m = 2.0;
    const auto t0 = Clock::now();
    (void)metrics::rugosity_grid(m, ro);
    whole.push_back(seconds_since(t0));
  }
  planning::ReplanCache cache;
  std::vector<double> sync;
  const planning::AdaptiveOptions o = bench_options(metrics::GainMethod::footprint);
  planning::replan(m, pose, method, o, cache);  // the step before
  const auto before = cache.stats();
  for (int r = 0; r < runs; ++r) {
    // 10 m of lane: 2 m x 3 m camera patches, 2 m apart.
    const double y0 = 10.0 * r;
    for (double y = y0; y < y0 + 10.0 - 1e-9; y += 2.0)
      add_site(m, surface, lane_x, y, lane_x + 3.0, y + 2.0, 2.0, 3.0, map::SensorModel::camera());
    // The insertion's own work (the map writes its blocks into the octree on
    // the first read) is not the step's. The step pays for the map's bounds,
    // which OctoMap finds by visiting every leaf after a change.
    auto t0 = Clock::now();
    (void)m.probability(Eigen::Vector3d(lane_x, y0, 0.0));
    sync.push_back(seconds_since(t0));
    t0 = Clock::now();
    const planning::ReplanStep s = planning::replan(m, pose, method, o, cache);
    cached.add(s, seconds_since(t0));
  }
  const double base = stats(exact.total).median;
  const Stats w = stats(whole);
  print(name, planning::method_name(method), "exact, afresh (before)", exact, base);
  std::printf("%-8s %-8s %-26s 2D maps as one rugosity_grid (before tiling): %.3f / %.3f / %.3f s\n", name,
              planning::method_name(method), "", w.min, w.median, w.max);
  print(name, planning::method_name(method), "footprint, afresh", fresh, base);
  print(name, planning::method_name(method), "footprint, cache, +10 m", cached, base);
  const Stats sy = stats(sync);
  std::printf("%-8s %-8s %-26s before it (the insertion's, not in the step): map sync %.3f / %.3f / %.3f s\n", name,
              planning::method_name(method), "", sy.min, sy.median, sy.max);
  const auto& st = cache.stats();
  std::printf("%-8s %-8s %-26s tiles read again %.1f of %zu a step, gain maps %zu\n", name,
              planning::method_name(method), "", double(st.tiles_computed - before.tiles_computed) / runs,
              (st.tiles_computed + st.tiles_reused - before.tiles_computed - before.tiles_reused) / runs,
              st.gain_maps - before.gain_maps);
}

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 3;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // a line at a time: the runs take minutes
  const terrain::SyntheticSurface surface = bench::paper_site();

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
    map::OccupancyMap m = build({{22.0, 35.0, 28.0, 40.0}});
    const planning::VehiclePose pose{25.0, 37.5, 0.0};
    run("prior", m, pose, planning::Method::proposed, runs, surface, 30.0);
  }
  for (planning::Method method : {planning::Method::proposed, planning::Method::fb}) {
    // Half surveyed (x < 25), but for a 5 m gap at y in [35, 40): two
    // frontier clusters, from the vehicle at their edge and from far inside
    // the surveyed half (the A* crosses 30 m of observed ground).
    map::OccupancyMap m = build({{0.0, 0.0, 25.0, 35.0}, {0.0, 40.0, 25.0, 75.0}});
    run("half", m, {24.0, 20.0, 0.0}, method, runs, surface, 25.0);
    map::OccupancyMap m2 = build({{0.0, 0.0, 25.0, 35.0}, {0.0, 40.0, 25.0, 75.0}});
    run("half-far", m2, {5.0, 5.0, 0.0}, method, runs, surface, 25.0);
  }
  return 0;
}
