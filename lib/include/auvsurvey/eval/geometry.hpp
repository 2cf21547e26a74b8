#pragma once
// Inputs of the evaluation and the checks that keep degenerate data away from
// PCL and CGAL: CGAL 5.5's Poisson crashes on one point or on collinear
// points, PCL's ICP on an empty source. Every entry point of this stage
// validates with these before a third-party library sees the data.

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "auvsurvey/core/area.hpp"
#include "auvsurvey/io/mesh.hpp"
#include "auvsurvey/map/map_set.hpp"
#include "auvsurvey/map/occupancy_map.hpp"
#include "auvsurvey/metrics/rugosity.hpp"

namespace auvsurvey::eval {

// Throws UsageError unless min < max in both axes and all four are finite.
void validate_area(const Area& area);

// The XY bounding box of a mesh's vertices.
Area xy_bounds(const io::TriangleMesh& mesh);

// How a point set spans space, from the eigenvalues of its covariance.
enum class PointSpread { empty, identical, collinear, coplanar, volumetric };
// An axis counts as flat when the standard deviation along it is at most
// `tolerance` metres plus 1e-9 of the largest one (rounding on flat data).
PointSpread point_spread(const std::vector<Eigen::Vector3d>& points, double tolerance);
const char* spread_name(PointSpread spread);

// Throws Error (naming `what`) on a non-finite coordinate, or when the points
// are fewer than `min_points` or spread less than `needed`.
void validate_points(const std::vector<Eigen::Vector3d>& points, const std::string& what, std::size_t min_points,
                     PointSpread needed, double tolerance);

// Throws Error (naming `what`) when the mesh has no face, a face index out of
// range, a non-finite vertex, or no area. Degenerate (zero-area) faces are
// allowed in a mesh that also has real ones; they carry no samples.
void validate_mesh(const io::TriangleMesh& mesh, const std::string& what);

// A copy without zero-area faces and without vertices no face uses.
io::TriangleMesh compact_mesh(const io::TriangleMesh& mesh);

// The part of the mesh whose XY lies in `area`, triangles cut exactly at its
// edges (the corners of cut triangles are new, unshared vertices); faces
// wholly inside keep their shared vertices.
io::TriangleMesh clip_mesh(const io::TriangleMesh& mesh, const Area& area);

double triangle_area(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c);
double mesh_area(const io::TriangleMesh& mesh);

// The centres of the map's occupied voxels whose XY lies in `area` (all when
// nullopt), pruned leaves expanded into voxels of the map's resolution, in a
// deterministic order. Throws Error past `max_points`.
std::vector<Eigen::Vector3d> occupied_voxel_centres(const map::OccupancyMap& map, const std::optional<Area>& area,
                                                    double occupied_probability = 0.5,
                                                    std::size_t max_points = std::size_t{1} << 27);

// The map's surface as points for a reconstruction, over `area` (the whole
// map when nullopt), in a deterministic order:
//   TopSurface::voxel:    occupied_voxel_centres, every occupied voxel (the
//                         paper's input, walls and overhangs included);
//   TopSurface::subvoxel: one point per XY column that has an occupied voxel
//                         and whose centre lies within half a column of the
//                         area (so that a height field of them reaches the
//                         area's edges), at the column's sub-voxel top height
//                         (metrics::top_heights: the mean height of the hits
//                         recorded in its top voxel and the voxels above and
//                         below it). A 2.5D surface whose heights do not step
//                         by voxels, and whose every column depends on that
//                         column alone where the map recorded its hits, so a
//                         window's score does not depend on what the map
//                         holds elsewhere.
// `occupied_probability` applies to TopSurface::voxel; the top surface uses
// the map's own occupancy test, as oct-rugosity does.
std::vector<Eigen::Vector3d> surface_points(const map::OccupancyMap& map, const std::optional<Area>& area,
                                            metrics::TopSurface top, double occupied_probability = 0.5);

// surface_points of a map set: the points, in the order, that surface_points
// gives for the one map its tiles make (MapSet::merged), from one tile read
// at a time (the voxel top holds the occupied leaves, the sub-voxel top the
// points, never the whole map). No margin is read: a tile holds whole
// columns and whole octree nodes, and a column's top depends on that column
// alone.
std::vector<Eigen::Vector3d> surface_points(const map::MapSet& set, const std::optional<Area>& area,
                                            metrics::TopSurface top, double occupied_probability = 0.5);

// The points whose XY lies in `area`.
std::vector<Eigen::Vector3d> points_in_area(const std::vector<Eigen::Vector3d>& points, const Area& area);

// The median distance from a point to its nearest neighbour (PCL kd-tree),
// over at most `probe` points spread evenly through the set.
double median_spacing(const std::vector<Eigen::Vector3d>& points, std::size_t probe = 2000);

}  // namespace auvsurvey::eval
