#include "auvsurvey/planning/adaptive.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>

#include "adaptive_detail.hpp"
#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/core/pose.hpp"
#include "auvsurvey/planning/path_quality.hpp"

// One replanning step of the frontier planners (proposed, fb): the 2D maps,
// the frontiers and their ranking, A* to the first-ranked goal, and the path
// shaped from its corners; each part lives in its own file (adaptive_detail.hpp).

namespace auvsurvey::planning {

using namespace detail;
using metrics::ColumnState;

namespace detail {

// Octile distance in cells between (i0, j0) and (i1, j1).
double octile(long long di, long long dj) {
  const double a = static_cast<double>(std::llabs(di)), b = static_cast<double>(std::llabs(dj));
  return std::max(a, b) + (kSqrt2 - 1.0) * std::min(a, b);
}

bool in_area(const Area& a, double x, double y) {
  return x >= a.min.x() && x <= a.max.x() && y >= a.min.y() && y <= a.max.y();
}

std::size_t cell_of(const metrics::Lattice& g, const std::vector<unsigned char>& inside, double x, double y) {
  auto index = [](double v, double v0, double cell, std::size_t n) {
    const double k = std::floor((v - v0) / cell);
    return static_cast<long long>(std::clamp(k, 0.0, static_cast<double>(n) - 1.0));
  };
  long long i = index(x, g.x_min, g.cell, g.nx), j = index(y, g.y_min, g.cell, g.ny);
  // A cell straddling the area's far edge has its centre outside; its inner
  // neighbour holds the position then.
  while (i > 0 && !inside[static_cast<std::size_t>(j) * g.nx + static_cast<std::size_t>(i)]) --i;
  while (j > 0 && !inside[static_cast<std::size_t>(j) * g.nx + static_cast<std::size_t>(i)]) --j;
  return static_cast<std::size_t>(j) * g.nx + static_cast<std::size_t>(i);
}

}  // namespace detail

const char* method_name(Method method) { return method == Method::proposed ? "proposed" : "fb"; }

RankRugosity parse_rank_rugosity(const std::string& name) {
  if (name == "beyond") return RankRugosity::beyond;
  if (name == "frontier") return RankRugosity::frontier;
  throw UsageError("unknown frontier rugosity '" + name + "' (beyond or frontier)");
}

std::optional<double> parse_rank_tolerance(const std::string& text) {
  if (text == "auto") return std::nullopt;
  std::size_t used = 0;
  double value = kNaN;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !(value >= 0.0) || !finite(value))
    throw UsageError("rank tolerance '" + text + "' is neither auto nor a non-negative rugosity difference");
  return value;
}

metrics::InfoGainOptions AdaptiveOptions::default_gain_options() {
  metrics::InfoGainOptions g;
  g.stride = 8;
  g.method = metrics::GainMethod::footprint;
  return g;
}

