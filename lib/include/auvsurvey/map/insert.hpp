#pragma once
// Inserting point clouds from PCD files into a map: what oct-insert does, kept
// in the library so that survey and the tests run exactly the same code.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/io/pcd.hpp"
#include "auvsurvey/map/occupancy_map.hpp"

namespace auvsurvey::map {

struct InsertOptions {
  SensorModel model = SensorModel::camera();
  // Ray origin for every cloud, overriding the clouds' VIEWPOINT.
  std::optional<Eigen::Vector3d> sensor_origin;
};

struct InsertReport {
  std::size_t clouds = 0;
  std::size_t points = 0;
  std::size_t dropped_nan = 0;
};

// The ray origin for a cloud: the override, else its VIEWPOINT. Throws Error
// naming the cloud when it has neither.
Eigen::Vector3d sensor_origin_of(const io::PointCloud& cloud, const std::string& name, const InsertOptions& options);

void insert_cloud(OccupancyMap& map, const io::PointCloud& cloud, const std::string& name,
                  const InsertOptions& options, InsertReport& report);

// How a map is made when there is none to update.
struct NewMapOptions {
  double resolution = 0.05;
  std::optional<Eigen::Vector3d> frame_origin;  // else chosen from the first cloud
  std::string crs;
};

// Reads and inserts each file in turn ("-": stdin). When `map` is empty it is
// created from `new_map` once the first cloud is read. Any bad file throws
// before the caller writes anything, so a failed run changes no output.
InsertReport insert_cloud_files(std::optional<OccupancyMap>& map, const std::vector<std::string>& paths,
                                const InsertOptions& options, const NewMapOptions& new_map,
                                const ProgressFn& progress = {});

}  // namespace auvsurvey::map
