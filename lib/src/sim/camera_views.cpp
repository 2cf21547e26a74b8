// Writing sequences of simulated views to disk, as cam-sim does.
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/io/poses.hpp"
#include "auvsurvey/sensors/stereo.hpp"
#include "auvsurvey/sensors/stereo_calibration.hpp"
#include "auvsurvey/sim/camera_sim.hpp"

namespace auvsurvey::sim {
namespace {

std::string numbered(const char* prefix, std::size_t i, const char* ext) {
  char name[64];
  std::snprintf(name, sizeof name, "%s-%04zu.%s", prefix, i, ext);
  return name;
}

}  // namespace

ViewsReport write_fast_views(const CameraSimulator& simulator, const std::vector<Pose>& poses,
                             const FastCloudOptions& options, double voxel, const std::string& output,
                             io::PcdEncoding encoding, const ProgressFn& progress, std::size_t first_view) {
  const bool single = io::extension(output) == "pcd" || output == "-";
  if (single && poses.size() != 1)
    throw UsageError("a single .pcd output takes one pose; give a folder for " + std::to_string(poses.size()));
  if (!single) std::filesystem::create_directories(output);
  const sensors::CameraModel& camera = simulator.options().camera;
  const std::size_t step = static_cast<std::size_t>(options.pixel_step);
  ViewsReport report;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    report_progress(progress, "casting", i, poses.size());
    io::PointCloud cloud = simulator.fast_cloud(poses[i], first_view + i, options);
    if (voxel > 0.0) cloud = sensors::voxel_downsample(cloud, voxel, "view " + std::to_string(i));
    report.points += cloud.points.size();
    report.rays += ((static_cast<std::size_t>(camera.width) + step - 1) / step) *
                   ((static_cast<std::size_t>(camera.height) + step - 1) / step);
    io::write_pcd_file(single ? output : (std::filesystem::path(output) / numbered("view", first_view + i, "pcd")).string(), cloud,
                       encoding);
    ++report.views;
  }
  report_progress(progress, "casting", poses.size(), poses.size());
  return report;
}

ViewsReport write_rendered_views(const CameraSimulator& simulator, const std::vector<Pose>& poses,
                                 const std::string& folder, const ProgressFn& progress, std::size_t first_view) {
  std::filesystem::create_directories(folder);
  const std::filesystem::path dir(folder);
  std::ostringstream table;
  std::vector<std::string> header = {"left_image", "right_image"};
  header.insert(header.end(), io::kPoseColumns.begin(), io::kPoseColumns.end());
  io::CsvWriter csv(table, header);
  ViewsReport report;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    report_progress(progress, "rendering", i, poses.size());
    const RenderedPair pair = simulator.render(poses[i], first_view + i);
    report.rays += pair.rays;
    const std::string left = numbered("left", first_view + i, "png"), right = numbered("right", first_view + i, "png");
    sensors::write_image((dir / left).string(), pair.left);
    sensors::write_image((dir / right).string(), pair.right);
    csv << left << right;
    io::write_pose_fields(csv, poses[i]);
    csv.end_row();
    ++report.views;
  }
  sensors::write_stereo_calibration((dir / "calibration.yml").string(),
                                    sensors::ideal_calibration(simulator.options().camera));
  io::write_file_atomically((dir / "poses.csv").string(), table.str());
  report_progress(progress, "rendering", poses.size(), poses.size());
  return report;
}

}  // namespace auvsurvey::sim
