#pragma once
// The voxel edges a map may have, in metres: the one range that the map
// constructor, the map-file reader and the tools' --resolution options check.
// Below 0.1 mm or above 1 km the 16-level octree's cube is no survey's size.

namespace auvsurvey::map {

inline constexpr double kMinResolution = 1e-4;
inline constexpr double kMaxResolution = 1e3;

// The largest frame origin coordinate, metres: beyond 1e9 m (past any planet)
// no double keeps a map's resolution. The map constructor refuses what the
// map-file and sidecar readers would refuse, so no tool writes a map it
// cannot read back.
inline constexpr double kMaxFrameOrigin = 1e9;

}  // namespace auvsurvey::map
