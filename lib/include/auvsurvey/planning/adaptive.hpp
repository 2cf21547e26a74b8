#pragma once
// The adaptive planners of the low-altitude pass: the paper's proposed method
// (Li and Johnson-Roberson, section III-C) and Yamauchi's frontier-based
// exploration (FB), one replanning step a call. A step reads the current map
// and the vehicle pose and returns the waypoints to fly until the next
// replanning; it is pure and deterministic (same map, pose and options: same
// path), so a shell loop or the in-process `survey` loop can drive it.
//
// One step:
//  1. 2D maps. metrics::rugosity_grid over the survey area at the planning
//     cell: the column state (the library's camera-"observed" rule), the top
//     surface and the fast rugosity in a window of rugosity_window_m. Read from
//     the map's columns once a call.
//  2. Frontiers. A frontier cell is an observed cell inside the area with at
//     least one 4-neighbour inside the area that is not observed (unknown, or
//     uncertain: seen by the sonar only). Frontier cells are grouped into
//     8-connected clusters; clusters of fewer than min_cluster_cells cells are
//     dropped (speckle in the camera map). Clusters are split into segments
//     by squares of segment_m (see find_frontiers), and from here on a
//     "cluster" is a segment. A cluster's goal is its cell nearest
//     the cluster's centroid (ties: the lowest cell index, row-major from the
//     south-west), so the goal is always a frontier cell.
//     Seed: when no cell of the area is observed (an empty map, or a sonar
//     prior alone), the vehicle's own cell is the one frontier, and the path
//     runs straight ahead from the start along the vehicle's heading (to the
//     update period or the area's edge; the start alone when it faces the
//     edge): the camera views it, and the next step finds real frontiers.
//  3. Ranking. A cluster's rugosity is read where rank_rugosity says:
//     frontier (the default, the paper's), the mean over its own cells
//     (camera-observed: the paper's "rugosity in these locations"), or, where
//     none has one, beyond; beyond, the mean fast rugosity of the not-observed
//     4-neighbours of its cells (what lies beyond the frontier, known from the
//     prior where the camera has not been), or, where none of them has a
//     rugosity (no prior), the mean over the cluster's own cells.
//     proposed: by rugosity alone when D = rank_distance_m is 0 (the default,
//     the paper's), else by (rugosity - 1) D / (path length + D); highest
//     first (NaN last), ties broken by path length, then by goal cell. Ties
//     are values equal to 1e-6, or with a rank tolerance t > 0 values within
//     t of the best one left: the first in rank is the nearest of the
//     segments within t of the highest, the second the nearest within t of
//     the highest of the rest, and so on. An automatic t is 3 s, s the robust
//     standard deviation (the distance from the lower quartile to the median
//     over 0.6745) of the fast rugosity of the smoother half of the area's
//     cells, flat ground's scatter (0 where that half is flat to 1e-6).
//     fb: by path length alone, nearest first. The path length is the 8-connected grid distance
//     from the vehicle's cell to the goal (exact: the area is a rectangle
//     without obstacles, since the vehicle follows the terrain at survey
//     altitude), plus, with a turning radius, what the shortest Dubins path
//     from the vehicle's pose to the goal adds to the straight line (a goal
//     behind the vehicle costs its U-turn).
//     The first in rank is chosen; with no cluster left the step is done.
//  4. A* (8-connected, inside the area) from the vehicle's cell to the goal.
//     The paper's cost F(a) = alpha Length(a) - beta_paper sum_i G_i can fall
//     without bound on a graph with cycles (a loop through high-gain cells
//     lowers it), so A* uses the non-negative form
//         F'(a) = sum over edges e of len(e) (alpha + beta (1 - g(e)))
//               = (alpha + beta) Length(a) - beta sum_e len(e) g(e),
//     g(e) = G / G_max in [0, 1] the gain fraction of the downward view at the
//     cell the edge enters (G_max = rays ln 2, known without evaluating any
//     view). With len(e) ~ cell for every cell on the path this is the paper's
//     F with alpha_paper = alpha + beta and beta_paper = beta cell / G_max:
//     the same trade-off between length and gain, with the extra beta Length
//     the price of keeping every edge non-negative. beta = 0 gives the
//     shortest path; fb always uses beta = 0. The heuristic alpha x octile
//     distance is consistent.
//     The gain g of a cell is, by default (gain.method footprint), the
//     footprint approximation (metrics::footprint_gains) of the downward view
//     over the cell centre, found for every planning cell at once in
//     milliseconds. With gain.method exact it is ray cast, lazily: a cell
//     enters the open list with the lower bound alpha len(e) (as if its gain
//     were G_max) and its view is ray cast only when the search pops it (lazy
//     weighted A*, Cohen et al. 2014, with weight 1: still optimal). Exact
//     views are placed every gain_cell metres and each is ray cast once a call
//     (GainMemo); a GainMemo kept by the caller carries gains across calls
//     under the rule documented there.
//  5. Path. The cell path becomes a polyline from the vehicle's exact position
//     through cell centres, simplified (Douglas-Peucker, half a cell). A goal
//     is the edge of what the camera has seen, so the polyline carries on
//     for what is left of the update period, within the area, either across
//     the frontier along its outward normal n there (the mean direction from
//     the cluster's cells within 4 cells of the goal to their unobserved
//     4-neighbours; where those cancel, the direction from the vehicle to the
//     goal), or (with `lanes`) along the frontier one lane over: from the goal
//     moved 0.5 cell + S - W/2 along n (W the camera's across-track footprint
//     at `altitude`, S = W (1 - overlap) the lane spacing, so the new lane
//     overlaps the seen ground as a lawnmower's does) along the tangent,
//     whichever of n and the tangent turns least from the heading the vehicle
//     arrives with. With a turning radius R, corners between the vehicle and
//     the goal closer than 2 R to the previous kept corner or to the goal are
//     dropped. Then, for turn_radius > 0, it is smoothed from the vehicle's
//     heading: towards each corner an arc of radius R until the corner lies
//     ahead, then straight to it (no heading imposed at a corner, so no loop
//     to meet one; a corner inside the turning circle is passed by, but the
//     last); a piece that would leave the area is flown straight instead
//     (counted in sharp_turns). It is cut at
//     update_period_m of path length (the loop replans there) and sampled at
//     `step`; z is `altitude` above the highest top surface among the planning
//     cells within surface_radius of the waypoint (where none is known, the
//     highest top surface known in the area; in an empty map unknown_surface_z).

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <ostream>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "auvsurvey/map/occupancy_map.hpp"
#include "auvsurvey/metrics/grid.hpp"
#include "auvsurvey/metrics/rugosity.hpp"
#include "auvsurvey/metrics/infogain.hpp"
#include "auvsurvey/metrics/rugosity.hpp"
#include "auvsurvey/core/path.hpp"
#include "auvsurvey/planning/patterns.hpp"

