#pragma once
// Pose tables (see auvsurvey-formats(5)): x_m, y_m, z_m and either
// roll_rad, pitch_rad, yaw_rad (ZYX) or qw, qx, qy, qz.

#include <string>
#include <vector>

#include "auvsurvey/core/pose.hpp"
#include "auvsurvey/io/csv.hpp"

namespace auvsurvey::io {

inline const std::vector<std::string> kPoseColumns = {"x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad"};

// The pose of one row; throws Error (file:line) on a missing or bad column.
// Missing roll_rad / pitch_rad are taken as 0 when yaw_rad is present.
Pose pose_of_row(const CsvTable& table, std::size_t row);
std::vector<Pose> read_poses(const CsvTable& table);

// Headings by the path-table rule of auvsurvey-formats(5), for tables
// without yaw_rad: the direction to the next point (the last point takes the
// direction from the one before); a point with no horizontal move to its
// neighbour keeps the heading before it (0 at the start), radians
// counter-clockwise from +x.
std::vector<double> headings_along(const std::vector<Eigen::Vector3d>& points);

// Roll, pitch, yaw (ZYX) of an orientation.
Eigen::Vector3d roll_pitch_yaw(const Eigen::Quaterniond& q);
// Appends the six kPoseColumns values of `pose` to the current row.
void write_pose_fields(CsvWriter& out, const Pose& pose);

}  // namespace auvsurvey::io