void AdaptiveOptions::validate() const {
  const Area& a = area;
  if (!finite(a.min.x()) || !finite(a.max.x()) || !finite(a.min.y()) || !finite(a.max.y()))
    throw UsageError("area: coordinates must be finite");
  if (!(a.max.x() > a.min.x()) || !(a.max.y() > a.min.y())) throw UsageError("area: needs x_min < x_max and y_min < y_max");
  if (!(cell > 0.0) || !finite(cell)) throw UsageError("planning cell must be positive and finite");
  if (!(gain_cell > 0.0) || !finite(gain_cell)) throw UsageError("gain cell must be positive and finite");
  if (a.max.x() - a.min.x() < cell || a.max.y() - a.min.y() < cell)
    throw UsageError("area must be at least one planning cell (" + human_number(cell) + " m) on each side");
  if ((a.max.x() - a.min.x()) / cell * ((a.max.y() - a.min.y()) / cell) > 1e8)
    throw UsageError("area holds more than 1e8 planning cells; use a larger cell");
  if (!(alpha > 0.0) || !finite(alpha)) throw UsageError("alpha (weight of length) must be positive and finite");
  if (!(beta >= 0.0) || !finite(beta)) throw UsageError("beta (weight of gain) must be non-negative and finite");
  if (!(update_period_m > 0.0) || !finite(update_period_m))
    throw UsageError("update period must be a positive number of metres");
  if (!(rugosity_window_m > 0.0) || rugosity_window_m > 1e4) throw UsageError("rugosity window must be in (0, 10 km]");
  if (!(altitude > 0.0) || altitude > 1000.0) throw UsageError("altitude must be in (0, 1000] m");
  if (!(surface_radius >= 0.0) || surface_radius > 100.0) throw UsageError("surface radius must be in [0, 100] m");
  if (!finite(unknown_surface_z)) throw UsageError("unknown-surface z must be finite");
  if (!(turn_radius >= 0.0) || !finite(turn_radius)) throw UsageError("turning radius must be non-negative and finite");
  if (!(step > 0.0) || !finite(step)) throw UsageError("waypoint step must be positive and finite");
  if (update_period_m / step > 1e7) throw UsageError("update period / step would need over 1e7 waypoints");
  if (min_cluster_cells < 1) throw UsageError("minimum cluster size must be at least one cell");
  if (!(segment_m >= 0.0) || !finite(segment_m)) throw UsageError("frontier segment must be a non-negative length");
  if (!(rank_distance_m >= 0.0) || !finite(rank_distance_m))
    throw UsageError("rank distance must be a non-negative length");
  if (rank_tolerance && (!(*rank_tolerance >= 0.0) || !finite(*rank_tolerance)))
    throw UsageError("rank tolerance must be a non-negative rugosity difference");
  if (!(overlap >= 0.0) || !(overlap < 1.0)) throw UsageError("lane overlap must be in [0, 1)");
  observed.validate();
  gain.validate();
}

