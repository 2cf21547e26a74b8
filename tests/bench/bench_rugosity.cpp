// oct-rugosity's library call on a 50 x 75 m map at 0.1 m (the paper's site
// size), built by inserting a synthetic uneven seafloor (terrain-make's
// surface) as camera scans; and how well fast rugosity ranks windows against
// the Friedman rugosity of the same surface's DEM (terrain::dem_rugosity),
// with the paper's voxel top surface and the sub-voxel one, on the uneven and
// the even terrain, over all windows, sand windows and reef windows; "exact
// heights" is the ceiling (the formula on the true heights at the column
// centres), "subv-4pn" the sub-voxel surface of a map of four noisy points a
// column (17 mm, the fast camera's depth error at 3 m), and "mean-4pn" the
// formula on the mean of four such points a column (drawn as the noisy map's
// are, not the same draws), the ceiling of any top surface built from them.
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
#include <random>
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

// The 2 cm DEM of the surface over the site, the truth's source.
io::Raster surface_dem(const terrain::SyntheticSurface& surface, double width, double length, double dem_res) {
  io::Raster dem;
  dem.cols = static_cast<std::size_t>(std::lround(width / dem_res));
  dem.rows = static_cast<std::size_t>(std::lround(length / dem_res));
  dem.x_min = 0.0;
  dem.y_max = length;
  dem.dx = dem.dy = dem_res;
  dem.band_names = {"height_m"};
  dem.bands.assign(1, std::vector<float>(dem.cols * dem.rows));
  terrain::for_each_row(dem.rows, [&](std::size_t r) {
    for (std::size_t c = 0; c < dem.cols; ++c)
      dem.bands[0][r * dem.cols + c] = static_cast<float>(surface.height(dem.x_of(c), dem.y_of(r)));
  }, {}, "DEM");
  return dem;
}

// Mean reef weight of a window, from a 5 x 5 sample.
double window_reef_weight(const terrain::SyntheticSurface& surface, double x, double y, double w) {
  double sum = 0.0;
  for (int j = 0; j < 5; ++j)
    for (int i = 0; i < 5; ++i) sum += surface.reef_weight(x + (i - 2) * w / 5.0, y + (j - 2) * w / 5.0);
  return sum / 25.0;
}

}  // namespace

