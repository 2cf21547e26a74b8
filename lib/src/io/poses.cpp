#include "auvsurvey/io/poses.hpp"

#include <algorithm>
#include <cmath>

#include "auvsurvey/core/error.hpp"

namespace auvsurvey::io {

Pose pose_of_row(const CsvTable& table, std::size_t row) {
  const Eigen::Vector3d position(table.number(row, table.column("x_m")), table.number(row, table.column("y_m")),
                                 table.number(row, table.column("z_m")));
  // Past 1e9 m no survey frame holds a position (and Embree aborts on 1e18).
  if (!(position.cwiseAbs().maxCoeff() <= 1e9))
    throw Error(table.name(), table.line_of(row), "position is more than 1e9 m from the origin");
  if (auto qw = table.find_column("qw")) {
    Eigen::Quaterniond q(table.number(row, *qw), table.number(row, table.column("qx")),
                         table.number(row, table.column("qy")), table.number(row, table.column("qz")));
    if (q.norm() < 1e-9) throw Error(table.name(), table.line_of(row), "quaternion qw,qx,qy,qz is zero");
    Pose p;
    p.position = position;
    p.orientation = q.normalized();
    return p;
  }
  if (!table.find_column("yaw_rad"))
    throw Error(table.name(), 1, "pose table needs yaw_rad (with roll_rad, pitch_rad) or qw, qx, qy, qz columns");
  auto angle = [&](const char* name) {
    auto c = table.find_column(name);
    return c ? table.number(row, *c) : 0.0;
  };
  return Pose::from_rpy(position, angle("roll_rad"), angle("pitch_rad"), angle("yaw_rad"));
}

std::vector<Pose> read_poses(const CsvTable& table) {
  table.check_finite({"x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad", "qw", "qx", "qy", "qz", "s_m"});
  std::vector<Pose> poses;
  poses.reserve(table.rows());
  for (std::size_t r = 0; r < table.rows(); ++r) poses.push_back(pose_of_row(table, r));
  return poses;
}

Eigen::Vector3d roll_pitch_yaw(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d r = q.normalized().toRotationMatrix();
  // ZYX: pitch from r20, guarding the gimbal-lock edge.
  const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  double roll, yaw;
  if (std::abs(r(2, 0)) < 1.0 - 1e-12) {
    roll = std::atan2(r(2, 1), r(2, 2));
    yaw = std::atan2(r(1, 0), r(0, 0));
  } else {
    roll = 0.0;
    yaw = std::atan2(-r(0, 1), r(1, 1));
  }
  return Eigen::Vector3d(roll, pitch, yaw);
}

void write_pose_fields(CsvWriter& out, const Pose& pose) {
  const Eigen::Vector3d rpy = roll_pitch_yaw(pose.orientation);
  out << pose.position.x() << pose.position.y() << pose.position.z() << rpy.x() << rpy.y() << rpy.z();
}

std::vector<double> headings_along(const std::vector<Eigen::Vector3d>& points) {
  std::vector<double> yaw(points.size(), 0.0);
  for (std::size_t r = 0; r < points.size(); ++r) {
    const std::size_t a = (r + 1 < points.size()) ? r : (r > 0 ? r - 1 : r);
    const std::size_t b = (r + 1 < points.size()) ? r + 1 : r;
    const Eigen::Vector3d d = points[b] - points[a];
    yaw[r] = (d.head<2>().norm() > 0.0) ? std::atan2(d.y(), d.x()) : (r > 0 ? yaw[r - 1] : 0.0);
  }
  return yaw;
}

}  // namespace auvsurvey::io
