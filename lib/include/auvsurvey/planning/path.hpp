#pragma once
// Paths as planners write them: waypoints with heading and arc length, kept
// as path tables (see auvsurvey-formats(5): x_m, y_m, z_m, yaw_rad, s_m).

#include <Eigen/Core>
#include <ostream>
#include <string>
#include <vector>

#include "auvsurvey/io/csv.hpp"

namespace auvsurvey::planning {

struct Waypoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // world metres
  double yaw = 0.0;                                    // radians counter-clockwise from +x
  double s = 0.0;                                      // path length from the first waypoint, metres
};

using Path = std::vector<Waypoint>;

inline const std::vector<std::string> kPathColumns = {"x_m", "y_m", "z_m", "yaw_rad", "s_m"};

void write_path(std::ostream& out, const Path& path);
// Writes the table atomically to `target` ("-": stdout).
void write_path_file(const std::string& target, const Path& path);

// Reads a path table. yaw_rad is optional (taken from the direction to the
// next waypoint when absent) and so is s_m (recomputed from the positions
// when absent). Throws Error (file:line) on an empty table, a non-finite
// number, or an s_m that decreases.
Path read_path(const io::CsvTable& table);
Path read_path_file(const std::string& path);

}  // namespace auvsurvey::planning