int main(int argc, char** argv) {
  const int repetitions = argc > 1 ? std::max(1, std::atoi(argv[1])) : 3;
  for (const auto kind : {terrain::SeafloorKind::uneven, terrain::SeafloorKind::even}) {
  terrain::SyntheticOptions so;
  so.kind = kind;
  so.width_m = 50.0;
  so.length_m = 75.0;
  so.seed = 1;
  const terrain::SyntheticSurface surface(so);
  const double res = 0.1, tile = 5.0;
  std::printf("== terrain-make --kind %s, %.0f x %.0f m, seed 1\n", terrain::to_string(kind).c_str(), so.width_m,
              so.length_m);

  // One point a column at its centre, scans from 3 m above each 5 m tile.
  auto t0 = Clock::now();
  const map::OccupancyMap m = bench::site_map(surface, so.width_m, so.length_m, res, tile);
  const std::size_t points = static_cast<std::size_t>(std::lround(so.width_m / res) * std::lround(so.length_m / res));
  std::printf("map: %.0f x %.0f m at %.2f m, %zu points, %zu leaves, built in %.1f s\n", so.width_m, so.length_m, res,
              points, m.leaf_count(), seconds_since(t0));

  const Area area{{0.0, 0.0}, {so.width_m, so.length_m}};
  if (kind == terrain::SeafloorKind::uneven) {
    const double t_columns =
        median_seconds(repetitions, [&] { volatile auto n = m.columns(area.min, area.max).cells.size(); (void)n; });
    std::printf("%-48s %8.3f s\n", "baseline OccupancyMap::columns()", t_columns);
    for (const auto top : {metrics::TopSurface::voxel, metrics::TopSurface::subvoxel})
      for (double w : {1.0, 2.0, 4.0}) {
        metrics::RugosityOptions o;
        o.area = area;
        o.window_m = w;
        o.top = top;
        const double t = median_seconds(repetitions, [&] { metrics::rugosity_grid(m, o); });
        std::printf("rugosity_grid --top %-8s 0.1 m cells, %.0f m window %8.3f s  (%.2f x baseline)\n",
                    top == metrics::TopSurface::voxel ? "voxel" : "subvoxel", w, t, t / t_columns);
      }
  }

  // Ranking: fast rugosity (one cell a window) against the Friedman rugosity
  // of a 2 cm DEM of the same surface, window by window; over all windows,
  // sand windows (mean reef weight under 0.05) and reef windows (over 0.3).
  t0 = Clock::now();
  const io::Raster dem = surface_dem(surface, so.width_m, so.length_m, 0.02);
  std::printf("DEM %zu x %zu at 0.02 m in %.1f s\n", dem.cols, dem.rows, seconds_since(t0));
  // The ceiling of any top surface on this lattice: the paper's formula on
  // the exact heights at the column centres (what the map's points were).
  const std::size_t cnx = static_cast<std::size_t>(std::lround(so.width_m / res));
  const std::size_t cny = static_cast<std::size_t>(std::lround(so.length_m / res));
  // The paper's formula on heights at the column centres, per column.
  auto formula_on = [&](const std::vector<double>& z) {
    std::vector<double> r(cnx * cny, NAN);
    for (std::size_t j = 0; j + 1 < cny; ++j)
      for (std::size_t i = 0; i + 1 < cnx; ++i) {
        const double here = z[j * cnx + i];
        const double gu = (z[j * cnx + i + 1] - here) / res, gv = (z[(j + 1) * cnx + i] - here) / res;
        r[j * cnx + i] = std::sqrt(1.0 + gu * gu + gv * gv);
      }
    return r;
  };
  std::vector<double> exact_z(cnx * cny), mean_z(cnx * cny);
  {
    // The mean of four noisy points a column, drawn as the noisy map's are:
    // the ceiling of any estimator of a column's height from its own hits.
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> within(0.0, 1.0);
    std::normal_distribution<double> depth_error(0.0, 0.017);
    for (std::size_t j = 0; j < cny; ++j)
      for (std::size_t i = 0; i < cnx; ++i) {
        exact_z[j * cnx + i] = surface.height((i + 0.5) * res, (j + 0.5) * res);
        double sum = 0.0;
        for (int k = 0; k < 4; ++k) {
          const double x = (i + within(rng)) * res, y = (j + within(rng)) * res;
          sum += surface.height(x, y) + depth_error(rng);
        }
        mean_z[j * cnx + i] = sum / 4.0;
      }
  }
  const std::vector<double> exact_r = formula_on(exact_z), mean_r = formula_on(mean_z);
  // The same site as a camera pass sees it: four noisy points a column.
  const map::OccupancyMap noisy = bench::site_map(surface, so.width_m, so.length_m, res, tile, true);
  for (double w : {1.0, 2.0, 4.0}) {
    const io::Raster truth = terrain::dem_rugosity(dem, w);
    for (const auto* column_r : {&exact_r, &mean_r}) {
      std::vector<float> fast[3], reference[3];
      const long n = std::lround(w / res);
      for (long wj = 0; wj < std::lround(so.length_m / w); ++wj)
        for (long wi = 0; wi < std::lround(so.width_m / w); ++wi) {
          double sum = 0.0;
          int count = 0;
          // The site's last row of 2 m windows (and of 4 m) runs past its
          // 75 m edge: only the columns inside count.
          for (long j = wj * n; j < std::min<long>((wj + 1) * n, static_cast<long>(cny)); ++j)
            for (long i = wi * n; i < std::min<long>((wi + 1) * n, static_cast<long>(cnx)); ++i)
              if (std::isfinite((*column_r)[j * cnx + i])) sum += (*column_r)[j * cnx + i], ++count;
          const double x = (wi + 0.5) * w, y = (wj + 0.5) * w;
          const auto col = static_cast<std::size_t>(std::floor((x - truth.x_min) / truth.dx));
          const auto row = static_cast<std::size_t>(std::floor((truth.y_max - y) / truth.dy));
          if (col >= truth.cols || row >= truth.rows || count == 0) continue;
          const float f = static_cast<float>(sum / count), t = truth.bands[0][row * truth.cols + col];
          const double weight = window_reef_weight(surface, x, y, w);
          fast[0].push_back(f), reference[0].push_back(t);
          if (weight < 0.05) fast[1].push_back(f), reference[1].push_back(t);
          if (weight > 0.3) fast[2].push_back(f), reference[2].push_back(t);
        }
      auto rho = [&](int k) { return fast[k].size() > 2 ? terrain::rank_correlation(fast[k], reference[k]) : NAN; };
      std::printf("%-8s %-14s window %.0f m: Spearman all %.3f (%zu), sand %.3f (%zu), reef %.3f (%zu)\n",
                  column_r == &exact_r ? "exact" : "mean-4pn", "heights", w, rho(0), fast[0].size(), rho(1),
                  fast[1].size(), rho(2), fast[2].size());
    }
    for (const int variant : {0, 1, 2}) {
      // voxel and subvoxel on the exact map, subvoxel on the noisy one.
      const auto top = variant == 0 ? metrics::TopSurface::voxel : metrics::TopSurface::subvoxel;
      metrics::RugosityOptions o;
      o.area = area;
      o.cell = w;
      o.window_m = w;
      o.top = top;
      const metrics::Grid g = metrics::rugosity_grid(variant == 2 ? noisy : m, o);
      // rugosity: the paper's (over the horizontal); rugosity_plane: over the
      // window's best-fit plane, as the Friedman reference is.
      for (const char* layer_name : {"rugosity", "rugosity_plane"}) {
        std::vector<float> fast[3], reference[3];  // all, sand, reef
        for (std::size_t j = 0; j < g.lattice.ny; ++j)
          for (std::size_t i = 0; i < g.lattice.nx; ++i) {
            const double x = g.lattice.x_of(i), y = g.lattice.y_of(j);
            const auto col = static_cast<std::size_t>(std::floor((x - truth.x_min) / truth.dx));
            const auto row = static_cast<std::size_t>(std::floor((truth.y_max - y) / truth.dy));
            if (col >= truth.cols || row >= truth.rows) continue;
            const float f = static_cast<float>(g.layer(layer_name).values[j * g.lattice.nx + i]);
            const float t = truth.bands[0][row * truth.cols + col];
            const double weight = window_reef_weight(surface, x, y, w);
            fast[0].push_back(f), reference[0].push_back(t);
            if (weight < 0.05) fast[1].push_back(f), reference[1].push_back(t);
            if (weight > 0.3) fast[2].push_back(f), reference[2].push_back(t);
          }
        const terrain::Summary s = terrain::summarise(reference[0]);
        auto rho = [&](int k) { return fast[k].size() > 2 ? terrain::rank_correlation(fast[k], reference[k]) : NAN; };
        std::printf(
            "%-8s %-14s window %.0f m: true %.3f..%.3f (median %.3f); Spearman all %.3f (%zu), sand %.3f (%zu), "
            "reef %.3f (%zu)\n",
            variant == 0 ? "voxel" : variant == 1 ? "subvoxel" : "subv-4pn", layer_name, w, s.min, s.max, s.median, rho(0),
            fast[0].size(), rho(1), fast[1].size(), rho(2), fast[2].size());
      }
    }
  }
  }
  return 0;
}
