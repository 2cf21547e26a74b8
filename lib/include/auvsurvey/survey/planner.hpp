#pragma once
// The planners the survey loop can fly, behind one interface: each call hands
// the loop the waypoints to fly from the vehicle's pose until the next
// replanning step. The loop flies at most one update period (metres) of what
// it is given and then asks again, so a static pattern is cut into chunks and
// an adaptive planner replans from the map as it is then.

#include <Eigen/Core>
#include <memory>
#include <string>

#include "auvsurvey/map/occupancy_map.hpp"
#include "auvsurvey/core/path.hpp"
#include "auvsurvey/planning/adaptive.hpp"
#include "auvsurvey/planning/informed.hpp"
#include "auvsurvey/planning/patterns.hpp"

namespace auvsurvey::survey {

enum class Method { proposed, fb, informed, zamboni, spiral, lawnmower };

// "proposed", "fb", "informed", "zamboni", "spiral", "lawnmower"; UsageError otherwise.
Method parse_method(const std::string& text);
const char* method_name(Method method);
bool is_adaptive(Method method);

struct VehicleState {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  double yaw = 0.0;  // radians counter-clockwise from +x
};

struct PlanStep {
  Path path;  // from the vehicle's position; s_m from 0
  bool done = false;    // nothing left to fly (pattern flown, no frontier left)
};

class Planner {
 public:
  virtual ~Planner() = default;
  // The waypoints to fly next, from the vehicle's pose over the map as it
  // is; `flown` is the path flown so far (s along it), which the adaptive
  // planners read to keep from looping over their recent track.
  virtual PlanStep next(const map::OccupancyMap& map, const VehicleState& vehicle, const Path& flown) = 0;
  // What next() depends on besides the map and the vehicle's pose, as bytes
  // for a survey checkpoint (survey/checkpoint.hpp), and back into a planner
  // made with the same options: a pattern's position along its path, the
  // informed planner's prior. Caches are left out: the adaptive planners'
  // ReplanCache gives the same path fresh as warm (planning/adaptive.hpp).
  // load_state throws Error on bytes that are not such a state.
  virtual std::string save_state() const { return {}; }
  virtual void load_state(const std::string& bytes);
};

struct PlannerOptions {
  Area area;          // the survey area, world metres
  std::shared_ptr<const io::PolygonArea> polygon;  // a survey polygon inside it; nullptr: none
  double lane_spacing = 2.77;   // static patterns: camera footprint at altitude, less the overlap
  double turn_radius = 1.5;     // metres
  double step = 0.5;            // largest distance between waypoints, metres
  double update_period_m = 10;  // metres flown between replanning steps
  // proposed, fb: planning::replan's options (cell, alpha, beta, rugosity
  // window, gain camera); area, update period, turning radius and step are
  // taken from the fields above.
  planning::AdaptiveOptions adaptive;
  // informed: its own options (segment, 2-opt span, correction block); the
  // base options are the adaptive ones above, the lanes' spacing lane_spacing.
  planning::InformedOptions informed;
  void validate() const;        // throws UsageError naming the bad parameter
};

// The planner's variant and every option its path depends on, as one line
// of key=value words (survey's log, its planner column).
std::string describe(Method method, const PlannerOptions& options);

// A static pattern over the area (lawnmower, zamboni; spiral: outward from
// the start), reached from the start pose by the shortest Dubins path to its
// first waypoint; each call returns the next update period of it.
std::unique_ptr<Planner> make_pattern_planner(planning::Pattern pattern, const PlannerOptions& options,
                                              const VehicleState& start);

// The planner of `method`: a pattern, planning::replan (proposed, fb) every
// step with one ReplanCache kept across steps, or planning::plan_informed
// every step, with the map's rugosity at its first step as the prior's.
std::unique_ptr<Planner> make_planner(Method method, const PlannerOptions& options, const VehicleState& start);

}  // namespace auvsurvey::survey
