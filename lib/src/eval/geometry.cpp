#include "auvsurvey/eval/geometry.hpp"

#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/stage_error.hpp"
#include "pcl_cloud.hpp"

namespace auvsurvey::eval {

void validate_area(const Area& area) {
  const bool finite = area.min.allFinite() && area.max.allFinite();
  if (!finite || !(area.min.x() < area.max.x()) || !(area.min.y() < area.max.y()))
    throw UsageError("the area must be XMIN,YMIN,XMAX,YMAX with XMIN < XMAX and YMIN < YMAX");
}

Area xy_bounds(const io::TriangleMesh& mesh) {
  Area area;
  if (mesh.vertices.empty()) return area;
  area.min = area.max = mesh.vertices.front().head<2>();
  for (const auto& v : mesh.vertices) {
    area.min = area.min.cwiseMin(v.head<2>());
    area.max = area.max.cwiseMax(v.head<2>());
  }
  return area;
}

PointSpread point_spread(const std::vector<Eigen::Vector3d>& points, double tolerance) {
  if (points.empty()) return PointSpread::empty;
  // Centre on the first point first: georeferenced coordinates would drown
  // millimetre spreads in the covariance's rounding.
  const Eigen::Vector3d reference = points.front();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p - reference;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const auto& p : points) {
    const Eigen::Vector3d d = p - reference - mean;
    covariance += d * d.transpose();
  }
  covariance /= static_cast<double>(points.size());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
  const Eigen::Vector3d sigma = solver.eigenvalues().cwiseMax(0.0).cwiseSqrt();  // ascending
  // Rounding leaves spreads of about 1e-16 of the extent on exactly flat data.
  tolerance += 1e-9 * sigma[2];
  if (sigma[2] <= tolerance) return PointSpread::identical;
  if (sigma[1] <= tolerance) return PointSpread::collinear;
  if (sigma[0] <= tolerance) return PointSpread::coplanar;
  return PointSpread::volumetric;
}

const char* spread_name(PointSpread spread) {
  switch (spread) {
    case PointSpread::empty: return "no points";
    case PointSpread::identical: return "identical points";
    case PointSpread::collinear: return "collinear points";
    case PointSpread::coplanar: return "coplanar points";
    case PointSpread::volumetric: return "points spanning 3D";
  }
  return "?";
}

constexpr double kMaxCoordinate = 1e15;

void validate_points(const std::vector<Eigen::Vector3d>& points, const std::string& what, std::size_t min_points,
                     PointSpread needed, double tolerance) {
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) throw StageError(what, "point " + std::to_string(i) + " has a non-finite coordinate");
    // PCL holds points in floats: 1e308 would become inf there and abort a
    // k-d tree search (found by the malformed-input suite).
    if (points[i].cwiseAbs().maxCoeff() > kMaxCoordinate)
      throw StageError(what, "point " + std::to_string(i) + " has a coordinate beyond 1e15 m");
  }
  if (points.size() < min_points)
    throw StageError(what, std::to_string(points.size()) + " point" + (points.size() == 1 ? "" : "s") +
                               " in the area; at least " + std::to_string(min_points) + " are needed");
  const PointSpread spread = point_spread(points, tolerance);
  if (static_cast<int>(spread) < static_cast<int>(needed))
    throw StageError(what, std::string("the ") + std::to_string(points.size()) + " points are " +
                               spread_name(spread) + "; the surface needs " + spread_name(needed));
}

double triangle_area(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  return 0.5 * (b - a).cross(c - a).norm();
}

double mesh_area(const io::TriangleMesh& mesh) {
  double area = 0.0;
  for (const auto& f : mesh.faces) area += triangle_area(mesh.vertices[f[0]], mesh.vertices[f[1]], mesh.vertices[f[2]]);
  return area;
}

void validate_mesh(const io::TriangleMesh& mesh, const std::string& what) {
  if (mesh.faces.empty()) throw Error(what, "the mesh has no faces");
  const auto n = static_cast<long long>(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (!mesh.vertices[i].allFinite()) throw Error(what, "vertex " + std::to_string(i) + " is not finite");
    // Areas and distances of a vertex at 1e308 overflow to inf (CGAL then
    // aborts; found by the malformed-input suite).
    if (mesh.vertices[i].cwiseAbs().maxCoeff() > kMaxCoordinate)
      throw Error(what, "vertex " + std::to_string(i) + " has a coordinate beyond 1e15 m");
  }
  for (std::size_t i = 0; i < mesh.faces.size(); ++i)
    for (int k = 0; k < 3; ++k)
      if (mesh.faces[i][k] < 0 || mesh.faces[i][k] >= n)
        throw Error(what, "face " + std::to_string(i) + " uses vertex " + std::to_string(mesh.faces[i][k]) +
                              " of " + std::to_string(n));
  if (!(mesh_area(mesh) > 0.0)) throw Error(what, "the mesh has no area (every face is degenerate)");
}

