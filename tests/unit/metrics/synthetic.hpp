#pragma once
// Maps of analytic surfaces for the metrics tests: one point a column, at the
// column centre, on the surface z = f(x, y), inserted as camera scans from
// above, tile by tile. The top occupied voxel of a column is then exactly the
// voxel holding f at its centre, so a height is quantised to
//   q(x, y) = (floor(f / res) + 0.5) res.

#include <auvsurvey/map/occupancy_map.hpp>

#include <cmath>
#include <functional>
#include <vector>

namespace auvsurvey::test {

using Surface = std::function<double(double, double)>;

// Columns (i, j) with centres ((i + 0.5) res, (j + 0.5) res) covering [x0, x1) x [y0, y1).
inline map::OccupancyMap surface_map(const Surface& f, double x0, double y0, double x1, double y1, double res,
                                     int scans = 1, double tile = 2.0,
                                     const map::SensorModel& model = map::SensorModel::camera()) {
  map::OccupancyMap m(res);
  const long i0 = std::lround(x0 / res), i1 = std::lround(x1 / res);
  const long j0 = std::lround(y0 / res), j1 = std::lround(y1 / res);
  const long step = std::max(1L, std::lround(tile / res));
  for (int s = 0; s < scans; ++s)
    for (long tj = j0; tj < j1; tj += step)
      for (long ti = i0; ti < i1; ti += step) {
        std::vector<Eigen::Vector3d> points;
        double top = -1e9;
        for (long j = tj; j < std::min(tj + step, j1); ++j)
          for (long i = ti; i < std::min(ti + step, i1); ++i) {
            const double x = (i + 0.5) * res, y = (j + 0.5) * res;
            points.emplace_back(x, y, f(x, y));
            top = std::max(top, f(x, y));
          }
        const Eigen::Vector3d origin((ti + 0.5 * step) * res, (tj + 0.5 * step) * res, top + 2.0);
        m.insert_scan(points, origin, model);
      }
  return m;
}

}  // namespace auvsurvey::test
