#include "auvsurvey/map/insert.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "auvsurvey/core/error.hpp"

namespace auvsurvey::map {

void StereoModel::validate() const {
  if (!(focal_px > 0.0) || !std::isfinite(focal_px)) throw UsageError("focal-px must be positive");
  if (!(baseline_m > 0.0) || !std::isfinite(baseline_m)) throw UsageError("baseline-m must be positive");
  if (!(disparity_sigma_px >= 0.0) || !std::isfinite(disparity_sigma_px))
    throw UsageError("disparity-sigma-px must be 0 or positive");
}

double StereoModel::weight(double z, double resolution) const {
  const double sigma = depth_sigma(z);
  if (!(sigma > 0.0)) return 1.0;
  return std::max(1e-6, std::erf(resolution / (2.0 * std::sqrt(2.0) * sigma)));
}

EvidenceModel parse_evidence_model(const std::string& text) {
  if (text == "constant") return EvidenceModel::constant;
  if (text == "stereo") return EvidenceModel::stereo;
  throw UsageError("unknown sensor model '" + text + "' (constant or stereo)");
}

namespace {

// The parameters an InsertOptions sets win over the cloud's and the defaults.
void apply_given(const InsertOptions& options, StereoModel& m) {
  if (options.focal_px) m.focal_px = *options.focal_px;
  if (options.baseline_m) m.baseline_m = *options.baseline_m;
  if (options.disparity_sigma_px) m.disparity_sigma_px = *options.disparity_sigma_px;
}

}  // namespace

void InsertOptions::validate() const {
  model.validate();
  if (!(supersede_m >= 0.0 && supersede_m <= 10.0)) throw UsageError("supersede must be 0 to 10 m");
  if (evidence == EvidenceModel::stereo) {
    StereoModel given;
    apply_given(*this, given);
    given.validate();
  }
}

StereoModel stereo_model_for(const io::PointCloud& cloud, const InsertOptions& options) {
  StereoModel m;
  if (cloud.stereo) {
    m.focal_px = cloud.stereo->focal_px;
    m.baseline_m = cloud.stereo->baseline_m;
    if (cloud.stereo->disparity_sigma_px >= 0.0) m.disparity_sigma_px = cloud.stereo->disparity_sigma_px;
  }
  apply_given(options, m);
  return m;
}

std::vector<PointEvidence> stereo_evidence(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& origin,
                                           const std::optional<Eigen::Vector3d>& optical_axis,
                                           const SensorModel& model, const StereoModel& stereo, double resolution) {
  stereo.validate();
  const double l_hit = std::log(model.p_hit / (1.0 - model.p_hit));
  const double l_miss = std::log(model.p_miss / (1.0 - model.p_miss));
  auto probability = [](double l) { return 1.0 / (1.0 + std::exp(-l)); };
  std::vector<PointEvidence> evidence;
  evidence.reserve(points.size());
  for (const auto& p : points) {
    const Eigen::Vector3d ray = p - origin;
    double z = optical_axis ? ray.dot(*optical_axis) : 0.0;
    if (!(z > 0.0)) z = ray.norm();
    const double c = stereo.weight(z, resolution);
    // c = 1 must give the model's own probabilities bit for bit (the
    // constant model's leaves), not a round trip through log and exp.
    evidence.push_back(c >= 1.0 ? PointEvidence{model.p_hit, model.p_miss}
                                : PointEvidence{probability(c * l_hit), probability(c * l_miss)});
  }
  return evidence;
}

Eigen::Vector3d sensor_origin_of(const io::PointCloud& cloud, const std::string& name, const InsertOptions& options) {
  if (options.sensor_origin) return *options.sensor_origin;
  if (!cloud.has_viewpoint)
    throw Error(name, "the cloud has no VIEWPOINT header line; give the sensor origin with --origin");
  return cloud.viewpoint_position;
}

namespace {

// The voxels within `band` metres of the cloud's hits in the columns no
// camera has hit yet (InsertOptions::supersede_m): per column, the union of
// each hit's band, so a cloud's cost is bounded by its points even when
// outliers spread a column over hundreds of metres.
std::vector<Eigen::Vector3d> superseded_voxels(const OccupancyMap& map, const std::vector<Eigen::Vector3d>& points,
                                               const Eigen::Vector3d& origin, const SensorModel& model, double band) {
  const double r = map.resolution();
  const Eigen::Vector3d o = map.frame().origin;  // voxel faces lie on multiples of r from it
  const long reach = std::lround(std::ceil(band / r));
  // Ordered: the same voxels in the same order every run.
  std::map<std::pair<long, long>, std::vector<long>> columns;
  std::map<std::pair<long, long>, bool> seen_by_camera;
  for (const auto& p : points) {
    // Points insert_scan refuses or ignores: beyond the cube, no hit past the range.
    if (!map.addressable(p) || (model.max_range > 0.0 && (p - origin).norm() > model.max_range)) continue;
    const Eigen::Vector3d local = (p - o) / r;
    const std::pair<long, long> c{std::lround(std::floor(local.x())), std::lround(std::floor(local.y()))};
    auto seen = seen_by_camera.find(c);
    if (seen == seen_by_camera.end())
      seen = seen_by_camera.emplace(c, map.camera_hits(o.x() + (c.first + 0.5) * r, o.y() + (c.second + 0.5) * r) > 0)
                 .first;
    if (!seen->second) columns[c].push_back(std::lround(std::floor(local.z())));
  }
  std::vector<Eigen::Vector3d> voxels;
  for (auto& [c, ks] : columns) {
    std::sort(ks.begin(), ks.end());
    const double x = o.x() + (c.first + 0.5) * r, y = o.y() + (c.second + 0.5) * r;
    long next = std::numeric_limits<long>::min();  // first voxel not yet listed
    for (long k : ks)
      for (long z = std::max(k - reach, next); z <= k + reach; ++z, next = z) voxels.emplace_back(x, y, o.z() + (z + 0.5) * r);
  }
  return voxels;
}

}  // namespace

Scan scan_of_cloud(const io::PointCloud& cloud, const std::string& name, const InsertOptions& options,
                   double resolution) {
  Scan scan;
  scan.origin = sensor_origin_of(cloud, name, options);
  scan.points = cloud.points;
  scan.model = options.model;
  scan.supersede_m = options.supersede_m;
  if (options.evidence == EvidenceModel::stereo) {
    std::optional<Eigen::Vector3d> axis;
    if (cloud.has_viewpoint) axis = cloud.viewpoint_orientation.normalized() * Eigen::Vector3d::UnitZ();
    try {
      scan.evidence = stereo_evidence(cloud.points, scan.origin, axis, options.model, stereo_model_for(cloud, options),
                                      resolution);
    } catch (const Error& e) {
      throw Error(name, e.message());
    }
  }
  return scan;
}

void apply_scan(OccupancyMap& map, const Scan& scan) {
  if (scan.supersede_m > 0.0 && scan.model.camera_evidence)
    map.forget(superseded_voxels(map, scan.points, scan.origin, scan.model, scan.supersede_m));
  if (!scan.evidence.empty())
    map.insert_scan(scan.points, scan.origin, scan.model, scan.evidence);
  else
    map.insert_scan(scan.points, scan.origin, scan.model);
}

void insert_cloud(OccupancyMap& map, const io::PointCloud& cloud, const std::string& name,
                  const InsertOptions& options, InsertReport& report) {
  const Scan scan = scan_of_cloud(cloud, name, options, map.resolution());
  try {
    apply_scan(map, scan);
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
  options.validate();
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
      try {
        map.emplace(new_map.resolution, frame);
      } catch (const Error& e) {
        throw Error(paths[i], e.message());  // a frame origin chosen from this cloud, past 1e9 m
      }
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
