#pragma once
// The paper's site as a map, for the map-product benchmarks: terrain-make's
// analytic seafloor sampled once a column at its centre and inserted as
// camera scans from 3 m above each 5 m tile.
#include <auvsurvey/map/occupancy_map.hpp>
#include <auvsurvey/terrain/synthetic.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace auvsurvey::bench {

// The paper's site: 50 x 75 m of synthetic seafloor, seed 1.
inline terrain::SyntheticSurface paper_site(terrain::SeafloorKind kind = terrain::SeafloorKind::uneven) {
  terrain::SyntheticOptions so;
  so.kind = kind;
  so.width_m = 50.0;
  so.length_m = 75.0;
  so.seed = 1;
  return terrain::SyntheticSurface(so);
}

// With `noisy` set, four points a column at random places in it, their
// heights with the fast camera's depth error at 3 m (0.2 px: 17 mm), as a
// camera pass gives them, instead of one exact point at the centre.
inline map::OccupancyMap site_map(const terrain::SyntheticSurface& surface, double width, double length, double res,
                                  double tile = 5.0, bool noisy = false) {
  map::OccupancyMap m(res);
  const long per_tile = std::lround(tile / res);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> within(0.0, 1.0);
  std::normal_distribution<double> depth_error(0.0, 0.017);
  for (long ty = 0; ty < std::lround(length / tile); ++ty)
    for (long tx = 0; tx < std::lround(width / tile); ++tx) {
      std::vector<Eigen::Vector3d> cloud;
      double top = -1e9;
      for (long j = 0; j < per_tile; ++j)
        for (long i = 0; i < per_tile; ++i)
          for (int k = 0; k < (noisy ? 4 : 1); ++k) {
            const double fx = noisy ? within(rng) : 0.5, fy = noisy ? within(rng) : 0.5;
            const double x = (tx * per_tile + i + fx) * res, y = (ty * per_tile + j + fy) * res;
            cloud.emplace_back(x, y, surface.height(x, y) + (noisy ? depth_error(rng) : 0.0));
            top = std::max(top, cloud.back().z());
          }
      m.insert_scan(cloud, Eigen::Vector3d((tx + 0.5) * tile, (ty + 0.5) * tile, top + 3.0), map::SensorModel::camera());
    }
  return m;
}

}  // namespace auvsurvey::bench
