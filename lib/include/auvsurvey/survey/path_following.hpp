#pragma once
// Flying along a path table: the pose at an arc length, and the piece of a
// path between two arc lengths.

#include "auvsurvey/core/path.hpp"

namespace auvsurvey::survey {

// The waypoint at arc length s (clamped to the path), position interpolated
// linearly between waypoints, heading of the segment's start (a waypoint
// within 1e-9 m of s starts the segment).
Waypoint waypoint_at(const Path& path, double s);

// The part of `path` between arc lengths s0 < s1, both ends interpolated, with
// s re-based to start at 0.
Path sub_path(const Path& path, double s0, double s1);

}  // namespace auvsurvey::survey
