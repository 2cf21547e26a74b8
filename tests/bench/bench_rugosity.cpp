// oct-rugosity's library call on a 50 x 75 m map at 0.1 m (the paper's site
// size), built by inserting a synthetic uneven seafloor (terrain-make's
// surface) as camera scans; and how well fast rugosity ranks windows against
// the Friedman rugosity of the same surface's DEM (terrain::dem_rugosity).
//
// Baseline: OccupancyMap::columns() over the same area, the octree read that
// every 2D product needs; the ratio is what rugosity and the column states
// add on top. Timing main (one thread), several repetitions, the median.
//
//   build-metrics/bench/bench_rugosity [repetitions]
#include <auvsurvey/metrics/rugosity.hpp>
#include <auvsurvey/terrain/grid.hpp>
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

template <class F>
double median_seconds(int repetitions, F&& f) {
  std::vector<double> t;
  for (int r = 0; r < repetitions; ++r) {
    const auto t0 = Clock::now();
    f();
    t.push_back(seconds_since(t0));
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const int repetitions = argc > 1 ? std::max(1, std::atoi(argv[1])) : 3;
  terrain::SyntheticOptions so;
  so.kind = terrain::SeafloorKind::uneven;
  so.width_m = 50.0;
  so.length_m = 75.0;
  so.seed = 1;
  const terrain::SyntheticSurface surface(so);
  const double res = 0.1, tile = 5.0;

  // One point a column at its centre, scans from 3 m above each 5 m tile.
  auto t0 = Clock::now();
  const map::OccupancyMap m = bench::site_map(surface, so.width_m, so.length_m, res, tile);
  const std::size_t points = static_cast<std::size_t>(std::lround(so.width_m / res) * std::lround(so.length_m / res));
  std::printf("map: %.0f x %.0f m at %.2f m, %zu points, %zu leaves, built in %.1f s\n", so.width_m, so.length_m, res,
              points, m.leaf_count(), seconds_since(t0));

  const metrics::Area area{{0.0, 0.0}, {so.width_m, so.length_m}};
  const double t_columns =
      median_seconds(repetitions, [&] { volatile auto n = m.columns(area.min, area.max).cells.size(); (void)n; });
  std::printf("%-44s %8.3f s\n", "baseline OccupancyMap::columns()", t_columns);
  for (double w : {1.0, 2.0, 4.0}) {
    metrics::RugosityOptions o;
    o.area = area;
    o.window_m = w;
    const double t = median_seconds(repetitions, [&] { metrics::rugosity_grid(m, o); });
    std::printf("rugosity_grid, 0.1 m cells, %.0f m window %14.3f s  (%.2f x baseline)\n", w, t, t / t_columns);
  }

  // Ranking: fast rugosity (one cell a window) against the Friedman rugosity
  // of a 2 cm DEM of the same surface, window by window.
  t0 = Clock::now();
  io::Raster dem;
  const double dem_res = 0.02;
  dem.cols = static_cast<std::size_t>(std::lround(so.width_m / dem_res));
  dem.rows = static_cast<std::size_t>(std::lround(so.length_m / dem_res));
  dem.x_min = 0.0;
  dem.y_max = so.length_m;
  dem.dx = dem.dy = dem_res;
  dem.band_names = {"height_m"};
  dem.bands.assign(1, std::vector<float>(dem.cols * dem.rows));
  for (std::size_t r = 0; r < dem.rows; ++r)
    for (std::size_t c = 0; c < dem.cols; ++c)
      dem.bands[0][r * dem.cols + c] = static_cast<float>(surface.height(dem.x_of(c), dem.y_of(r)));
  std::printf("DEM %zu x %zu at %.2f m in %.1f s\n", dem.cols, dem.rows, dem_res, seconds_since(t0));
  for (double w : {1.0, 2.0, 4.0}) {
    const io::Raster truth = terrain::dem_rugosity(dem, w);
    metrics::RugosityOptions o;
    o.area = area;
    o.cell = w;
    o.window_m = w;
    const metrics::Grid g = metrics::rugosity_grid(m, o);
    // rugosity: the paper's (over the horizontal); rugosity_plane: over the
    // window's best-fit plane, as the Friedman reference is.
    for (const char* layer_name : {"rugosity", "rugosity_plane"}) {
    std::vector<float> fast, reference;
    for (std::size_t j = 0; j < g.lattice.ny; ++j)
      for (std::size_t i = 0; i < g.lattice.nx; ++i) {
        const double x = g.lattice.x_of(i), y = g.lattice.y_of(j);
        const auto col = static_cast<std::size_t>(std::floor((x - truth.x_min) / truth.dx));
        const auto row = static_cast<std::size_t>(std::floor((truth.y_max - y) / truth.dy));
        if (col >= truth.cols || row >= truth.rows) continue;
        fast.push_back(static_cast<float>(g.layer(layer_name).values[j * g.lattice.nx + i]));
        reference.push_back(truth.bands[0][row * truth.cols + col]);
      }
    const terrain::Summary s = terrain::summarise(reference);
    // Most of the site is rippled sand whose centimetre relief no 0.1 m
    // voxel resolves: ranks among sand windows are noise on both sides. So
    // also: ranks among reef windows (true rugosity >= 1.05), and how many of
    // the roughest tenth by truth fast rugosity puts in its roughest tenth.
    std::vector<float> fast_reef, reference_reef;
    for (std::size_t k = 0; k < fast.size(); ++k)
      if (reference[k] >= 1.05f) fast_reef.push_back(fast[k]), reference_reef.push_back(reference[k]);
    auto top_tenth = [](std::vector<float> v) {
      std::sort(v.begin(), v.end());
      return v[v.size() * 9 / 10];
    };
    const float fast_cut = top_tenth(fast), reference_cut = top_tenth(reference);
    std::size_t in_both = 0, in_reference = 0;
    for (std::size_t k = 0; k < fast.size(); ++k)
      if (reference[k] >= reference_cut) ++in_reference, in_both += (fast[k] >= fast_cut);
    std::printf(
        "%-14s window %.0f m: %zu windows, true rugosity %.3f..%.3f (median %.3f): Spearman %.3f; reef windows (%zu): "
        "Spearman %.3f; roughest tenth found %.0f %%\n",
        layer_name, w, fast.size(), s.min, s.max, s.median, terrain::rank_correlation(fast, reference), fast_reef.size(),
        fast_reef.size() > 2 ? terrain::rank_correlation(fast_reef, reference_reef) : NAN,
        100.0 * in_both / std::max<std::size_t>(1, in_reference));
    }
  }
  return 0;
}