io::TriangleMesh compact_mesh(const io::TriangleMesh& mesh) {
  io::TriangleMesh out;
  std::vector<int> remap(mesh.vertices.size(), -1);
  const bool colored = mesh.colors.size() == mesh.vertices.size();
  for (const auto& f : mesh.faces) {
    if (!(triangle_area(mesh.vertices[f[0]], mesh.vertices[f[1]], mesh.vertices[f[2]]) > 0.0)) continue;
    Eigen::Vector3i g;
    for (int k = 0; k < 3; ++k) {
      int& index = remap[f[k]];
      if (index < 0) {
        index = static_cast<int>(out.vertices.size());
        out.vertices.push_back(mesh.vertices[f[k]]);
        if (colored) out.colors.push_back(mesh.colors[f[k]]);
      }
      g[k] = index;
    }
    out.faces.push_back(g);
  }
  return out;
}

namespace {

// An occupied leaf's voxels of the finest level (a pruned leaf stands for
// (size / resolution)^3 of them) whose XY lies in `area`, appended.
void expand_leaf(const map::Leaf& leaf, double resolution, const std::optional<Area>& area, std::size_t max_points,
                 std::vector<Eigen::Vector3d>& centres) {
  const long n = std::max(1L, std::lround(leaf.size / resolution));
  const Eigen::Vector3d corner = leaf.center - Eigen::Vector3d::Constant(0.5 * leaf.size);
  for (long i = 0; i < n; ++i)
    for (long j = 0; j < n; ++j) {
      const double x = corner.x() + (i + 0.5) * resolution, y = corner.y() + (j + 0.5) * resolution;
      if (area && !area->contains(x, y)) continue;
      for (long k = 0; k < n; ++k) {
        if (centres.size() >= max_points)
          throw Error("the map holds more than " + std::to_string(max_points) + " occupied voxels in the area");
        centres.emplace_back(x, y, corner.z() + (k + 0.5) * resolution);
      }
    }
}

// Where OctoMap's leaf iterator visits a leaf: depth first, children in the
// order of their index (x the low bit, then y, then z), so leaves come in the
// order of the Morton code of their lowest key, z y x interleaved from the
// top bit down.
std::uint64_t morton_of(const map::Leaf& leaf, const map::MapFrame& frame, double resolution) {
  const Eigen::Vector3d corner = leaf.center - frame.origin - Eigen::Vector3d::Constant(0.5 * leaf.size);
  std::uint64_t key[3];
  for (int a = 0; a < 3; ++a)
    key[a] = static_cast<std::uint64_t>(std::llround(corner[a] / resolution) + 32768) & 0xFFFFu;
  std::uint64_t code = 0;
  for (int bit = 15; bit >= 0; --bit)
    code = (code << 3) | (((key[2] >> bit) & 1u) << 2) | (((key[1] >> bit) & 1u) << 1) | ((key[0] >> bit) & 1u);
  return code;
}

}  // namespace

std::vector<Eigen::Vector3d> occupied_voxel_centres(const map::OccupancyMap& map, const std::optional<Area>& area,
                                                    double occupied_probability, std::size_t max_points) {
  const double resolution = map.resolution();
  std::vector<Eigen::Vector3d> centres;
  map.for_each_leaf([&](const map::Leaf& leaf) {
    if (leaf.probability > occupied_probability) expand_leaf(leaf, resolution, area, max_points, centres);
  });
  return centres;
}

std::vector<Eigen::Vector3d> surface_points(const map::OccupancyMap& map, const std::optional<Area>& area,
                                            metrics::TopSurface top, double occupied_probability) {
  if (top == metrics::TopSurface::voxel) return occupied_voxel_centres(map, area, occupied_probability);
  if (map.empty()) return {};
  // Every column whose centre lies within half a column of the area, not
  // only inside it: a height field joins column centres, and would stop half
  // a column short of the area's edges (edge windows 95 % covered).
  const double half = 0.5 * map.resolution() * (1.0 + 1e-9);
  Eigen::Vector2d min, max;
  if (area) {
    min = area->min.array() - half;
    max = area->max.array() + half;
  } else {
    Eigen::Vector3d bmin, bmax;
    map.bounds(bmin, bmax);
    min = bmin.head<2>();
    max = bmax.head<2>();
  }
  const map::ColumnGrid columns = map.columns(min, max);
  const std::vector<double> heights = metrics::top_heights(columns, top);
  // Column centres from their keys, origin + (k + 1/2) resolution: x0 + i
  // resolution differs in the last bit with where the box starts, and the
  // points of one place must not depend on the box they were asked in (a
  // survey's tiled score asks for the tiles that changed; a resumed run, for
  // all of them).
  const Eigen::Vector3d& o = map.frame().origin;
  const double res = columns.resolution;
  const double kx0 = std::round((columns.x0 - o.x()) / res - 0.5), ky0 = std::round((columns.y0 - o.y()) / res - 0.5);
  std::vector<Eigen::Vector3d> points;
  for (std::size_t j = 0; j < columns.ny; ++j)
    for (std::size_t i = 0; i < columns.nx; ++i) {
      const double z = heights[j * columns.nx + i];
      const double x = o.x() + (kx0 + static_cast<double>(i) + 0.5) * res;
      const double y = o.y() + (ky0 + static_cast<double>(j) + 0.5) * res;
      if (std::isfinite(z) && x >= min.x() && x <= max.x() && y >= min.y() && y <= max.y()) points.emplace_back(x, y, z);
    }
  return points;
}

