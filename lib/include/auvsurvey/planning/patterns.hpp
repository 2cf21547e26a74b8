#pragma once
// Static coverage patterns over a rectangle: the lawnmower (boustrophedon)
// and the Zamboni racetrack, both for a vehicle with a turning radius.
//
// Lanes run parallel to one axis and are spaced evenly, at most `spacing`
// apart, with the outer lanes half a spacing in from the edges, so every
// point of the area lies within spacing / 2 of a lane. Lanes are joined by
// the shortest Dubins path, so no turn is ever tighter than the radius.
//
// The lawnmower flies lane after lane; when the spacing is under twice the
// radius each turn becomes a loop (Dubins CCC). The Zamboni pattern flies the
// lanes in an order in which consecutive lanes are at least 2 * radius apart
// wherever the area is wide enough, so every turn is a plain U of arcs and a
// straight: in blocks of 2k lanes (k = the smallest jump of at least 2 * radius,
// plus one) it flies lane i of the block's second half, then lane i of its
// first half, then lane i + 1 of the second half, and so on; the next block
// starts with its first half, the one after with its second, so that the jump
// between blocks is wide too. The remainder lanes join the last block. An area
// too narrow for one block is flown as one block of all its lanes, whose
// jumps (n / 2 lanes at least) are the widest any order allows; turns that
// are still tighter than 2 * radius become loops.
//
// The spiral starts at `start` (default the area's centre) and flies a square
// spiral outward: legs east, north, west, south, of 1, 1, 2, 2, 3, 3, ...
// spacings, so neighbouring lines on every side lie `spacing` apart. Lines
// and corners are kept within spacing / 2 of the area's edges (a line that
// would lie beyond is moved onto that inner edge, once; the next one on that
// side is skipped), and the spiral ends when all four sides have been
// skipped. Every point of the area then lies within spacing / 2 of the path
// in the maximum norm (inside the square of half-width spacing / 2 around
// some waypoint: a camera footprint of that width, along the axis-aligned
// legs, sees it); in Euclidean distance a square spiral leaves points up to
// spacing sqrt 2 / (1 + sqrt 2) = 0.59 spacing away, between the corners of
// consecutive rings and north-west of the start, and the area's corners
// spacing / sqrt 2. Where consecutive legs
// meet at a corner each is cut back by the turning radius (half the leg at
// most) and the two are joined by the shortest Dubins path, a quarter circle
// where the legs are long enough; where legs were skipped between them, the
// Dubins path joins one's end to the other's start. Legs shorter than two
// turning radii (the innermost rings, legs the edges cut short) are left
// out, so that no corner needs a loop; without them a spiral stays within
// one turning radius of the area, and where rings are joined across a
// left-out leg by a turn that loops, within three (as every pattern's loop
// turns: tests/unit/planning/patterns_test.cpp, areas of 8 to 75 m). With
// `inward` the same spiral is flown backwards, from the outside in, ending
// at the start.

#include <cstddef>
#include <optional>
#include <memory>
#include <string>
#include <vector>

#include "auvsurvey/core/area.hpp"
#include "auvsurvey/core/defaults.hpp"
#include "auvsurvey/core/path.hpp"

namespace auvsurvey::io {
struct PolygonArea;
}

namespace auvsurvey::planning {

enum class LaneAxis { automatic, x, y };  // automatic: along the longer side
enum class Pattern { lawnmower, zamboni, spiral };

struct PatternOptions {
  Area area;
  double spacing = 0.0;      // largest distance between neighbouring lanes, metres
  double turn_radius = defaults::kSonarTurnRadiusM;  // metres
  double z = 10.0;           // z of every waypoint, metres
  double step = 0.5;         // largest distance between waypoints, metres
  LaneAxis axis = LaneAxis::automatic;
  std::optional<Eigen::Vector2d> start;  // spiral: its centre; default the area's centre
  bool inward = false;                   // spiral: fly it from the outside in
  // A survey polygon inside `area` (its bounding box, say): the pattern is
  // planned over `area` and clipped to it (clip_to_polygon). nullptr: none.
  std::shared_ptr<const io::PolygonArea> polygon;

  // Throws UsageError naming the bad parameter.
  void validate() const;
};

struct PlannedPath {
  Path path;
  std::vector<std::size_t> lane_order;  // lane indices from the low edge, in flying order (spiral: legs flown)
  double lane_spacing = 0.0;            // the even spacing used, <= options.spacing
  std::size_t lanes = 0;
  std::size_t loop_turns = 0;           // turns that needed a loop (lanes closer than 2 * radius)
  std::size_t transits = 0;             // stretches outside the polygon flown as transits
  double length() const { return path.empty() ? 0.0 : path.back().s; }
};

// The line spacing a multibeam swath gives: 2 * altitude * tan(swath / 2),
// less the overlap fraction (0 <= overlap < 1) shared by neighbouring swaths.
double swath_line_spacing(double altitude, double swath_deg, double overlap);

// The Zamboni lane order for `lanes` lanes when consecutive lanes must be at
// least `min_jump` lanes apart (min_jump <= 1: plain order).
std::vector<std::size_t> zamboni_lane_order(std::size_t lanes, std::size_t min_jump);

PlannedPath plan_pattern(Pattern pattern, const PatternOptions& options);

// The pattern clipped to a survey polygon: it starts where it first enters
// the polygon and ends where it last leaves; each stretch outside between
// is replaced by the shortest Dubins path of the radius (0: a straight line)
// from the pose where it leaves to the pose where it comes back (along a
// lane through a notch: the lane itself; between lanes: the turn, which may
// swing up to two radii beyond the polygon). Waypoints at most `step` apart.
// Throws UsageError when no waypoint lies inside the polygon.
PlannedPath clip_to_polygon(const PlannedPath& planned, const io::PolygonArea& polygon, double turn_radius,
                            double step);
// The area a survey polygon needs: its bounding box, within `within` when
// given. Throws UsageError when the two do not overlap.
Area polygon_bounds(const io::PolygonArea& polygon, const std::optional<Area>& within = std::nullopt);

}  // namespace auvsurvey::planning