namespace auvsurvey::planning {

enum class Method { proposed, fb };

// Where the proposed planner reads a frontier segment's rugosity (step 3).
enum class RankRugosity { beyond, frontier };
RankRugosity parse_rank_rugosity(const std::string& name);  // "beyond" or "frontier"; UsageError otherwise
// "auto" (nullopt) or a non-negative rugosity difference; UsageError otherwise.
std::optional<double> parse_rank_tolerance(const std::string& text);
const char* method_name(Method method);

// Position and heading (radians counter-clockwise from +x) in world metres,
// and the track flown to get there (oldest first, ending at the position; s
// in metres along it), so that a step can see the loops it would close with
// what was just flown (AdaptiveOptions::avoid_loops). Empty: a step knows
// only its own path.
struct VehiclePose {
  double x = 0.0, y = 0.0, yaw = 0.0;
  Path track = {};
};

// How many goals, in rank order, a step tries for a path without a loop.
constexpr std::size_t kLoopFreeGoals = 8;

struct AdaptiveOptions {
  Area area;                        // survey area, world metres
  // A survey polygon inside the area (its bounding box, say): frontiers,
  // goals and the informed planner's lanes lie inside it; transits may cross
  // the rest of the area. nullptr: the whole area.
  std::shared_ptr<const io::PolygonArea> polygon;
  double cell = 0.5;                // planning cell edge, metres
  // Exact gain: views every gain_cell metres (from area.min): a planning cell takes
  // the gain of the view at the centre of the gain cell holding its centre.
  // The footprint gain is found at every planning cell and ignores this.
  // The camera sees 3.5 x 2.6 m at 3 m, so the gain changes little over a
  // metre, and 1 m views cost a quarter of 0.5 m ones.
  double gain_cell = 1.0;
  double alpha = 1.0;               // weight of path length (per metre)
  double beta = 1.0;                // weight of missed gain (per metre over a view of no gain)
  double update_period_m = 10.0;    // metres flown before replanning; the path is cut there
  double rugosity_window_m = defaults::kRugosityWindowM;  // support window of the fast rugosity, metres
  // Its top surface (metrics/rugosity.hpp): the sub-voxel top, because the
  // voxel centres' top draws rings on a camera map that rank reef windows no
  // better than chance; TopSurface::voxel is the paper's.
  metrics::TopSurface rugosity_top = metrics::kDefaultTop;
  double altitude = defaults::kCameraAltitudeM;  // camera altitude above the local top surface, metres
  double surface_radius = 0.5;      // the local top surface is the highest within this (a square), metres
  double unknown_surface_z = 0.0;   // top surface assumed where the map knows none at all, metres
  double turn_radius = defaults::kCameraTurnRadiusM;  // vehicle turning radius for Dubins smoothing; 0: no smoothing
  double step = 0.5;                // largest distance between waypoints, metres
  std::size_t min_cluster_cells = 4;
  // Frontier clusters are split into segments, their cells in each square of
  // this edge (from the area's corner), so that a long frontier offers goals
  // along it, not only one near its centroid; 0: whole clusters.
  double segment_m = 4.0;
  // proposed ranks segments by rugosity alone (0, the paper's), or by
  // (rugosity - 1) / (path length + this) (the rugosity in excess of flat
  // ground per metre to go, counted from this far ahead).
  double rank_distance_m = 0.0;
  // proposed: rugosities closer than this to the best segment's are ties,
  // broken by path length, as equal ones are (step 3). 0, the default: every
  // difference counts, as in the paper. Differences below the map's own
  // scatter over flat ground carry no information, and ranking by them can
  // send the vehicle across the observed region between sand frontiers that
  // differ by noise; nullopt ("auto") takes 3 robust standard deviations of
  // that scatter, found at each step. Measured on 12 runs (issue 25's note)
  // auto did not beat 0 beyond the spread between starts, so 0 stays.
  std::optional<double> rank_tolerance = 0.0;
  // The segment's rugosity: at the frontier cells (what the camera measured
  // there: the paper's "rugosity in these locations"), or beyond the frontier
  // (the prior's, where the camera has not been).
  RankRugosity rank_rugosity = RankRugosity::frontier;
  // The leg beyond the goal may run along the frontier, one lane over
  // (lanes spaced by the camera's across-track footprint at `altitude`, less
  // this overlap), where that turns less than crossing it; false: always across.
  bool lanes = true;
  double overlap = 0.2;
  // A step whose path would close a loop (planning::closes_loop: its whole
  // planned path, to the goal and beyond, uncut by the update period, crossing
  // itself or the recent track within three turning circles) tries the
  // goal's other approaches (turning the other way first, or straight on
  // first), then the goals ranked next, up to kLoopFreeGoals of them, then
  // straight on; it flies the first that closes none, and when all do, the
  // first-ranked goal's path as before. The goal choice across steps is what
  // makes the loops (issue 25's note), and the paper says nothing of them;
  // false: always the first-ranked goal by the shortest approach, as in the
  // paper.
  bool avoid_loops = true;
  metrics::ObservedRule observed;
  // Camera, stride, range and method (footprint, the default, or exact) of
  // the gain views; its altitude, surface_radius, yaw and threads are ignored
  // (the ones above are used; views look north).
  metrics::InfoGainOptions gain = default_gain_options();