std::vector<Eigen::Vector3d> surface_points(const map::MapSet& set, const std::optional<Area>& area,
                                            metrics::TopSurface top, double occupied_probability) {
  const double resolution = set.index().resolution;
  const map::MapFrame& frame = set.index().frame;
  std::vector<Eigen::Vector3d> points;
  // The tiles whose columns may give a point: those meeting the area grown
  // by a column (surface_points takes columns half a column past it).
  auto box_for = [&](map::TileKey key, Area& box) {
    Eigen::Vector2d min, max;
    set.box_of(key, min, max);
    box = Area{min.array() - resolution, max.array() + resolution};
    if (area) box = Area{box.min.cwiseMax(area->min), box.max.cwiseMin(area->max)};
    return (box.max.array() >= box.min.array()).all();
  };
  if (top == metrics::TopSurface::voxel) {
    // Every tile is whole octree nodes in the one map's key space, so the one
    // map's leaves are the tiles' leaves; put in the one map's leaf order.
    std::vector<std::pair<std::uint64_t, map::Leaf>> leaves;
    for (const map::TileKey key : set.tiles()) {
      Area box;
      if (!box_for(key, box)) continue;
      set.read_tile(key).for_each_leaf([&](const map::Leaf& leaf) {
        if (leaf.probability > occupied_probability) leaves.emplace_back(morton_of(leaf, frame, resolution), leaf);
      });
    }
    std::sort(leaves.begin(), leaves.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (const auto& [code, leaf] : leaves) expand_leaf(leaf, resolution, area, std::size_t{1} << 27, points);
    return points;
  }
  // A column's sub-voxel top depends on that column alone, and a tile holds
  // whole columns: each tile gives its own columns' points, which go into
  // the one map's row-major order of columns.
  for (const map::TileKey key : set.tiles()) {
    Area box;
    if (!box_for(key, box)) continue;
    // With an area the one map takes the columns within half a column of it:
    // where the area's edge crosses this tile, box's edge is the area's.
    const map::OccupancyMap tile = set.read_tile(key);
    const std::vector<Eigen::Vector3d> own = surface_points(tile, box, top, occupied_probability);
    points.insert(points.end(), own.begin(), own.end());
  }
  auto row = [&](const Eigen::Vector3d& p) { return std::llround((p.y() - frame.origin.y()) / resolution - 0.5); };
  auto column = [&](const Eigen::Vector3d& p) { return std::llround((p.x() - frame.origin.x()) / resolution - 0.5); };
  std::sort(points.begin(), points.end(), [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    const long long ra = row(a), rb = row(b);
    return ra != rb ? ra < rb : column(a) < column(b);
  });
  return points;
}

std::vector<Eigen::Vector3d> points_in_area(const std::vector<Eigen::Vector3d>& points, const Area& area) {
  std::vector<Eigen::Vector3d> inside;
  for (const auto& p : points)
    if (area.contains(p.x(), p.y())) inside.push_back(p);
  return inside;
}

double median_spacing(const std::vector<Eigen::Vector3d>& points, std::size_t probe) {
  if (points.size() < 2) return 0.0;
  const auto cloud = detail::to_cloud(points, points.front());
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(cloud);
  const std::size_t step = std::max<std::size_t>(1, points.size() / std::max<std::size_t>(1, probe));
  std::vector<double> nearest;
  std::vector<int> indices(2);
  std::vector<float> squared(2);
  for (std::size_t i = 0; i < points.size(); i += step) {
    if (tree.nearestKSearch((*cloud)[i], 2, indices, squared) == 2 && squared[1] > 0.0f)
      nearest.push_back(std::sqrt(static_cast<double>(squared[1])));
  }
  if (nearest.empty()) return 0.0;
  std::nth_element(nearest.begin(), nearest.begin() + nearest.size() / 2, nearest.end());
  return nearest[nearest.size() / 2];
}

}  // namespace auvsurvey::eval
