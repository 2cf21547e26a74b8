#pragma once
// The frontier planners' shared parts, one file each: the 2D maps and their
// cache (planning_maps.cpp), frontiers and their ranking (frontiers.cpp), the
// search and its gains (search.cpp), path shaping (path_shaping.cpp) and the
// explain table (explain.cpp); adaptive.cpp joins them into one replanning
// step. Private to the library: nothing here is installed.

#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "auvsurvey/planning/adaptive.hpp"

namespace auvsurvey::planning::detail {

using Clock = std::chrono::steady_clock;
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline constexpr double kSqrt2 = 1.4142135623730951;
inline const double kLn2 = std::log(2.0);

// The 8 neighbours in a fixed order (so ties break the same way every run);
// the first four are the 4-neighbours.
inline constexpr int kDi[8] = {1, -1, 0, 0, 1, -1, 1, -1};
inline constexpr int kDj[8] = {0, 0, 1, -1, 1, 1, -1, -1};

inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
inline bool finite(double v) { return std::isfinite(v); }

// Octile distance in cells between (i0, j0) and (i1, j1).
double octile(long long di, long long dj);
bool in_area(const Area& a, double x, double y);
// The planning cell inside the area that holds (x, y), clamped to the lattice.
std::size_t cell_of(const metrics::Lattice& g, const std::vector<unsigned char>& inside, double x, double y);

// ------------------------------------------------------------- 2D maps
void check_area(const map::OccupancyMap& map, const AdaptiveOptions& options);
// Planning tiles along `cells` cells of the lattice.
std::size_t tiles_along(std::size_t cells);
// The 2D maps' lattice over options.area, every cell unknown.
void init_maps(const AdaptiveOptions& options, PlanningMaps& m);
// Reads planning tile t (row-major) from the map: the columns within half a
// rugosity window and two voxels of it; false, the tile left unknown, where it
// lies outside the map's XY bounds.
bool read_tile(const map::OccupancyMap& map, const AdaptiveOptions& options, PlanningMaps& m, std::size_t t);
// highest_top_z and any_surface from the cells.
void finish_maps(const AdaptiveOptions& options, PlanningMaps& m);
// The cache's 2D maps brought up to date with the map (ReplanCache's rule).
const PlanningMaps& cached_maps(const map::OccupancyMap& map, const AdaptiveOptions& options, PlanningMaps& m,
                                std::vector<unsigned char>& valid, map::ChangeCursor& changes, std::string& key,
                                ReplanCache::Stats& stats);

// ----------------------------------------------------------- frontiers
// Sets each cluster's rugosity and path length from the vehicle (`start` is
// its cell) and sorts them by the method's rank; ranks are the sorted order.
// Returns the rugosity tolerance of proposed's ties (0 for fb).
double rank_frontiers(std::vector<FrontierCluster>& clusters, const PlanningMaps& maps, std::size_t start,
                    const VehiclePose& pose, Method method, const AdaptiveOptions& options);
// Flat ground's scatter in the fast rugosity (AdaptiveOptions::rank_tolerance):
// 3 robust standard deviations of the smoother half of the finite values.
double auto_rank_tolerance(const std::vector<double>& rugosity, const std::vector<unsigned char>& target);
// The frontier's outward normal near its goal: the mean direction from the
// cluster's cells near the goal to their unobserved 4-neighbours (zero when
// none is unobserved).
Eigen::Vector2d outward_normal(const FrontierCluster& target, const PlanningMaps& maps);

// -------------------------------------------------------------- search
// The options the footprint gain depends on beyond the 2D maps'.
std::string gain_key(const AdaptiveOptions& o);
// The footprint gain fraction of every planning cell's downward view.
std::vector<double> footprint_fractions(const map::OccupancyMap& map, const AdaptiveOptions& options,
                                        const PlanningMaps& maps);

// -------------------------------------------------------- path shaping
using WaypointAt = std::function<Waypoint(double x, double y, double yaw, double s)>;
// The corners of the polyline `pts` that Douglas-Peucker keeps, so that no
// dropped point lies farther than `tolerance` from the simplified line.
std::vector<Eigen::Vector2d> simplified_corners(const std::vector<Eigen::Vector2d>& pts, double tolerance);
// The first and last corners, and the ones between that lie 2 radii from the
// last kept one and from the last: closer ones make Dubins loops.
std::vector<Eigen::Vector2d> thin_corners(const std::vector<Eigen::Vector2d>& corners, double radius);
// How far from p (inside the area) one can go along the unit vector d
// before leaving the area.
double reach_in_area(const Area& a, const Eigen::Vector2d& p, const Eigen::Vector2d& d);
// How the path leaves towards its first corner: turning towards it (the
// shortest way), turning the other way first, or straight ahead until the
// corner lies outside the turning circle on its side and then towards it.
// The last two are the other approaches a step takes where the first would
// close a loop over the vehicle's recent track.
enum class FirstTurn { towards, away, ahead };
// The corners (the first one the vehicle's position) joined by turns of the
// radius from the vehicle's heading, cut at the update period and sampled.
Path fly(const std::vector<Eigen::Vector2d>& corners, const VehiclePose& pose, const AdaptiveOptions& options,
         ReplanStep& step, const WaypointAt& waypoint_at, FirstTurn first_turn = FirstTurn::towards);

}  // namespace auvsurvey::planning::detail