  // Throws UsageError naming the bad parameter.
  void validate() const;
  // The paper's camera, every 8th pixel: ~12 000 rays a view, within a few
  // per cent of stride 2 for the coarse ranking A* needs; the footprint gain.
  static metrics::InfoGainOptions default_gain_options();
};

// The planning lattice over the area and its 2D maps, one value a cell.
struct PlanningMaps {
  metrics::Lattice lattice;              // from area.min, cells of edge `cell`
  std::vector<unsigned char> inside;     // 1 where the cell centre lies inside the area
  std::vector<unsigned char> target;     // inside, and inside the polygon when there is one
  std::vector<metrics::ColumnState> state;
  std::vector<double> rugosity;          // fast rugosity R (NaN where none)
  std::vector<double> top_z;             // highest occupied voxel centre (NaN where none)
  double highest_top_z = 0.0;            // over the area; unknown_surface_z when none known
  bool any_surface = false;
};
// Computed by tiles of kPlanningTileCells x kPlanningTileCells planning
// cells, each from metrics::rugosity_grid over the tile alone (it reads the
// columns within half a rugosity window around the tile), so that a
// ReplanCache can recompute only the tiles the map's changes reach and still
// give the same bytes as a fresh call. A tile outside the map's XY bounds is
// unknown.
constexpr std::size_t kPlanningTileCells = 24;
PlanningMaps planning_maps(const map::OccupancyMap& map, const AdaptiveOptions& options);

// The planning cell that holds (x, y), clamped to the lattice; a cell
// straddling the area's far edge has its centre outside, and its inner
// neighbour holds the position then.
std::size_t planning_cell(const PlanningMaps& maps, double x, double y);
// The local top surface of each planning cell: the highest top surface among
// the cells within `radius` (a square); where none is known, the highest in
// the area (maps.highest_top_z). Waypoints fly at altitude above it.
std::vector<double> local_top_surface(const PlanningMaps& maps, double radius);

struct ReplanStep;
class ReplanCache;

struct FrontierCluster {
  std::size_t id = 0;               // order of the cluster's lowest cell: stable across rankings
  std::vector<std::size_t> cells;   // lattice indices (j nx + i), ascending
  std::size_t goal_cell = 0;
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();  // world XY of the goal cell centre
  double rugosity = 0.0;            // NaN when no rugosity is known there
  double path_length_m = 0.0;       // grid distance from the vehicle's cell to the goal
  std::size_t rank = 0;             // 0: first choice
};

// The frontier clusters of a state grid (nx x ny, row-major), unranked, in
// order of their lowest cell; goals chosen as documented above.
// With segment_cells > 0, each cluster is split into the pieces in squares
// of segment_cells (from the lattice's corner, in row-major order of the
// squares); pieces under min_cluster_cells are dropped unless none is left.
std::vector<FrontierCluster> find_frontiers(const metrics::Lattice& lattice, const std::vector<unsigned char>& inside,
                                            const std::vector<metrics::ColumnState>& state,
                                            std::size_t min_cluster_cells, std::size_t segment_cells = 0);

// Gains of planning cells, keyed by cell centre and camera z, so one memo
// serves steps over the same lattice. Recomputation rule: a gain is valid as
// long as the map is unchanged within max_range of the view. The memo learns
// what changed from the map itself: replan calls follow() before its search.
// plan-path keeps no memo between calls (every shell step reads a new map),
// so each call ray casts only the cells its search pops.
class GainMemo {
 public:
  std::optional<double> find(double x, double y, double z) const;
  void store(double x, double y, double z, double fraction);
  // Catches up with `map` (map::ChangeCursor): drops every gain whose view
  // could reach a brick the map changed since the last call (invalidate with
  // the brick's XY box), and every gain when the last call followed another
  // map or none.
  void follow(const map::OccupancyMap& map, double max_range);
  // Drops every gain whose view could reach into the box (max_range around it).
  void invalidate(const Eigen::Vector2d& min, const Eigen::Vector2d& max, double max_range);
  void clear() { gains_.clear(); }
  std::size_t size() const { return gains_.size(); }

