#pragma once
// The paper's information gain of a camera view (section III-C):
//   G_i = sum over the rays of view i of H(p_j),  H(p) = -p ln p - (1-p) ln(1-p),
// in nats, where p_j is the occupancy probability of the first occupied voxel
// (probability above the map's occupancy threshold, 0.5) that ray j meets
// within max_range. Unknown and free voxels are passed through, as OctoMap's
// castRay does with ignoreUnknownCells. A ray that meets no occupied voxel
// looks at unexplored seafloor and counts H(0.5) = ln 2, the maximum.
// Rays go through every stride-th pixel of the camera (stride 2: half the
// resolution in each direction, the paper's choice).

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "auvsurvey/core/pose.hpp"
#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/map/occupancy_map.hpp"
#include "auvsurvey/metrics/grid.hpp"
#include "auvsurvey/sensors/camera.hpp"

namespace auvsurvey::metrics {

// Binary entropy in nats; 0 at p = 0 and p = 1.
double binary_entropy(double p);

// How the gain of a view is found. `exact` casts every ray (the paper's
// definition above). `footprint` is the fast approximation for a downward
// camera over 2.5D terrain: the rays meet a flat floor at the camera's
// altitude below it, spread evenly over the footprint (as a pinhole camera's
// pixels fall on a plane parallel to the image), and a ray straight down a
// column meets the column's top occupied voxel. So the gain is
//   G ~ rays x mean over the footprint's columns of E,
//   E(column) = H(p of its top occupied voxel), ln 2 where it has none,
// one sum of a per-column entropy map over the footprint rectangle (row
// prefix sums: a few lookups per row), a whole site in milliseconds. It
// ignores occlusion, oblique rays and the terrain's relief within the footprint.
enum class GainMethod { exact, footprint };
const char* gain_method_name(GainMethod method);
GainMethod gain_method_from_name(const std::string& name);  // UsageError for others

struct InfoGainOptions {
  sensors::CameraModel camera;
  int stride = 2;
  double max_range = 10.0;        // metres, > 0
  double altitude = 3.0;          // metres above the local top surface
  double surface_radius = 0.5;    // metres: the local top surface is the highest within this
  double yaw = 0.0;               // heading of grid views, radians from +x
  unsigned threads = 1;           // views are independent; results do not depend on this
  GainMethod method = GainMethod::exact;  // of gain maps and the gain cache; view_gains is always exact
  // The surface z that holds the cameras of a gain map's cells with no local
  // top surface (camera at hold_z + altitude): nullopt, the highest local top
  // surface of the grid's cells (hold_surface_z), which a caller that knows
  // it (a row job of a map set's gain map) passes so as not to read the whole
  // grid's columns again. Finite.
  std::optional<double> hold_z;
  void validate() const;          // throws UsageError
};

// Unit ray directions in the camera frame, one for every stride-th pixel
// (centres of stride x stride pixel blocks).
std::vector<Eigen::Vector3d> view_rays(const sensors::CameraModel& camera, int stride);

// The one place rays meet the map: the probability of the first occupied
// voxel along the ray, nullopt when none lies within max_range.
std::optional<double> first_occupied_probability(const map::OccupancyMap& map, const Eigen::Vector3d& origin,
                                                 const Eigen::Vector3d& direction, double max_range);

struct ViewGain {
  double gain_nats = 0.0;
  std::size_t rays = 0;
  std::size_t rays_hit = 0;  // rays that met an occupied voxel
};

ViewGain view_gain(const map::OccupancyMap& map, const Pose& camera_pose, const std::vector<Eigen::Vector3d>& rays,
                   double max_range);

// The highest occupied voxel centre among the columns within `radius` (a
// square) of (x, y); nullopt when there is none.
std::optional<double> local_surface_z(const map::OccupancyMap& map, double x, double y, double radius);

// Views looking straight down (core/pose.hpp downward_camera_pose) from each
// position with heading yaw: the gain of each.
struct ViewPoint {
  Eigen::Vector3d position;
  double yaw = 0.0;
};
std::vector<ViewGain> view_gains(const map::OccupancyMap& map, const std::vector<ViewPoint>& views,
                                 const InfoGainOptions& options, const ProgressFn& progress = {});

// The views of a pose or path table (auvsurvey-formats(5)): x_m, y_m, the
// heading yaw_rad (or from qw, qx, qy, qz; else along the path, to the next
// row, as for path tables), and z_m, or,
// when use_altitude, options.altitude above the local top surface. Roll and
// pitch are ignored: the camera looks straight down. Throws Error (file:line)
// for a camera at or under the local top surface.
std::vector<ViewPoint> views_from_table(const map::OccupancyMap& map, const io::CsvTable& table,
                                        const InfoGainOptions& options, bool use_altitude);

// The table's own columns, then camera_z_m, gain_nats, gain_fraction, rays, rays_hit.
void write_view_gains_csv(std::ostream& out, const io::CsvTable& table, const std::vector<ViewPoint>& views,
                          const std::vector<ViewGain>& gains);

// The gain map: one downward view a cell, at options.altitude above the local
// top surface at the cell centre. Where no surface lies within surface_radius,
// the highest top surface of the whole grid area is used (never under the
// seafloor; options.hold_z instead when given); Error when the map has no
// occupied voxel in the area at all and no hold_z is given.
// Layers: gain_nats, gain_fraction (gain / (rays ln 2)), camera_z_m.
Grid infogain_grid(const map::OccupancyMap& map, const Area& area, double step, const InfoGainOptions& options,
                   const ProgressFn& progress = {});

// The highest local top surface (local_surface_z) of the cells of
// infogain_grid's lattice over one map: what holds the cameras of cells with no surface in
// infogain_grid and GainCache, bit for bit; options.hold_z when given (what
// the run uses). Error when no cell has a surface (no seafloor to hold the
// altitude above). For GainMethod::exact: the footprint's top surface is its
// own (it holds the cameras above options.hold_z too when given).
double hold_surface_z(const map::OccupancyMap& map, const Area& area, double step, const InfoGainOptions& options);

// The footprint approximation (GainMethod::footprint) of the gain map over a
// lattice: the same layers (rays counts rays_hit as the rays over columns
// with an occupied voxel). camera_z_m is from the engine's top surface.
struct FootprintGain {
  std::vector<ViewGain> gains;
  std::vector<double> camera_z;
};
FootprintGain footprint_gains(const map::OccupancyMap& map, const Lattice& lattice, const InfoGainOptions& options);

// Spearman's rank correlation of two equally long series (ties take their
// mean rank), for comparing gain maps; NaN for fewer than two values.
double spearman(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace auvsurvey::metrics
