#pragma once
// Path tables: a path's waypoints with heading and arc length (see
// auvsurvey-formats(5): x_m, y_m, z_m, yaw_rad, s_m).

#include <ostream>
#include <string>
#include <vector>

#include "auvsurvey/core/path.hpp"
#include "auvsurvey/io/csv.hpp"

namespace auvsurvey::io {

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

}  // namespace auvsurvey::io
