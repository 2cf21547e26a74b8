#pragma once
// Paths as planners make them and the vehicle flies them: waypoints with
// heading and arc length. Their table form (x_m, y_m, z_m, yaw_rad, s_m) is
// read and written by io/path.hpp.

#include <Eigen/Core>
#include <vector>

namespace auvsurvey {

struct Waypoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // world metres
  double yaw = 0.0;                                    // radians counter-clockwise from +x
  double s = 0.0;                                      // path length from the first waypoint, metres
};

using Path = std::vector<Waypoint>;

}  // namespace auvsurvey
