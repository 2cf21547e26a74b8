#pragma once
// How well a flown path spends its length, beyond the map it makes: the
// loops a vehicle flies where a planner's goals swing between replanning
// steps, or where a goal lies just beside it (issue 25).

#include <cstddef>

#include "auvsurvey/core/path.hpp"

namespace auvsurvey::planning {

// Loops in a path: places where it crosses its own track again within
// 6 pi R of path length (three circles of the turning radius R), so that the
// stretch between the two passes is a closed loop: a full circle, or a knot
// of short legs, that flies round over ground the vehicle has just seen.
// Crossings farther apart along the path are transits over old ground.
// The path is the polyline through its waypoints' XY; a crossing is proper
// (each segment half open, so a track through a waypoint crosses once;
// touching, or flying a straight twice end to end, is none). Loops are
// counted disjoint, from the start: after one, the count goes on past its
// second pass. A lawnmower's U-turns, a Zamboni's turns and a spiral, whose
// rings lie a lane apart, cross their own track only where lanes closer than
// 2 R force a turn to loop (PlannedPath::loop_turns). turn_radius <= 0: 0.
std::size_t short_loops(const Path& path, double turn_radius);

// Whether flying `next` after `track` closes a loop by short_loops' rule:
// a segment of `next` crosses an earlier segment of `next`, or of `track`,
// that ends within 6 pi R of path length before it. `track` is the path
// flown so far (oldest first, s in metres along it, ending where `next`
// starts); `next` starts at s 0. Loops inside `track` alone are not counted.
bool closes_loop(const Path& track, const Path& next, double turn_radius);

}  // namespace auvsurvey::planning
