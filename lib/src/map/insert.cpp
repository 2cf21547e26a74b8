#include "auvsurvey/map/insert.hpp"

#include "auvsurvey/core/error.hpp"

namespace auvsurvey::map {

Eigen::Vector3d sensor_origin_of(const io::PointCloud& cloud, const std::string& name, const InsertOptions& options) {
  if (options.sensor_origin) return *options.sensor_origin;
  if (!cloud.has_viewpoint)
    throw Error(name, "the cloud has no VIEWPOINT header line; give the sensor origin with --origin");
  return cloud.viewpoint_position;
}

void insert_cloud(OccupancyMap& map, const io::PointCloud& cloud, const std::string& name,
                  const InsertOptions& options, InsertReport& report) {
  const Eigen::Vector3d origin = sensor_origin_of(cloud, name, options);
  try {
    map.insert_scan(cloud.points, origin, options.model);
  } catch (const Error& e) {
    throw Error(name, e.message());
  }
  ++report.clouds;
  report.points += cloud.points.size();
  report.dropped_nan += cloud.dropped_nan;
}

InsertReport insert_cloud_files(std::optional<OccupancyMap>& map, const std::vector<std::string>& paths,
                                const InsertOptions& options, const NewMapOptions& new_map,
                                const ProgressFn& progress) {
  options.model.validate();
  InsertReport report;
  for (std::size_t i = 0; i < paths.size(); ++i) {
    report_progress(progress, "inserting clouds", i, paths.size());
    const io::PointCloud cloud = io::read_pcd(paths[i]);
    if (!map) {
      MapFrame frame;
      frame.crs = new_map.crs;
      frame.origin = new_map.frame_origin
                         ? *new_map.frame_origin
                         : choose_frame_origin(cloud.points, sensor_origin_of(cloud, paths[i], options),
                                               new_map.resolution);
      map.emplace(new_map.resolution, frame);
    }
    insert_cloud(*map, cloud, paths[i], options, report);
  }
  report_progress(progress, "inserting clouds", paths.size(), paths.size());
  if (!map) {
    MapFrame frame;
    frame.crs = new_map.crs;
    if (new_map.frame_origin) frame.origin = *new_map.frame_origin;
    map.emplace(new_map.resolution, frame);
  }
  return report;
}

}  // namespace auvsurvey::map
