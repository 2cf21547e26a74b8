#include "auvsurvey/planning/informed.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/planning/dubins.hpp"

namespace auvsurvey::planning {

namespace {

using Clock = std::chrono::steady_clock;
using metrics::ColumnState;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
bool finite(double v) { return std::isfinite(v); }

// A plan holds one segment a few metres of lane: past this many segments the
// greedy order's n^2 Dubins paths take minutes; a larger segment helps.
constexpr std::size_t kMaxSegments = 200000;
// A transit that turns more than this is a loop (a U-turn between lanes
// closer than two turning radii turns a little over pi).
constexpr double kLoopRad = 1.5 * M_PI;

// The lanes' geometry: u along them, v across.
struct LaneFrame {
  bool along_y = false;
  double u_min = 0.0, u_max = 0.0, v_min = 0.0, spacing = 0.0;
  std::size_t lanes = 0;
  Eigen::Vector2d point(double u, double v) const { return along_y ? Eigen::Vector2d(v, u) : Eigen::Vector2d(u, v); }
  double heading(bool forward) const {
    const double up = along_y ? 0.5 * M_PI : 0.0;
    return forward ? up : up + M_PI;
  }
};

LaneFrame lane_frame(const InformedOptions& o) {
  const Area& a = o.base.area;
  LaneFrame f;
  f.along_y = a.max.y() - a.min.y() > a.max.x() - a.min.x();
  if (o.axis == LaneAxis::x) f.along_y = false;
  if (o.axis == LaneAxis::y) f.along_y = true;
  const double u0 = f.along_y ? a.min.y() : a.min.x(), u1 = f.along_y ? a.max.y() : a.max.x();
  const double v0 = f.along_y ? a.min.x() : a.min.y(), v1 = f.along_y ? a.max.x() : a.max.y();
  // Lane ends a turning radius in, so that a turn at an end stays near the area.
  const double margin = std::min(o.base.turn_radius, 0.25 * (u1 - u0));
  f.u_min = u0 + margin;
  f.u_max = u1 - margin;
  f.v_min = v0;
  f.lanes = static_cast<std::size_t>(std::max(1.0, std::ceil((v1 - v0) / o.spacing() - 1e-9)));
  f.spacing = (v1 - v0) / static_cast<double>(f.lanes);
  return f;
}

Pose2 pose_at(const Eigen::Vector2d& p, double yaw) { return {p.x(), p.y(), yaw}; }

// The shortest path between poses: none when the second continues the
// first; straight with no turning radius.
DubinsPath transit_path(const Pose2& from, const Pose2& to, double radius) {
  DubinsPath path;
  path.start = from;
  const double gap = std::hypot(to.x - from.x, to.y - from.y);
  if (gap < 1e-9 && std::abs(std::remainder(to.yaw - from.yaw, 2.0 * M_PI)) < 1e-9) return path;
  if (radius <= 0.0) {
    path.start.yaw = std::atan2(to.y - from.y, to.x - from.x);
    path.lengths = {gap, 0.0, 0.0};
    return path;
  }
  return shortest_dubins(from, to, radius);
}

struct Ends {
  Pose2 entry, exit;
};
Ends ends_of(const LaneSegment& s, const LaneFrame& f, bool forward) {
  const double yaw = f.heading(forward);
  return forward ? Ends{pose_at(s.a, yaw), pose_at(s.b, yaw)} : Ends{pose_at(s.b, yaw), pose_at(s.a, yaw)};
}

// How the vehicle joins a segment: the transit, and how far along the lane
// it joins. A lane start just behind the vehicle, or inside its turning
// circle (a replanning step starts wherever the last one was cut, a few
// centimetres off the arc it planned), is reached only by a full circle; the
// vehicle joins the lane further along instead, at the first of a few points
// up to two turning radii in that needs no loop (the camera's along-track
// footprint covers part of what it skips).
struct Join {
  DubinsPath transit;
  double join_m = 0.0;
  double length() const { return transit.length(); }
};
Join join(const Pose2& from, const LaneSegment& s, const LaneFrame& f, bool forward, double radius) {
  const Pose2 entry = ends_of(s, f, forward).entry;
  Join best{transit_path(from, entry, radius), 0.0};
  if (radius <= 0.0 || best.transit.turned_rad() <= kLoopRad) return best;
  const double c = std::cos(entry.yaw), sn = std::sin(entry.yaw);
  for (double k : {0.25, 0.5, 0.75, 1.0, 1.5, 2.0}) {
    const double t = k * radius;
    if (t >= s.length() - 1e-6) break;
    const Join j{transit_path(from, {entry.x + t * c, entry.y + t * sn, entry.yaw}, radius), t};
    if (j.transit.turned_rad() <= kLoopRad) return j;
  }
  return best;
}


// Values of the cells (step 2 and 3 of the header).
std::vector<double> cell_values(const PlanningMaps& maps, const InformedOptions& o,
                                const std::vector<double>* prior, InformedStep& step) {
  const std::size_t n = maps.lattice.size();
  std::vector<double> value(n, 0.0);
  // Flat ground as the map's sensors report it: the rugosity of the
  // smoothest quarter of the ground not yet observed (a sonar prior gives
  // flat sand about 1.04, not 1, at the planner's defaults).
  std::vector<double> known;
  for (std::size_t k = 0; k < n; ++k)
    if (maps.target[k] && maps.state[k] != ColumnState::observed && finite(maps.rugosity[k]))
      known.push_back(maps.rugosity[k]);
  double floor = 1.0;
  if (!known.empty()) {
    const auto quarter = known.begin() + static_cast<std::ptrdiff_t>(known.size() / 4);
    std::nth_element(known.begin(), quarter, known.end());
    floor = std::max(1.0, *quarter);
  }
  step.flat_rugosity = floor;
  double known_sum = 0.0;
  for (double r : known) known_sum += std::max(0.0, r - floor);
  const double fill = known.empty() ? 1.0 : known_sum / static_cast<double>(known.size());
  for (std::size_t k = 0; k < n; ++k) {
    if (!maps.target[k] || maps.state[k] == ColumnState::observed) continue;
    value[k] = finite(maps.rugosity[k]) ? std::max(0.0, maps.rugosity[k] - floor) : fill;
  }
  step.camera_to_prior = std::numeric_limits<double>::quiet_NaN();
  if (!prior || prior->size() != n || !(o.correction_block_m > 0.0)) return value;

  const metrics::Lattice& g = maps.lattice;
  const auto block_cells = static_cast<std::size_t>(std::max(1.0, std::round(o.correction_block_m / g.cell)));
  const std::size_t bnx = (g.nx + block_cells - 1) / block_cells, bny = (g.ny + block_cells - 1) / block_cells;
  std::vector<double> camera(bnx * bny, 0.0), predicted(bnx * bny, 0.0);
  std::vector<std::size_t> observed(bnx * bny, 0), cells(bnx * bny, 0);
  for (std::size_t k = 0; k < n; ++k) {
    if (!maps.inside[k]) continue;
    const std::size_t b = (k / g.nx / block_cells) * bnx + (k % g.nx) / block_cells;
    ++cells[b];
    if (maps.state[k] != ColumnState::observed || !finite(maps.rugosity[k]) || !finite((*prior)[k])) continue;
    const double c = std::max(0.0, maps.rugosity[k] - 1.0), p = std::max(0.0, (*prior)[k] - 1.0);
    camera[b] += c;
    predicted[b] += p;
    ++observed[b];
  }
  // The typical ratio: the median over the blocks the camera has seen
  // enough of (a pooled ratio would follow the block that errs most).
  std::vector<double> ratios;
  for (std::size_t b = 0; b < camera.size(); ++b)
    if (4 * observed[b] >= cells[b] && observed[b] > 0 && predicted[b] > 0.0) ratios.push_back(camera[b] / predicted[b]);
  if (ratios.empty()) return value;
  std::sort(ratios.begin(), ratios.end());
  const std::size_t mid = ratios.size() / 2;
  step.camera_to_prior = ratios.size() % 2 ? ratios[mid] : 0.5 * (ratios[mid - 1] + ratios[mid]);
  if (!(step.camera_to_prior > 0.0)) return value;
  std::vector<double> scale(bnx * bny, 1.0);
  for (std::size_t b = 0; b < scale.size(); ++b) {
    if (4 * observed[b] < cells[b] || observed[b] == 0 || !(predicted[b] > 0.0)) continue;
    scale[b] = std::clamp(camera[b] / predicted[b] / step.camera_to_prior, 0.25, 4.0);
    ++step.corrected_blocks;
  }
  for (std::size_t k = 0; k < n; ++k) value[k] *= scale[(k / g.nx / block_cells) * bnx + (k % g.nx) / block_cells];
  return value;
}

std::vector<LaneSegment> lane_segments(const PlanningMaps& maps, const LaneFrame& f, const InformedOptions& o,
                                       const std::vector<double>& value) {
  const double length = f.u_max - f.u_min;
  const auto pieces = static_cast<std::size_t>(std::max(1.0, std::ceil(length / o.segment_m - 1e-9)));
  if (pieces * f.lanes > kMaxSegments)
    throw UsageError("the area holds " + std::to_string(pieces * f.lanes) + " lane segments, more than " +
                     std::to_string(kMaxSegments) + "; use a longer segment");
  std::vector<LaneSegment> segments;
  segments.reserve(pieces * f.lanes);
  for (std::size_t lane = 0; lane < f.lanes; ++lane) {
    const double v = f.v_min + (static_cast<double>(lane) + 0.5) * f.spacing;
    for (std::size_t i = 0; i < pieces; ++i) {
      LaneSegment s;
      s.lane = lane;
      const double u0 = f.u_min + static_cast<double>(i) * o.segment_m;
      const double u1 = i + 1 == pieces ? f.u_max : std::min(f.u_max, u0 + o.segment_m);
      s.a = f.point(u0, v);
      s.b = f.point(u1, v);
      segments.push_back(s);
    }
  }
  // Each cell inside the area adds to the segment whose strip holds its centre
  // (strips one spacing wide across; along, the outer segments reach the
  // area's ends beyond the lane's).
  const metrics::Lattice& g = maps.lattice;
  std::vector<std::size_t> strip_cells(segments.size(), 0), open_cells(segments.size(), 0);
  const double cell_area = g.cell * g.cell;
  for (std::size_t k = 0; k < g.size(); ++k) {
    if (!maps.target[k]) continue;
    const double x = g.x_of(k % g.nx), y = g.y_of(k / g.nx);
    const double u = f.along_y ? y : x, v = f.along_y ? x : y;
    const auto lane = static_cast<std::size_t>(
        std::clamp(std::floor((v - f.v_min) / f.spacing), 0.0, static_cast<double>(f.lanes - 1)));
    const auto piece = static_cast<std::size_t>(
        std::clamp(std::floor((u - f.u_min) / o.segment_m), 0.0, static_cast<double>(pieces - 1)));
    const std::size_t s = lane * pieces + piece;
    ++strip_cells[s];
    if (maps.state[k] != ColumnState::observed) ++open_cells[s];
    segments[s].value_m2 += value[k] * cell_area;
  }
  for (std::size_t s = 0; s < segments.size(); ++s)
    segments[s].unobserved =
        strip_cells[s] ? static_cast<double>(open_cells[s]) / static_cast<double>(strip_cells[s]) : 0.0;
  return segments;
}

// Greedy by ratio (step 5).
std::vector<PlannedSegment> greedy_order(const std::vector<LaneSegment>& segments, const LaneFrame& f,
                                         const InformedOptions& o, const Pose2& start) {
  std::vector<std::size_t> open;
  for (std::size_t s = 0; s < segments.size(); ++s)
    if (segments[s].value_m2 > 0.0 && segments[s].unobserved >= o.min_unobserved && segments[s].length() > 1e-9)
      open.push_back(s);
  std::vector<PlannedSegment> plan;
  Pose2 at = start;
  double planned = 0.0;
  const double radius = o.base.turn_radius;
  while (!open.empty() && planned < o.horizon_m) {
    std::size_t best = 0;
    bool best_forward = true;
    double best_ratio = -1.0;
    Join best_join;
    for (std::size_t i = 0; i < open.size(); ++i) {
      const LaneSegment& s = segments[open[i]];
      for (bool forward : {true, false}) {
        // A transit is no shorter than the straight line to where it joins
        // the lane, at most two radii past the segment's entry, and
        // flown / (transit + flown) grows with flown (at most the length):
        // so value / (that line + length) bounds the ratio. Where the bound
        // cannot reach the best so far within the tie tolerance, the
        // comparison below cannot take the segment, and its Dubins paths
        // are not computed (the pick is the same; over a large site this
        // skips most of them).
        if (best_ratio > 0.0) {
          const Eigen::Vector2d& entry = forward ? s.a : s.b;
          const double line = std::max(0.0, std::hypot(entry.x() - at.x, entry.y() - at.y) -
                                                2.0 * std::max(radius, 0.0) - 1e-6);
          const double bound = s.value_m2 / (line + s.length());
          if (bound * (1.0 + 1e-9) < best_ratio * (1.0 - 1e-12)) continue;
        }
        const Join j = join(at, s, f, forward, radius);
        const double flown = s.length() - j.join_m;
        const double ratio = s.value_m2 * flown / s.length() / (j.length() + flown);
        // Ties (to rounding) go to the shorter transit, then to the lower index.
        if (ratio > best_ratio * (1.0 + 1e-12) ||
            (ratio >= best_ratio * (1.0 - 1e-12) && j.length() < best_join.length() - 1e-9)) {
          best = i;
          best_forward = forward;
          best_ratio = ratio;
          best_join = j;
        }
      }
    }
    const LaneSegment& s = segments[open[best]];
    plan.push_back({open[best], best_forward, best_join.length(), best_join.join_m, 0.0});
    planned += best_join.length() + s.length() - best_join.join_m;
    at = ends_of(s, f, best_forward).exit;
    open.erase(open.begin() + static_cast<std::ptrdiff_t>(best));
  }
  return plan;
}

// The transits of plan[from..to] (and of plan[to + 1]) flown after `at`.
void rejoin(std::vector<PlannedSegment>& plan, std::size_t from, std::size_t to, Pose2 at,
            const std::vector<LaneSegment>& segments, const LaneFrame& f, double radius) {
  for (std::size_t k = from; k <= std::min(to + 1, plan.size() - 1); ++k) {
    const Join j = join(at, segments[plan[k].segment], f, plan[k].forward, radius);
    plan[k].transit_m = j.length();
    plan[k].join_m = j.join_m;
    at = ends_of(segments[plan[k].segment], f, plan[k].forward).exit;
  }
}

// 2-opt within runs of at most span metres (step 5). Returns the moves made.
std::size_t two_opt(std::vector<PlannedSegment>& plan, const std::vector<LaneSegment>& segments, const LaneFrame& f,
                    const InformedOptions& o, const Pose2& start) {
  if (!(o.two_opt_span_m > 0.0) || plan.empty()) return 0;
  const double radius = o.base.turn_radius;
  auto exit = [&](const PlannedSegment& p) { return ends_of(segments[p.segment], f, p.forward).exit; };
  std::size_t moves = 0;
  for (int pass = 0; pass < 8; ++pass) {
    bool improved = false;
    for (std::size_t i = 0; i < plan.size(); ++i) {
      const Pose2 before = i == 0 ? start : exit(plan[i - 1]);
      double run = 0.0;
      for (std::size_t j = i; j < plan.size(); ++j) {
        run += (j > i ? plan[j].transit_m : 0.0) + segments[plan[j].segment].length();
        if (run > o.two_opt_span_m) break;
        const std::size_t last = std::min(j + 1, plan.size() - 1);
        double old_cost = 0.0;
        for (std::size_t k = i; k <= last; ++k) old_cost += plan[k].transit_m - plan[k].join_m;
        std::vector<PlannedSegment> trial(plan.begin() + static_cast<std::ptrdiff_t>(i),
                                          plan.begin() + static_cast<std::ptrdiff_t>(last) + 1);
        std::reverse(trial.begin(), trial.begin() + static_cast<std::ptrdiff_t>(j - i) + 1);
        for (std::size_t k = 0; k <= j - i; ++k) trial[k].forward = !trial[k].forward;
        rejoin(trial, 0, trial.size() - 1, before, segments, f, radius);
        double new_cost = 0.0;
        for (const PlannedSegment& p : trial) new_cost += p.transit_m - p.join_m;
        if (new_cost < old_cost - 1e-6) {
          std::copy(trial.begin(), trial.end(), plan.begin() + static_cast<std::ptrdiff_t>(i));
          ++moves;
          improved = true;
          break;
        }
      }
    }
    if (!improved) break;
  }
  return moves;
}

}  // namespace

void InformedOptions::validate() const {
  base.validate();
  if (!(lane_spacing >= 0.0) || !finite(lane_spacing)) throw UsageError("lane spacing must be 0 or a positive length");
  if (!(segment_m > 0.0) || !finite(segment_m)) throw UsageError("lane segment must be a positive length");
  if (!(min_unobserved > 0.0 && min_unobserved <= 1.0)) throw UsageError("unobserved share must be in (0, 1]");
  if (!(two_opt_span_m >= 0.0) || !finite(two_opt_span_m)) throw UsageError("2-opt span must be 0 or a positive length");
  if (!(correction_block_m >= 0.0) || !finite(correction_block_m))
    throw UsageError("correction block must be 0 or a positive length");
  if (!(horizon_m > 0.0)) throw UsageError("plan horizon must be a positive length");
  if (!(spacing() > 0.0) || !finite(spacing())) throw UsageError("lane spacing must be positive");
}

double InformedOptions::spacing() const {
  if (lane_spacing > 0.0) return lane_spacing;
  const sensors::CameraModel& cam = base.gain.camera;
  const double footprint = base.altitude * static_cast<double>(cam.width) / cam.fx;
  return footprint * (1.0 - base.overlap);
}

std::vector<double> prior_rugosity(const map::OccupancyMap& prior, const InformedOptions& options,
                                   ReplanCache* cache) {
  PlanningMaps own;
  const PlanningMaps& maps = cache ? cache->maps(prior, options.base) : (own = planning_maps(prior, options.base));
  return maps.any_surface ? maps.rugosity : std::vector<double>{};
}

InformedStep plan_informed(const map::OccupancyMap& map, const VehiclePose& pose, const InformedOptions& options,
                           const std::vector<double>* prior_rugosity, ReplanCache* cache) {
  options.validate();
  const Area& area = options.base.area;
  if (!finite(pose.x) || !finite(pose.y) || !finite(pose.yaw)) throw UsageError("start pose must be finite");
  // A turn swings out of the area by up to two turning radii (a replanning
  // step may start there); farther out is not a pose of this survey.
  const double slack = 2.0 * options.base.turn_radius + 1e-9;
  if (pose.x < area.min.x() - slack || pose.x > area.max.x() + slack || pose.y < area.min.y() - slack ||
      pose.y > area.max.y() + slack)
    throw UsageError("start " + human_number(pose.x) + "," + human_number(pose.y) + " lies outside the area " +
                     human_number(area.min.x()) + "," + human_number(area.min.y()) + "," + human_number(area.max.x()) +
                     "," + human_number(area.max.y()) + " (by more than two turning radii)");
  InformedStep step;
  auto t0 = Clock::now();
  PlanningMaps own;
  const PlanningMaps& maps = cache ? cache->maps(map, options.base) : (own = planning_maps(map, options.base));
  step.maps_s = seconds_since(t0);
  t0 = Clock::now();

  const LaneFrame frame = lane_frame(options);
  step.lane_spacing_m = frame.spacing;
  const std::vector<double> value = cell_values(maps, options, prior_rugosity, step);
  step.segments = lane_segments(maps, frame, options, value);
  const Pose2 start{pose.x, pose.y, pose.yaw};
  step.plan = greedy_order(step.segments, frame, options, start);
  step.two_opt_moves = two_opt(step.plan, step.segments, frame, options, start);
  if (step.plan.empty()) {
    step.done = true;
    step.reason = "no unobserved ground of value left in the area";
    step.plan_s = seconds_since(t0);
    return step;
  }

  // The path, sampled, at altitude above the local top surface.
  const std::vector<double> surface = local_top_surface(maps, options.base.surface_radius);
  auto push = [&](const Pose2& p, double advanced) {
    Waypoint w;
    w.position = Eigen::Vector3d(p.x, p.y, surface[planning_cell(maps, p.x, p.y)] + options.base.altitude);
    w.yaw = std::remainder(p.yaw, 2.0 * M_PI);
    w.s = step.whole.empty() ? 0.0 : step.whole.back().s + advanced;
    step.whole.push_back(w);
  };
  push(start, 0.0);
  Pose2 at = start;
  for (PlannedSegment& p : step.plan) {
    const LaneSegment& s = step.segments[p.segment];
    const Ends e = ends_of(s, frame, p.forward);
    const Join j = join(at, s, frame, p.forward, options.base.turn_radius);
    for (const auto& [advanced, q] : sample_dubins(j.transit, options.base.step)) push(q, advanced);
    p.start_s_m = step.whole.back().s;
    DubinsPath lane;
    lane.start = {e.entry.x + j.join_m * std::cos(e.entry.yaw), e.entry.y + j.join_m * std::sin(e.entry.yaw),
                  e.entry.yaw};
    lane.lengths = {s.length() - j.join_m, 0.0, 0.0};
    for (const auto& [advanced, q] : sample_dubins(lane, options.base.step)) push(q, advanced);
    at = e.exit;
    step.transit_m += j.length();
    step.planned_value_m2 += s.value_m2;
  }
  step.plan_length_m = step.whole.back().s;
  // The first update period, cut exactly there.
  const double cut = std::min(options.base.update_period_m, step.plan_length_m);
  for (std::size_t k = 0; k < step.whole.size(); ++k) {
    const Waypoint& w = step.whole[k];
    if (w.s <= cut + 1e-9) {
      step.path.push_back(w);
      continue;
    }
    const Waypoint& v = step.whole[k - 1];
    const double t = (cut - v.s) / (w.s - v.s);
    if (t > 1e-9) {
      Waypoint c = v;
      c.position = v.position + t * (w.position - v.position);
      c.yaw = std::remainder(v.yaw + t * std::remainder(w.yaw - v.yaw, 2.0 * M_PI), 2.0 * M_PI);
      c.s = cut;
      step.path.push_back(c);
    }
    break;
  }
  step.plan_s = seconds_since(t0);
  return step;
}

std::string describe(const InformedOptions& o) {
  auto num = [](double v) { return human_number(v); };
  const AdaptiveOptions& b = o.base;
  return "informed lanes_along=" +
         std::string(o.axis == LaneAxis::x ? "x" : o.axis == LaneAxis::y ? "y" : "auto") +
         " lane_spacing_m=" + num(o.spacing()) + " segment_m=" + num(o.segment_m) +
         " min_unobserved=" + num(o.min_unobserved) + " two_opt_span_m=" + num(o.two_opt_span_m) +
         " correction_block_m=" + num(o.correction_block_m) + " cell_m=" + num(b.cell) +
         " rugosity_window_m=" + num(b.rugosity_window_m) +
         " top=" + (b.rugosity_top == metrics::TopSurface::subvoxel ? "subvoxel" : "voxel") +
         " update_period_m=" + num(b.update_period_m) + " turn_radius_m=" + num(b.turn_radius) +
         " altitude_m=" + num(b.altitude);
}

void write_informed_explain(std::ostream& out, const InformedStep& step) {
  io::CsvWriter csv(out, {"order", "lane", "x0_m", "y0_m", "x1_m", "y1_m", "value_m2", "unobserved", "transit_m",
                          "join_m", "start_s_m"},
                    io::Digits::short15);
  for (std::size_t r = 0; r < step.plan.size(); ++r) {
    const PlannedSegment& p = step.plan[r];
    const LaneSegment& s = step.segments[p.segment];
    const Eigen::Vector2d from = p.forward ? s.a : s.b, to = p.forward ? s.b : s.a;
    csv << r << s.lane << from.x() << from.y() << to.x() << to.y()
        << s.value_m2 << s.unobserved << p.transit_m << p.join_m << p.start_s_m;
    csv.end_row();
  }
}

}  // namespace auvsurvey::planning