 private:
  map::ChangeCursor changes_;
  struct Key {
    long long x, y, z;  // millimetres
    bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
  };
  struct KeyHash {
    std::size_t operator()(const Key& k) const;
  };
  static Key key(double x, double y, double z);
  std::unordered_map<Key, double, KeyHash> gains_;
};

// What replan keeps between the steps of one survey over one map, so that a
// step recomputes only what the insertions since the last step can have
// changed (the map's own record, map::ChangeCursor): the 2D maps' tiles
// within half a rugosity window (and a voxel) of a changed brick, the
// footprint gains when anything changed (the whole lattice: milliseconds),
// and the exact gains (memo(), which follows the map the same way). A step
// with a cache gives the same path as one without. The cache follows one
// map; another map, or other options, start it afresh.
class ReplanCache {
 public:
  GainMemo& memo() { return memo_; }
  // The 2D maps of `map` under `options`, recomputed only where the map
  // changed since the last call (as replan does).
  const PlanningMaps& maps(const map::OccupancyMap& map, const AdaptiveOptions& options);
  // 2D maps made elsewhere (planning_maps of a map set, tile by tile) as the
  // ones of `map` under `options`: the next maps(map, options) returns them
  // without reading the map, and later calls follow its changes as usual.
  void adopt(const map::OccupancyMap& map, const AdaptiveOptions& options, PlanningMaps maps);
  void clear();
  struct Stats {
    std::size_t tiles_computed = 0;   // 2D map tiles read from the map
    std::size_t tiles_reused = 0;     // kept from an earlier step
    std::size_t gain_maps = 0;        // footprint gain maps computed
  };
  const Stats& stats() const { return stats_; }