namespace {

ReplanStep replan_step(const map::OccupancyMap& map, const VehiclePose& pose, Method method,
                       const AdaptiveOptions& options, GainMemo* memo,
                       const std::function<const PlanningMaps&()>& get_maps,
                       const std::function<const std::vector<double>&(const PlanningMaps&)>& get_footprint) {
  options.validate();
  if (!finite(pose.x) || !finite(pose.y) || !finite(pose.yaw)) throw UsageError("start pose must be finite");
  if (!in_area(options.area, pose.x, pose.y))
    throw UsageError("start " + human_number(pose.x) + "," + human_number(pose.y) +
                     " lies outside the area " + human_number(options.area.min.x()) + "," +
                     human_number(options.area.min.y()) + "," + human_number(options.area.max.x()) + "," +
                     human_number(options.area.max.y()));
  ReplanStep step;
  step.variant = describe(method, options);
  step.rank_tolerance_auto = method == Method::proposed && !options.rank_tolerance;
  auto t0 = Clock::now();
  const PlanningMaps& maps = get_maps();
  step.timings.maps_s = seconds_since(t0);
  const metrics::Lattice& g = maps.lattice;
  step.lattice = g;
  const std::size_t nx = g.nx, n = g.size();

  const std::vector<double> surface = local_top_surface(maps, options.surface_radius);

  t0 = Clock::now();
  const std::size_t start = cell_of(g, maps.inside, pose.x, pose.y);
  const auto waypoint_at = [&](double x, double y, double yaw, double s) {
    Waypoint w;
    w.position = Eigen::Vector3d(x, y, surface[cell_of(g, maps.inside, x, y)] + options.altitude);
    w.yaw = std::remainder(yaw, 2.0 * M_PI);
    w.s = s;
    return w;
  };
  bool any_observed = false;
  for (std::size_t k = 0; k < n && !any_observed; ++k)
    any_observed = maps.target[k] && maps.state[k] == ColumnState::observed;
  if (!any_observed) {
    // Seed: nothing is camera-observed yet, so the vehicle's own cell is the frontier.
    FrontierCluster seed;
    seed.cells = {start};
    seed.goal_cell = start;
    seed.goal = Eigen::Vector2d(g.x_of(start % nx), g.y_of(start / nx));
    seed.rugosity = maps.rugosity[start];
    step.clusters.push_back(seed);
    step.chosen = 0;
    step.seeded = true;
    step.grid_path.cells = {start};
    step.timings.frontiers_s = seconds_since(t0);
    // Explore straight ahead from the start, as far as the period and the area allow.
    const Eigen::Vector2d p(pose.x, pose.y), d(std::cos(pose.yaw), std::sin(pose.yaw));
    const double ahead = std::min(options.update_period_m, 0.999999 * reach_in_area(options.area, p, d));
    step.path = fly({p, p + ahead * d}, pose, options, step, waypoint_at);
    return step;
  }
  const auto segment_cells =
      options.segment_m > 0.0 ? static_cast<std::size_t>(std::max(1.0, std::round(options.segment_m / g.cell))) : 0;
  step.clusters = find_frontiers(g, maps.target, maps.state, options.min_cluster_cells, segment_cells);

  step.rank_tolerance = rank_frontiers(step.clusters, maps, start, pose, method, options);
  step.timings.frontiers_s = seconds_since(t0);
  if (step.clusters.empty()) {
    step.done = true;
    step.reason = "no frontier left in the area";
    return step;
  }

  // A* with lazily evaluated gain.
  const std::vector<Eigen::Vector3d> rays = metrics::view_rays(options.gain.camera, options.gain.stride);
  step.gain_max_nats = static_cast<double>(rays.size()) * kLn2;
  const double beta = method == Method::fb ? 0.0 : options.beta;
  // Views every gain_cell metres: a planning cell takes the gain of the view
  // at the centre of the gain cell that holds its centre.
  GainMemo local;
  GainMemo& gains = memo ? *memo : local;
  gains.follow(map, options.gain.max_range);
  double gain_seconds = 0.0, astar_seconds = 0.0;
  std::size_t views_cast = 0;
  const bool exact = options.gain.method == metrics::GainMethod::exact;
  const std::vector<double>* footprint = nullptr;
  if (!exact && beta != 0.0) {
    const auto tg = Clock::now();
    footprint = &get_footprint(maps);
    gain_seconds += seconds_since(tg);
  }
  auto gain_fraction = [&](std::size_t k) {
    if (footprint) return (*footprint)[k];
    const auto tg = Clock::now();
    const double gc = options.gain_cell;
    const double vx = options.area.min.x() + (std::floor((g.x_of(k % nx) - options.area.min.x()) / gc) + 0.5) * gc;
    const double vy = options.area.min.y() + (std::floor((g.y_of(k / nx) - options.area.min.y()) / gc) + 0.5) * gc;
    const Eigen::Vector3d position(vx, vy, surface[cell_of(g, maps.inside, vx, vy)] + options.altitude);
    double fraction = 1.0;  // an empty map: every ray meets nothing
    if (const auto cached = gains.find(position.x(), position.y(), position.z())) {
      fraction = *cached;
    } else if (!map.empty()) {
      if (!map.addressable(position)) throw Error("gain view at " + human_number(position.x()) + "," +
                                                  human_number(position.y()) +
                                                  " lies outside the map's addressable cube");
      const metrics::ViewGain v =
          metrics::view_gain(map, downward_camera_pose(position, 0.0), rays, options.gain.max_range);
      fraction = v.gain_nats / step.gain_max_nats;
      gains.store(position.x(), position.y(), position.z(), fraction);
      ++views_cast;
    }
    gain_seconds += seconds_since(tg);
    return fraction;
  };

  // The search to the goal of cluster r: `step` with its search fields set.
  auto search_to = [&](std::size_t r) {
    ReplanStep trial = step;
    trial.chosen = r;
    const FrontierCluster& target = trial.clusters[r];
    const auto ta = Clock::now();
    const double gain_before = gain_seconds;
    trial.grid_path = astar(g, maps.inside, start, target.goal_cell, options.alpha, beta, gain_fraction);
    astar_seconds += seconds_since(ta) - (gain_seconds - gain_before);
    const GridPath& gp = trial.grid_path;
    if (gp.cells.empty()) throw Error("no path inside the area to the chosen frontier (internal error)");
    if (beta != 0.0) {
      double fractions = 0.0;
      for (std::size_t s = 1; s < gp.cells.size(); ++s) fractions += gp.gain_fractions[s];
      trial.gain_sum_nats = fractions * trial.gain_max_nats;
      trial.paper_cost = (options.alpha + beta) * gp.length_m - beta * g.cell * fractions;
    } else {
      trial.gain_sum_nats = kNaN;
      trial.paper_cost = options.alpha * gp.length_m;
    }
    return trial;
  };
  // The searched step's path, leaving by `turn`.
  auto shape = [&](const ReplanStep& searched, FirstTurn turn) {
    ReplanStep trial = searched;
    const FrontierCluster& target = trial.clusters[*trial.chosen];
    const GridPath& gp = trial.grid_path;
    // Polyline from the vehicle's exact position through the cell centres.
    std::vector<Eigen::Vector2d> pts{{pose.x, pose.y}};
    for (std::size_t s = 1; s < gp.cells.size(); ++s)
      pts.emplace_back(g.x_of(gp.cells[s] % nx), g.y_of(gp.cells[s] / nx));
    std::vector<Eigen::Vector2d> corners = simplified_corners(pts, 0.5 * g.cell);
    double to_goal = 0.0;
    for (std::size_t k = 1; k < corners.size(); ++k) to_goal += (corners[k] - corners[k - 1]).norm();

    // Across the frontier: on from the goal along the frontier's outward normal
    // near the goal, for what is left of the update period, so the camera sees
    // what lies beyond.
    Eigen::Vector2d normal = outward_normal(target, maps);
    if (normal.norm() < 1e-9) normal = corners.back() - corners.front();
    if (normal.norm() < 1e-9) normal = Eigen::Vector2d(std::cos(pose.yaw), std::sin(pose.yaw));
    normal.normalize();
    // On along the frontier, one lane over, or straight across it: whichever
    // turns least from the heading the vehicle arrives with (the last leg's,
    // or the vehicle's own when it is at the goal). Along the frontier the
    // lane's centre lies lane_spacing - half a footprint beyond the frontier's
    // edge (half a cell beyond the goal's centre), so the footprint overlaps the
    // ground seen by `overlap` of its width, as the lawnmower's lanes do.
    Eigen::Vector2d arrive(std::cos(pose.yaw), std::sin(pose.yaw));
    if (corners.size() >= 2 && (corners.back() - corners[corners.size() - 2]).norm() > 0.5 * g.cell)
      arrive = (corners.back() - corners[corners.size() - 2]).normalized();
    Eigen::Vector2d direction = normal;
    Eigen::Vector2d entry = corners.back();
    if (options.lanes) {
      const Eigen::Vector2d tangent(-normal.y(), normal.x());
      const Eigen::Vector2d along = tangent.dot(arrive) >= 0.0 ? tangent : Eigen::Vector2d(-tangent);
      if (along.dot(arrive) > normal.dot(arrive) + 1e-9) {
        const sensors::CameraModel& cam = options.gain.camera;
        const double half = options.altitude * 0.5 * static_cast<double>(cam.width) / cam.fx;
        const double offset = std::max(0.0, 0.5 * g.cell + 2.0 * half * (1.0 - options.overlap) - half);
        const Eigen::Vector2d p = corners.back() + offset * normal;
        if (in_area(options.area, p.x(), p.y())) {
          direction = along;
          entry = p;
        }
      }
    }
    trial.beyond_direction = direction;
    const double beyond = std::min(std::max(0.0, options.update_period_m - to_goal - (entry - corners.back()).norm()),
                                   0.999999 * reach_in_area(options.area, entry, direction));
    // Corners closer than 2 R to their neighbours would make Dubins loops.
    corners = thin_corners(corners, options.turn_radius);
    if ((entry - corners.back()).norm() > 1e-9) corners.push_back(entry);
    if (beyond > 1e-9) corners.push_back(corners.back() + beyond * direction);
    trial.path = fly(corners, pose, options, trial, waypoint_at, turn);
    return std::make_pair(trial, corners);
  };
  // The whole of a step's path, uncut: a path whose first period closes no
  // loop can still lead the vehicle into a hook of its track that the next
  // step cannot leave without crossing.
  AdaptiveOptions uncut = options;
  uncut.update_period_m = std::numeric_limits<double>::max();
  auto whole_path = [&](const std::vector<Eigen::Vector2d>& corners, FirstTurn turn) {
    ReplanStep scratch;
    return fly(corners, pose, uncut, scratch, waypoint_at, turn);
  };

  // The first-ranked goal by the shortest approach, unless that closes a
  // loop over the recent track: then its other approaches, then the next
  // goals' (AdaptiveOptions::avoid_loops).
  // A loop is not traded for a sharp turn (one the vehicle cannot fly): an
  // approach counts only with no more of them than the first one has.
  std::optional<ReplanStep> flown;
  std::size_t tried = 0;
  bool loop_free = false;
  const std::size_t goals = options.avoid_loops ? std::min(step.clusters.size(), kLoopFreeGoals) : 1;
  for (std::size_t r = 0; r < goals && !loop_free; ++r) {
    const ReplanStep searched = search_to(r);
    for (const FirstTurn turn : {FirstTurn::towards, FirstTurn::away, FirstTurn::ahead}) {
      auto [trial, corners] = shape(searched, turn);
      ++tried;
      loop_free = !options.avoid_loops ||
                  ((!flown || trial.sharp_turns <= flown->sharp_turns) &&
                   !closes_loop(pose.track, whole_path(corners, turn), options.turn_radius));
      if (loop_free || !flown) flown = std::move(trial);  // the first is flown when every one loops
      if (loop_free || !options.avoid_loops) break;
    }
  }
  if (!loop_free) {
    // Every approach to every goal tried loops (a vehicle boxed in by its
    // track and the area's edge): straight on, as far as the period and the
    // area allow, where that loops not, and replan from there.
    ReplanStep ahead = step;
    ahead.chosen.reset();
    ahead.straight_on = true;
    const Eigen::Vector2d p(pose.x, pose.y), d(std::cos(pose.yaw), std::sin(pose.yaw));
    const double length = std::min(options.update_period_m, 0.999999 * reach_in_area(options.area, p, d));
    if (length > 2.0 * options.step) {
      ahead.path = fly({p, p + length * d}, pose, options, ahead, waypoint_at);
      ++tried;
      if (ahead.sharp_turns <= flown->sharp_turns && !closes_loop(pose.track, ahead.path, options.turn_radius)) {
        flown = std::move(ahead);
        loop_free = true;
      }
    }
  }
  step = std::move(*flown);
  step.loop_kept = !loop_free;
  step.approaches_tried = tried;
  step.views_cast = views_cast;
  step.timings.gain_s = gain_seconds;
  step.timings.astar_s = astar_seconds;
  return step;
}

}  // namespace

