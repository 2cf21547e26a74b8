#pragma once
// Shortest paths for a vehicle with a minimum turning radius (Dubins 1957):
// at most three pieces, each a circular arc of the radius or a straight line.
// Planners join their lanes with them, so no path ever turns tighter than the
// vehicle can.

#include <Eigen/Core>
#include <array>
#include <string>
#include <utility>
#include <vector>

namespace auvsurvey::planning {

// A planar pose: position and heading (radians counter-clockwise from +x).
struct Pose2 {
  double x = 0.0, y = 0.0, yaw = 0.0;
};

struct DubinsPath {
  Pose2 start;
  double radius = 1.0;
  std::array<char, 3> word{'S', 'S', 'S'};  // 'L' left arc, 'R' right arc, 'S' straight
  std::array<double, 3> lengths{0, 0, 0};   // metres along each piece
  double length() const { return lengths[0] + lengths[1] + lengths[2]; }
  // Radians turned over its arcs, either way (above pi: a loop).
  double turned_rad() const {
    double turned = 0.0;
    for (int k = 0; k < 3; ++k)
      if (word[k] != 'S') turned += lengths[k] / radius;
    return turned;
  }
  // The pose after travelling s metres (clamped to [0, length()]).
  Pose2 at(double s) const;
  std::string name() const { return std::string(word.begin(), word.end()); }
};

// The shortest of the six Dubins words from `start` to `goal`. Throws
// UsageError for a radius that is not positive and finite.
DubinsPath shortest_dubins(const Pose2& start, const Pose2& goal, double radius);

// Poses along a path, no more than `step` metres and 5 degrees of arc apart,
// each piece's ends included (so lane ends and tangent points are exact), the
// start left out: (metres from the previous sample, pose).
std::vector<std::pair<double, Pose2>> sample_dubins(const DubinsPath& path, double step);

}  // namespace auvsurvey::planning
