#include "auvsurvey/survey/planner.hpp"

#include <cmath>
#include <iterator>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/quantity_error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/planning/dubins.hpp"
#include "auvsurvey/survey/path_following.hpp"
#include "binary.hpp"

namespace auvsurvey::survey {

Method parse_method(const std::string& text) {
  if (text == "proposed") return Method::proposed;
  if (text == "fb") return Method::fb;
  if (text == "informed") return Method::informed;
  if (text == "zamboni") return Method::zamboni;
  if (text == "spiral") return Method::spiral;
  if (text == "lawnmower") return Method::lawnmower;
  throw QuantityError("method", ": '" + text + "' is not one of proposed, fb, informed, zamboni, spiral, lawnmower");
}

const char* method_name(Method method) {
  switch (method) {
    case Method::proposed: return "proposed";
    case Method::fb: return "fb";
    case Method::informed: return "informed";
    case Method::zamboni: return "zamboni";
    case Method::spiral: return "spiral";
    case Method::lawnmower: return "lawnmower";
  }
  return "?";
}

bool is_adaptive(Method method) {
  return method == Method::proposed || method == Method::fb || method == Method::informed;
}

void PlannerOptions::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) throw UsageError(std::string(name) + " must be a positive length");
  };
  if (!(area.max.x() > area.min.x()) || !(area.max.y() > area.min.y()) || !std::isfinite(area.min.x()) ||
      !std::isfinite(area.max.x()) || !std::isfinite(area.min.y()) || !std::isfinite(area.max.y()))
    throw QuantityError("area", " must be XMIN,YMIN,XMAX,YMAX with XMIN < XMAX and YMIN < YMAX");
  positive(lane_spacing, "--lane-spacing");
  positive(turn_radius, "--turn-radius");
  positive(step, "--step");
  positive(update_period_m, "--update-period");
}

namespace {

// The adaptive planners' options: the adaptive ones, with the area, update
// period, turning radius and step of the survey's.
planning::AdaptiveOptions adaptive_options(const PlannerOptions& options) {
  planning::AdaptiveOptions a = options.adaptive;
  a.area = options.area;
  a.polygon = options.polygon;
  a.update_period_m = options.update_period_m;
  a.turn_radius = options.turn_radius;
  a.step = options.step;
  return a;
}

planning::InformedOptions informed_options(const PlannerOptions& options) {
  planning::InformedOptions informed = options.informed;
  informed.base = adaptive_options(options);
  informed.lane_spacing = options.lane_spacing;
  return informed;
}

}  // namespace

std::string describe(Method method, const PlannerOptions& options) {
  switch (method) {
    case Method::proposed: return planning::describe(planning::Method::proposed, adaptive_options(options));
    case Method::fb: return planning::describe(planning::Method::fb, adaptive_options(options));
    case Method::informed: return planning::describe(informed_options(options));
    case Method::zamboni:
    case Method::spiral:
    case Method::lawnmower: break;
  }
  return std::string(method_name(method)) + " lane_spacing_m=" + human_number(options.lane_spacing) +
         " turn_radius_m=" + human_number(options.turn_radius) + " update_period_m=" + human_number(options.update_period_m);
}

void Planner::load_state(const std::string& bytes) {
  if (!bytes.empty()) throw Error("checkpoint: planner state given to a planner that keeps none");
}

namespace {

// A precomputed path flown in update-period chunks.
class PatternPlanner : public Planner {
 public:
  PatternPlanner(Path path, double period) : path_(std::move(path)), period_(period) {}
  PlanStep next(const map::OccupancyMap&, const VehicleState&, const Path&) override {
    PlanStep step;
    const double length = path_.empty() ? 0.0 : path_.back().s;
    if (s_ >= length - 1e-9) {
      step.done = true;
      return step;
    }
    const double end = std::min(length, s_ + period_);
    step.path = sub_path(path_, s_, end);
    s_ = end;
    return step;
  }
  std::string save_state() const override {
    detail::Bytes out;
    out.put(s_);
    return std::move(out.text());
  }
  void load_state(const std::string& bytes) override {
    detail::ByteReader in(bytes, 0, "checkpoint: pattern planner state");
    const double s = in.get<double>();
    if (!in.done() || !(s >= 0.0) || !std::isfinite(s))
      throw Error("checkpoint: pattern planner state: not a position along the pattern");
    s_ = s;
  }

 private:
  Path path_;
  double period_;
  double s_ = 0.0;
};

}  // namespace