 private:
  friend ReplanStep replan(const map::OccupancyMap&, const VehiclePose&, Method, const AdaptiveOptions&,
                           ReplanCache&);
  GainMemo memo_;
  map::ChangeCursor changes_;                 // the 2D maps' place in the map's changes
  std::string key_;                           // the options the maps were made with
  PlanningMaps maps_;
  std::vector<unsigned char> tile_valid_;     // tiles kept; outside the map's bounds: never kept
  map::ChangeCursor gain_changes_;  // the footprint fractions' place in the map's changes
  bool gain_valid_ = false;
  std::string gain_key_;
  std::vector<double> gain_fraction_;         // footprint, over the planning lattice
  Stats stats_;
};

// A* on the 8-connected lattice inside the area with the cost F' above.
// gain_fraction(cell) in [0, 1] is called at most once a cell, only for cells
// the search pops (never for `start`).
struct GridPath {
  std::vector<std::size_t> cells;  // start .. goal; empty when unreachable
  std::vector<double> gain_fractions;  // g of each cell of `cells` (NaN at the start and when beta = 0)
  double length_m = 0.0;           // sum of len(e)
  double gain_term = 0.0;          // sum of len(e) g(e), metres of full gain
  double cost = 0.0;               // F' = alpha length - ... as above
  std::size_t expanded = 0;        // cells closed
  std::size_t gain_evaluations = 0;  // cells whose gain the search asked for
};
GridPath astar(const metrics::Lattice& lattice, const std::vector<unsigned char>& inside, std::size_t start,
               std::size_t goal, double alpha, double beta, const std::function<double(std::size_t)>& gain_fraction);

struct StepTimings {
  double maps_s = 0.0, frontiers_s = 0.0, gain_s = 0.0, astar_s = 0.0;  // astar_s excludes gain_s
  double total_s() const { return maps_s + frontiers_s + gain_s + astar_s; }
};

struct ReplanStep {
  Path path;                               // empty when done
  bool done = false;                       // no frontier left to go to
  bool seeded = false;                     // nothing observed yet: the start was the frontier
  std::string reason;                      // a short sentence when done
  std::string variant;                     // describe(method, options)
  metrics::Lattice lattice;
  std::vector<FrontierCluster> clusters;   // in rank order
  std::optional<std::size_t> chosen;       // index into clusters
  double rank_tolerance = 0.0;             // the rugosity tolerance the ranking used (proposed)
  bool rank_tolerance_auto = false;        // found from the map (AdaptiveOptions::rank_tolerance nullopt)
  GridPath grid_path;                      // the A* result towards the chosen goal
  double gain_max_nats = 0.0;              // G_max = rays ln 2
  std::size_t views_cast = 0;              // gain views ray cast (not found in the memo)
  double gain_sum_nats = 0.0;              // sum of G_i over the path's cells after the start
  // The paper's F with alpha_paper = alpha + beta and beta_paper = beta cell / G_max:
  // (alpha + beta) L - beta cell sum_i G_i / G_max (F' weighs diagonal cells by sqrt 2).
  double paper_cost = 0.0;
  Eigen::Vector2d beyond_direction = Eigen::Vector2d::Zero();  // of the leg past the goal (unit)
  double polyline_length_m = 0.0;          // the simplified polyline and the leg beyond, before smoothing
  double smoothed_length_m = 0.0;          // after Dubins smoothing, before the cut
  std::size_t sharp_turns = 0;             // Dubins pieces replaced by straights (area edge)
  // avoid_loops: the approaches planned, the one flown included (1: the
  // first closed no loop), and whether every one tried closed a loop or
  // turned sharper than the first (which is then flown).
  // straight_on: every approach looped, and the step flies straight on
  // instead (chosen is then empty).
  std::size_t approaches_tried = 1;
  bool loop_kept = false;
  bool straight_on = false;
  StepTimings timings;
  double dubins_added_m() const { return smoothed_length_m - polyline_length_m; }
};

// One replanning step. Throws UsageError for bad options or a pose outside
// the area, Error for an area that does not overlap a non-empty map.
ReplanStep replan(const map::OccupancyMap& map, const VehiclePose& pose, Method method,
                  const AdaptiveOptions& options, GainMemo* memo = nullptr);
// The same, keeping what it can across the calls of one survey.
ReplanStep replan(const map::OccupancyMap& map, const VehiclePose& pose, Method method,
                  const AdaptiveOptions& options, ReplanCache& cache);

// The planner's variant and every option its path depends on, as one line
// of key=value words (for logs and notes).
std::string describe(Method method, const AdaptiveOptions& options);

// The "explain" table: x_m, y_m, kind (vehicle | frontier | goal |
// chosen_goal), cluster, rank, rugosity, path_length_m, cells, then the A*
// terms of the chosen path (astar_length_m, gain_term_m, gain_sum_nats, cost,
// paper_cost), filled only on the chosen_goal row, and the variant
// (describe()), filled only on the vehicle row. One row for the vehicle,
// one a frontier cell, one a cluster goal; empty fields where a column does
// not apply.
void write_explain(std::ostream& out, const ReplanStep& step, const VehiclePose& pose);

}  // namespace auvsurvey::planning
