#include "auvsurvey/io/path.hpp"

#include <cmath>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/io/poses.hpp"

namespace auvsurvey::io {

void write_path(std::ostream& out, const Path& path) {
  CsvWriter csv(out, kPathColumns);
  for (const auto& w : path) {
    csv << w.position.x() << w.position.y() << w.position.z() << w.yaw << w.s;
    csv.end_row();
  }
}

void write_path_file(const std::string& target, const Path& path) {
  AtomicOutput output(target);
  write_path(output.stream(), path);
  output.commit();
}

Path read_path(const io::CsvTable& table) {
  if (table.rows() == 0) throw Error(table.name(), "path table has no waypoints");
  table.check_finite(kPathColumns);
  const std::size_t cx = table.column("x_m"), cy = table.column("y_m"), cz = table.column("z_m");
  const auto cyaw = table.find_column("yaw_rad");
  const auto cs = table.find_column("s_m");
  Path path(table.rows());
  for (std::size_t r = 0; r < table.rows(); ++r) {
    Waypoint& w = path[r];
    w.position = Eigen::Vector3d(table.number(r, cx), table.number(r, cy), table.number(r, cz));
    if (!(w.position.cwiseAbs().maxCoeff() <= 1e9))
      throw Error(table.name(), table.line_of(r), "waypoint is more than 1e9 m from the origin");
    if (cyaw) w.yaw = table.number(r, *cyaw);
    if (cs) {
      w.s = table.number(r, *cs);
      if (r > 0 && w.s < path[r - 1].s)
        throw Error(table.name(), table.line_of(r), "s_m decreases (" + format_double(w.s) + " after " +
                                                        format_double(path[r - 1].s) + ")");
    } else if (r > 0) {
      w.s = path[r - 1].s + (w.position - path[r - 1].position).norm();
    }
  }
  if (!cyaw) {
    std::vector<Eigen::Vector3d> points(path.size());
    for (std::size_t r = 0; r < path.size(); ++r) points[r] = path[r].position;
    const std::vector<double> yaw = headings_along(points);
    for (std::size_t r = 0; r < path.size(); ++r) path[r].yaw = yaw[r];
  }
  return path;
}

Path read_path_file(const std::string& path) { return read_path(CsvTable::read(path)); }

}  // namespace auvsurvey::io