std::unique_ptr<Planner> make_pattern_planner(planning::Pattern pattern, const PlannerOptions& options,
                                              const VehicleState& start) {
  options.validate();
  planning::PatternOptions po;
  po.area = options.area;
  po.polygon = options.polygon;
  po.spacing = options.lane_spacing;
  po.turn_radius = options.turn_radius;
  po.step = options.step;
  po.z = 0.0;
  if (pattern == planning::Pattern::spiral) po.start = start.position;
  const planning::PlannedPath planned = planning::plan_pattern(pattern, po);
  // The transit from the start pose to the pattern's first waypoint counts as
  // flown path, as it would on a real dive.
  Path path;
  if (!planned.path.empty()) {
    const auto& first = planned.path.front();
    const planning::DubinsPath transit =
        planning::shortest_dubins({start.position.x(), start.position.y(), start.yaw},
                                  {first.position.x(), first.position.y(), first.yaw}, options.turn_radius);
    // A start on the pattern's first waypoint, heading along it, has no transit.
    const double length = transit.length() < 1e-9 ? 0.0 : transit.length();
    const int pieces = length > 0.0 ? std::max(1, static_cast<int>(std::ceil(length / options.step))) : 0;
    for (int i = 0; i < pieces; ++i) {
      const double s = length * i / pieces;
      const planning::Pose2 p = transit.at(s);
      Waypoint w;
      w.position = Eigen::Vector3d(p.x, p.y, 0.0);
      w.yaw = p.yaw;
      w.s = s;
      path.push_back(w);
    }
    for (auto w : planned.path) {
      w.s += length;
      path.push_back(w);
    }
  }
  return std::make_unique<PatternPlanner>(std::move(path), options.update_period_m);
}

namespace {

// planning::replan every step with one ReplanCache: the 2D maps and gains are
// kept across steps and recomputed only where the map changed.
class AdaptivePlanner : public Planner {
 public:
  AdaptivePlanner(planning::Method method, planning::AdaptiveOptions options)
      : method_(method), options_(std::move(options)) {}
  PlanStep next(const map::OccupancyMap& map, const VehicleState& vehicle, const Path& flown) override {
    // The step reads the track's last 6 pi R (closes_loop): a survey's whole
    // path need not be copied every step.
    const double reach = 6.0 * M_PI * options_.turn_radius;
    auto first = flown.end();
    while (first != flown.begin() && flown.back().s - std::prev(first)->s <= reach) --first;
    if (first != flown.begin()) --first;
    const Path track(first, flown.end());
    const planning::ReplanStep step =
        planning::replan(map, {vehicle.position.x(), vehicle.position.y(), vehicle.yaw, track}, method_, options_, cache_);
    PlanStep out;
    out.done = step.done;
    out.path = step.path;
    return out;
  }

 private:
  planning::Method method_;
  planning::AdaptiveOptions options_;
  planning::ReplanCache cache_;
};

// planning::plan_informed every step. The map at the first step is the
// prior (a sonar pass, or nothing): its rugosity is kept, so that later steps
// can tell where the camera disagrees with it.
class InformedPlanner : public Planner {
 public:
  explicit InformedPlanner(planning::InformedOptions options) : options_(std::move(options)) {}
  PlanStep next(const map::OccupancyMap& map, const VehicleState& vehicle, const Path&) override {
    if (first_) {
      prior_ = planning::prior_rugosity(map, options_, &cache_);
      first_ = false;
    }
    const planning::InformedStep step =
        planning::plan_informed(map, {vehicle.position.x(), vehicle.position.y(), vehicle.yaw}, options_,
                                prior_.empty() ? nullptr : &prior_, &cache_);
    PlanStep out;
    out.done = step.done;
    out.path = step.path;
    return out;
  }
  // The prior's rugosity is the map's at the first step, which a resumed
  // run no longer has: it travels in the state, bit for bit.
  std::string save_state() const override {
    detail::Bytes out;
    out.put(static_cast<std::uint8_t>(first_));
    out.put(static_cast<std::uint64_t>(prior_.size()));
    for (double v : prior_) out.put(v);
    return std::move(out.text());
  }
  void load_state(const std::string& bytes) override {
    detail::ByteReader in(bytes, 0, "checkpoint: informed planner state");
    const auto first = in.get<std::uint8_t>();
    std::vector<double> prior(in.count(sizeof(double)));
    for (double& v : prior) v = in.get<double>();
    if (!in.done() || first > 1) throw Error("checkpoint: informed planner state: bytes after its end");
    first_ = first != 0;
    prior_ = std::move(prior);
  }

 private:
  planning::InformedOptions options_;
  planning::ReplanCache cache_;
  std::vector<double> prior_;
  bool first_ = true;
};

}  // namespace

std::unique_ptr<Planner> make_planner(Method method, const PlannerOptions& options, const VehicleState& start) {
  switch (method) {
    case Method::lawnmower: return make_pattern_planner(planning::Pattern::lawnmower, options, start);
    case Method::zamboni: return make_pattern_planner(planning::Pattern::zamboni, options, start);
    case Method::spiral: return make_pattern_planner(planning::Pattern::spiral, options, start);
    case Method::proposed:
    case Method::fb:
    case Method::informed: break;
  }
  options.validate();
  const planning::AdaptiveOptions a = adaptive_options(options);
  a.validate();
  if (method == Method::informed) {
    planning::InformedOptions informed = informed_options(options);
    informed.validate();
    return std::make_unique<InformedPlanner>(std::move(informed));
  }
  return std::make_unique<AdaptivePlanner>(method == Method::proposed ? planning::Method::proposed : planning::Method::fb,
                                           a);
}

}  // namespace auvsurvey::survey
