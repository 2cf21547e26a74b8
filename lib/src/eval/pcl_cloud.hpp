#pragma once
// Points handed to PCL, which works in float: recentred on `origin` first so
// georeferenced coordinates keep their precision. Private to the eval stage.

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>
#include <vector>

namespace auvsurvey::eval::detail {

inline pcl::PointCloud<pcl::PointXYZ>::Ptr to_cloud(const std::vector<Eigen::Vector3d>& points,
                                                    const Eigen::Vector3d& origin) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->reserve(points.size());
  for (const auto& p : points) {
    const Eigen::Vector3d local = p - origin;
    cloud->push_back(pcl::PointXYZ(static_cast<float>(local.x()), static_cast<float>(local.y()),
                                   static_cast<float>(local.z())));
  }
  return cloud;
}

}  // namespace auvsurvey::eval::detail
