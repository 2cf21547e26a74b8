#pragma once
// informed: a camera-pass planner beyond the paper that plans the whole pass
// over the prior's fast-rugosity map. A frontier planner (proposed, fb) can
// only grow the camera-observed region from where the vehicle is, so it flies
// over whatever lies next to it; the sonar prior shows from the outset where
// the rough ground is, and this planner goes there.
//
// One step (stateless: same map, pose, prior and options, same plan):
//  1. 2D maps. The planning lattice's column state and fast rugosity R, as the
//     adaptive planners read them (planning_maps).
//  2. Value. A cell not yet camera-observed is worth v = max(R - R_flat, 0)
//     square metres of rugosity excess a square metre, R_flat the rugosity
//     of the smoothest quarter of the unobserved cells (flat ground as the
//     map's sensor reports it: a sonar prior gives sand about 1.04, and
//     without the floor that noise would be a third of a reef's value).
//     The prior's rugosity error
//     concentrates where the prior is roughest (the prior-fidelity benchmark:
//     the quarter of windows the prior ranks roughest holds about 0.9 of its
//     error), so the rugosity in excess of flat ground stands for the error a
//     camera pass removes there. Cells of no rugosity (no prior) take the mean
//     value of those that have one (1 when none has: without a prior every
//     cell is worth the same, and the plan is a nearest-first coverage).
//     Camera-observed cells are worth 0.
//  3. Disagreement. With the prior's own rugosity (the map's at the first
//     step), blocks of correction_block_m compare what the camera measured
//     with what the prior predicted on the cells the camera has observed:
//     rho = sum(R_camera - 1)+ / sum(R_prior - 1)+ in the block, divided by
//     the median of that ratio over the blocks (the camera resolves finer
//     relief everywhere; only the relative disagreement says the prior is
//     wrong there), clamped to [1/4, 4], scales the values of the block's cells
//     still unobserved. A block needs a quarter of its cells observed.
//  4. Lanes and segments. Lanes along the area's longer side (or `axis`),
//     lane_spacing apart (the camera's across-track footprint at the altitude
//     less the overlap, as the lawnmower's), the outer lanes half a spacing in
//     from the edges, each cut into segments of segment_m (the last ones
//     shorter). A segment's value is the sum over the cells of its strip (one
//     lane spacing wide) of v times the cell area. Lanes end the turning
//     radius inside the area's edges; a turn swings at most two turning radii
//     off a lane, so it stays within one radius of the area along the lanes
//     and within 2 R - spacing / 2 across them.
//  5. Order (an orienteering problem: a budget, and more ground of value than
//     it can cover). Greedy by ratio: from the vehicle's pose, the segment
//     (either direction) of the highest value / (transit + segment length),
//     transit the shortest Dubins path to its start heading along the lane
//     (0 when it continues the lane); then from its end, until no segment of
//     value is left or the plan reaches horizon_m. A segment is a candidate
//     while min_unobserved of its cells are not camera-observed, so the plan
//     never re-flies observed ground except in transit. Then 2-opt: a run of
//     the plan no longer than two_opt_span_m is reversed (its segments flown
//     the other way) where that shortens the two transits at its ends (the
//     ones inside keep their lengths: a Dubins path reversed is one, but for
//     the joins, which are found again). The span
//     keeps the gain-first order of the greedy pass: a move reorders only
//     ground the vehicle covers within that distance. A TSP solver (Boost's
//     metric_tsp_approx) does not fit: it must visit every node and ignores
//     value, while a survey's budget covers a part of the area.
//  6. Path. Transits as Dubins paths, segments straight, sampled at `step`;
//     z at altitude above the local top surface (local_top_surface). The step
//     returns the plan's first update_period_m (the survey loop replans
//     there); the whole plan is kept in `whole`.

#include <cstddef>
#include <limits>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "auvsurvey/map/occupancy_map.hpp"
#include "auvsurvey/planning/adaptive.hpp"
#include "auvsurvey/core/path.hpp"
#include "auvsurvey/planning/patterns.hpp"