ReplanStep replan(const map::OccupancyMap& map, const VehiclePose& pose, Method method,
                  const AdaptiveOptions& options, GainMemo* memo) {
  PlanningMaps maps;
  std::vector<double> footprint;
  return replan_step(
      map, pose, method, options, memo,
      [&]() -> const PlanningMaps& { return maps = planning_maps(map, options); },
      [&](const PlanningMaps& m) -> const std::vector<double>& { return footprint = footprint_fractions(map, options, m); });
}

ReplanStep replan(const map::OccupancyMap& map, const VehiclePose& pose, Method method,
                  const AdaptiveOptions& options, ReplanCache& cache) {
  return replan_step(
      map, pose, method, options, &cache.memo_,
      [&]() -> const PlanningMaps& {
        return cached_maps(map, options, cache.maps_, cache.tile_valid_, cache.changes_, cache.key_, cache.stats_);
      },
      [&](const PlanningMaps& m) -> const std::vector<double>& {
        const std::string key = cache.key_ + " " + gain_key(options);
        // Any change in the map, or another map (the cursor's nullopt), makes
        // the whole lattice's fractions anew (milliseconds).
        const auto changed = cache.gain_changes_.changes(map);
        if (!cache.gain_valid_ || !changed || !changed->empty() || cache.gain_key_ != key) {
          cache.gain_key_ = key;
          cache.gain_fraction_ = footprint_fractions(map, options, m);
          cache.gain_valid_ = true;
          ++cache.stats_.gain_maps;
        }
        return cache.gain_fraction_;
      });
}

void ReplanCache::clear() { *this = ReplanCache{}; }

}  // namespace auvsurvey::planning
