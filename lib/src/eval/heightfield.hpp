#pragma once
// The height-field reconstruction by parts (internal): the grid of a site's
// points and the faces of any block of its cells, each face bit for bit the
// one the whole site's heightfield_surface gives, in the same relative order
// (row-major over cells). A map set's evaluation builds a tile's block with
// the margin its windows need, never the whole site.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <vector>

#include "auvsurvey/io/mesh.hpp"

namespace auvsurvey::eval::detail {

// Grid point (i, j) lies at lo + (i, j) cell, world metres; nx x ny points.
struct HeightfieldGrid {
  Eigen::Vector2d lo = Eigen::Vector2d::Zero();
  double cell = 0.0;
  long nx = 0, ny = 0;
  double x(long i) const { return lo.x() + static_cast<double>(i) * cell; }
  double y(long j) const { return lo.y() + static_cast<double>(j) * cell; }
  // The grid point a point goes to (clamped to the grid's far edges, as the
  // whole site's heightfield_surface does).
  long column_of(double px) const {
    return std::min(static_cast<long>(std::floor((px - lo.x()) / cell + 0.5)), nx - 1);
  }
  long row_of(double py) const {
    return std::min(static_cast<long>(std::floor((py - lo.y()) / cell + 0.5)), ny - 1);
  }
  std::uint64_t id(long i, long j) const { return static_cast<std::uint64_t>(j) * static_cast<std::uint64_t>(nx) + static_cast<std::uint64_t>(i); }
};

// The grid of a site whose points span [lo, hi] in XY.
HeightfieldGrid heightfield_grid(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, double cell);

// Faces of the cells [i0, i1) x [j0, j1) (cell (i, j) joins grid points i..i+1,
// j..j+1) from the points that fall on grid points [i0, i1] x [j0, j1] (any
// others are ignored, in any order). Vertices are grid points with data, in
// world coordinates (lo + index x cell, the point's height); faces in
// row-major order of cells, with each face's cell row and each vertex's grid id.
struct HeightfieldPart {
  io::TriangleMesh mesh;
  std::vector<long> face_row;
  std::vector<std::uint64_t> vertex_id;
};
HeightfieldPart heightfield_part(const std::vector<Eigen::Vector3d>& points, const HeightfieldGrid& grid, long i0,
                                 long i1, long j0, long j1);

}  // namespace auvsurvey::eval::detail