namespace auvsurvey::planning {

struct InformedOptions {
  // Area, planning cell, rugosity window and top, altitude, surface radius,
  // turning radius, step, update period, overlap, camera (gain.camera: its
  // footprint spaces the lanes) and the observed rule; the frontier and gain
  // options are not used.
  AdaptiveOptions base;
  LaneAxis axis = LaneAxis::automatic;  // automatic: along the longer side
  double lane_spacing = 0.0;            // metres; 0: the camera footprint at the altitude, less the overlap
  double segment_m = 4.0;               // length of a lane segment, metres
  double min_unobserved = 0.25;         // share of a segment's cells not observed for it to be flown
  double two_opt_span_m = 60.0;         // longest run of the plan a 2-opt move reverses, metres; 0: no 2-opt
  double correction_block_m = 8.0;      // disagreement blocks, metres; 0: no correction
  double horizon_m = std::numeric_limits<double>::infinity();  // plan at most this much path, metres

  void validate() const;  // throws UsageError naming the bad parameter
  // The lane spacing used: lane_spacing, or the camera footprint's.
  double spacing() const;
};

struct LaneSegment {
  std::size_t lane = 0;                          // from the low edge across the lanes
  Eigen::Vector2d a = Eigen::Vector2d::Zero();   // low end on the lane's centre line
  Eigen::Vector2d b = Eigen::Vector2d::Zero();   // high end
  double value_m2 = 0.0;                         // rugosity excess still unobserved in its strip
  double unobserved = 0.0;                       // share of its strip's cells not camera-observed
  double length() const { return (b - a).norm(); }
};

struct PlannedSegment {
  std::size_t segment = 0;   // index into InformedStep::segments
  bool forward = true;       // flown from a to b
  double transit_m = 0.0;    // Dubins transit from the previous segment's end (or the vehicle)
  double join_m = 0.0;       // how far along the lane the transit joins it (no loop to meet its start)
  double start_s_m = 0.0;    // path length where the vehicle joins the lane
};

struct InformedStep {
  Path path;                              // the first update period of the plan; empty when done
  Path whole;                             // the whole plan
  bool done = false;                      // no segment of value left
  std::string reason;                     // a short sentence when done
  std::vector<LaneSegment> segments;      // every segment of the area
  std::vector<PlannedSegment> plan;       // in flying order
  double lane_spacing_m = 0.0;
  double plan_length_m = 0.0;             // the whole plan, transits included
  double transit_m = 0.0;                 // of which in transit
  double planned_value_m2 = 0.0;          // the value of the planned segments
  std::size_t two_opt_moves = 0;
  std::size_t corrected_blocks = 0;       // blocks whose values the camera's disagreement scaled
  double camera_to_prior = 0.0;           // the median block ratio of step 3 (NaN: no correction)
  double flat_rugosity = 1.0;             // R_flat of step 2
  double maps_s = 0.0, plan_s = 0.0;      // seconds: 2D maps, value + order + path
};

// The rugosity of the planning lattice that a step compares the camera's
// with: the map's as it is before the camera pass; empty where it knows no
// surface (no prior, nothing to compare).
std::vector<double> prior_rugosity(const map::OccupancyMap& prior, const InformedOptions& options,
                                   ReplanCache* cache = nullptr);

// One step. `prior_rugosity` (optional) is the rugosity of the planning
// lattice before the camera pass (planning_maps of the prior map, same
// options); without it there is no disagreement correction. `cache` keeps
// the 2D maps across the steps of one survey (optional). A pose may lie up
// to two turning radii outside the area (where a turn swings out). Throws
// UsageError for bad options or a pose farther out, Error for an area that
// does not overlap a non-empty map.
InformedStep plan_informed(const map::OccupancyMap& map, const VehiclePose& pose, const InformedOptions& options,
                           const std::vector<double>* prior_rugosity = nullptr, ReplanCache* cache = nullptr);

// The options the plan depends on, as one line of key=value words.
std::string describe(const InformedOptions& options);

// The "explain" table of a step: one row a planned segment in flying order:
// order, lane, x0_m, y0_m, x1_m, y1_m (as flown), value_m2, unobserved,
// transit_m, join_m, start_s_m.
void write_informed_explain(std::ostream& out, const InformedStep& step);

}  // namespace auvsurvey::planning
