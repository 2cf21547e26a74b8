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

// A stereo camera's range-dependent evidence (issue 13 item 6, the paper's
// future work). Depth from disparity has the error sigma_z = z^2 sigma_d /
// (f b) at depth z, so a far return is weaker evidence than a near one. A
// return counts as a fraction c of a full measurement, the chance that its
// depth error stays within the voxel's edge r (a Gaussian error):
//   c = erf(r / (2 sqrt(2) sigma_z)),
// and both its hit and the misses along its ray move the log-odds by c times
// the model's constant p_hit and p_miss (l_hit = c logit(p_hit), l_miss =
// c logit(p_miss)). sigma_d = 0 gives c = 1: the constant model exactly. The
// misses take one weight a ray, so free space far in front of a return is
// weakened as much as the voxels next to it; it is passed by many rays and
// saturates at the clamp all the same.
struct StereoModel {
  double focal_px = 886.8;          // the rectified focal length, pixels (the paper's camera)
  double baseline_m = 0.12;         // metres
  double disparity_sigma_px = 0.2;  // the disparity error, pixels (cam-sim's fast-mode default)

  // Throws UsageError naming the bad parameter.
  void validate() const;
  double depth_sigma(double z) const { return z * z * disparity_sigma_px / (focal_px * baseline_m); }
  // The weight c of a return at depth z in a map of voxel edge `resolution`,
  // at least 1e-6 so that a hit stays evidence of occupancy.
  double weight(double z, double resolution) const;
};

enum class EvidenceModel { constant, stereo };
// "constant" or "stereo"; UsageError otherwise.
EvidenceModel parse_evidence_model(const std::string& text);

struct InsertOptions {
  SensorModel model = SensorModel::camera();
  // Ray origin for every cloud, overriding the clouds' VIEWPOINT.
  std::optional<Eigen::Vector3d> sensor_origin;
  // constant: the model's p_hit and p_miss for every return (stock OctoMap);
  // stereo: weighted by each return's depth error (StereoModel).
  EvidenceModel evidence = EvidenceModel::constant;
  // The stereo model's parameters: one set here wins; one left unset comes
  // from the cloud's auvsurvey-stereo header line (io::StereoSource), else
  // is StereoModel's default (the paper's camera).
  std::optional<double> focal_px, baseline_m, disparity_sigma_px;
  // Camera evidence supersedes coarser evidence (metres; 0: off, stock
  // OctoMap's update). In a column a camera hits for the first time, what
  // the map knew within this distance of the scan's hits there (above and
  // below) is forgotten before the scan is inserted. The sonar's footprint
  // puts occupied voxels under the true surface, where no camera ray
  // reaches to clear them; without this they stay in the map for good and
  // thicken the surface the camera resolves.
  double supersede_m = 0.0;

  // Throws UsageError naming the bad option: the sensor model, supersede_m,
  // and with the stereo model the parameters set here (a cloud's own line
  // is checked with its cloud). Needs no cloud, so a tool checks its options
  // before it reads any input.
  void validate() const;
};

// The stereo model for a cloud under `options` (see InsertOptions).
StereoModel stereo_model_for(const io::PointCloud& cloud, const InsertOptions& options);

// The stereo model's evidence for each point of a view from `origin`. The
// depth z is measured along `optical_axis` (the camera's +z, a unit vector),
// or is the range to the point when there is none or the point does not lie
// in front of it.
std::vector<PointEvidence> stereo_evidence(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& origin,
                                           const std::optional<Eigen::Vector3d>& optical_axis,
                                           const SensorModel& model, const StereoModel& stereo, double resolution);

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

// One scan as insert_cloud inserts it, apart from any map: its rays, the
// evidence of each (empty: the model's constant p_hit and p_miss), and how
// far camera hits supersede what a map knew (InsertOptions::supersede_m). A
// map set (map/map_set.hpp) keeps scans in spill files and replays them tile
// by tile.
struct Scan {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> points;
  std::vector<PointEvidence> evidence;
  SensorModel model;
  double supersede_m = 0.0;
};
// The scan of a cloud under `options`, for a map of voxel edge `resolution`
// (the stereo model's evidence depends on it). Throws Error naming the cloud.
Scan scan_of_cloud(const io::PointCloud& cloud, const std::string& name, const InsertOptions& options,
                   double resolution);
// What insert_cloud does with the scan: forgets what the camera supersedes,
// then OccupancyMap::insert_scan.
void apply_scan(OccupancyMap& map, const Scan& scan);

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
