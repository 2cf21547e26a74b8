#pragma once
// Poses in the world frame (x east, y north, z up, metres). Orientation as
// roll, pitch, yaw in radians applied ZYX (R = Rz(yaw) Ry(pitch) Rx(roll)),
// or as a unit quaternion.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace auvsurvey {

struct Pose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();

  static Pose from_rpy(const Eigen::Vector3d& position, double roll, double pitch, double yaw) {
    Pose p;
    p.position = position;
    p.orientation = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                    Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                    Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
    return p;
  }
  // Point in this pose's body frame -> world.
  Eigen::Vector3d apply(const Eigen::Vector3d& body) const { return position + orientation * body; }
  Eigen::Isometry3d isometry() const {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = orientation.toRotationMatrix();
    t.translation() = position;
    return t;
  }
};

// A downward-looking camera on a vehicle heading `yaw` (radians from +x):
// camera +z points down (world -z), camera +x to the vehicle's right,
// camera +y toward the vehicle's stern (image rows run aft).
inline Pose downward_camera_pose(const Eigen::Vector3d& position, double yaw) {
  Pose p;
  p.position = position;
  // Columns are the camera axes in the world: x right of heading, y aft, z down.
  const Eigen::Vector3d forward(std::cos(yaw), std::sin(yaw), 0.0);
  const Eigen::Vector3d right(std::sin(yaw), -std::cos(yaw), 0.0);
  Eigen::Matrix3d r;
  r.col(0) = right;
  r.col(1) = -forward;
  r.col(2) = Eigen::Vector3d(0.0, 0.0, -1.0);
  p.orientation = Eigen::Quaterniond(r);
  return p;
}

}  // namespace auvsurvey
