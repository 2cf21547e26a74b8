#pragma once
// The paper's site as a map, for the map-product benchmarks: terrain-make's
// analytic seafloor sampled once a column at its centre and inserted as
// camera scans from 3 m above each 5 m tile.
#include <auvsurvey/map/occupancy_map.hpp>
#include <auvsurvey/terrain/synthetic.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

namespace auvsurvey::bench {

inline map::OccupancyMap site_map(const terrain::SyntheticSurface& surface, double width, double length, double res,
                                  double tile = 5.0) {
  map::OccupancyMap m(res);
  const long per_tile = std::lround(tile / res);
  for (long ty = 0; ty < std::lround(length / tile); ++ty)
    for (long tx = 0; tx < std::lround(width / tile); ++tx) {
      std::vector<Eigen::Vector3d> cloud;
      double top = -1e9;
      for (long j = 0; j < per_tile; ++j)
        for (long i = 0; i < per_tile; ++i) {
          const double x = (tx * per_tile + i + 0.5) * res, y = (ty * per_tile + j + 0.5) * res;
          cloud.emplace_back(x, y, surface.height(x, y));
          top = std::max(top, cloud.back().z());
        }
      m.insert_scan(cloud, Eigen::Vector3d((tx + 0.5) * tile, (ty + 0.5) * tile, top + 3.0), map::SensorModel::camera());
    }
  return m;
}

}  // namespace auvsurvey::bench
