#pragma once
// Analytic surfaces as meshes and as occupancy maps, for the evaluation's
// tests and benchmark.
#include <cmath>
#include <functional>
#include <vector>

#include "auvsurvey/io/mesh.hpp"
#include "auvsurvey/map/occupancy_map.hpp"

namespace auvsurvey::eval::synthetic {

using Height = std::function<double(double, double)>;

// A regular grid mesh of z = height(x, y) over [x0, x0 + nx*cell] x [y0, y0 + ny*cell],
// faces counter-clockwise seen from above.
inline io::TriangleMesh grid_mesh(double x0, double y0, int nx, int ny, double cell, const Height& height) {
  io::TriangleMesh mesh;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const double x = x0 + i * cell, y = y0 + j * cell;
      mesh.vertices.emplace_back(x, y, height(x, y));
    }
  auto id = [&](int i, int j) { return j * (nx + 1) + i; };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      mesh.faces.emplace_back(id(i, j), id(i + 1, j), id(i + 1, j + 1));
      mesh.faces.emplace_back(id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  return mesh;
}

// Gentle seafloor relief: two crossing swells and a ripple.
inline double seafloor(double x, double y) {
  return 0.4 * std::sin(2 * M_PI * x / 6.0) * std::cos(2 * M_PI * y / 7.0) + 0.1 * std::sin(2 * M_PI * (x + y) / 2.5);
}

// Survey of z = height over the box by camera-like scans from `altitude`
// above, one surface point per `spacing` metres, scans `footprint` metres
// square, inserted into a new map of `resolution`.
inline map::OccupancyMap surveyed_map(double x0, double y0, double x1, double y1, double resolution, double spacing,
                                      const Height& height, double altitude = 3.0, double footprint = 4.0) {
  map::OccupancyMap occupancy(resolution);
  const map::SensorModel model = map::SensorModel::camera();
  for (double cy = y0; cy < y1; cy += footprint)
    for (double cx = x0; cx < x1; cx += footprint) {
      std::vector<Eigen::Vector3d> points;
      for (double y = cy + 0.5 * spacing; y < std::min(cy + footprint, y1); y += spacing)
        for (double x = cx + 0.5 * spacing; x < std::min(cx + footprint, x1); x += spacing)
          points.emplace_back(x, y, height(x, y));
      const double mx = std::min(cx + 0.5 * footprint, x1), my = std::min(cy + 0.5 * footprint, y1);
      occupancy.insert_scan(points, Eigen::Vector3d(mx, my, height(mx, my) + altitude), model);
    }
  return occupancy;
}

}  // namespace auvsurvey::eval::synthetic
