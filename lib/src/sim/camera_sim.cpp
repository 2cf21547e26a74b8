#include "auvsurvey/sim/camera_sim.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/quantity_error.hpp"
#include "auvsurvey/core/parallel.hpp"
#include "auvsurvey/io/path.hpp"

namespace auvsurvey::sim {
namespace {

std::mt19937_64 stream_for(std::uint64_t seed, std::size_t view, int side) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(view), static_cast<std::uint32_t>(side)};
  return std::mt19937_64(seq);
}

std::vector<Eigen::Vector3d> pixel_rays(const sensors::CameraModel& camera, const Eigen::Matrix3d& rotation, int step) {
  std::vector<Eigen::Vector3d> rays;
  rays.reserve(static_cast<std::size_t>((camera.width + step - 1) / step) * ((camera.height + step - 1) / step));
  for (int v = 0; v < camera.height; v += step)
    for (int u = 0; u < camera.width; u += step) rays.push_back(rotation * camera.ray(u, v));
  return rays;
}

std::uint32_t pack(const Eigen::Vector3d& rgb) {
  auto c = [](double v) { return static_cast<std::uint32_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0)); };
  return (c(rgb.x()) << 16) | (c(rgb.y()) << 8) | c(rgb.z());
}

// The mesh's facets would shade as visible flat triangles; where the hit lies
// on the DEM surface, the DEM's smooth (central-difference) normal is used.
Eigen::Vector3d shading_normal(const terrain::Terrain& terrain, const Hit& hit) {
  const double step = terrain.dem.dx > 0.0 ? terrain.dem.dx : 0.0;
  if (step <= 0.0) return hit.normal;
  const double x = hit.point.x(), y = hit.point.y();
  const double z = terrain.height_at(x, y);
  if (!std::isfinite(z) || std::abs(z - hit.point.z()) > 2.0 * step) return hit.normal;
  const double zx0 = terrain.height_at(x - step, y), zx1 = terrain.height_at(x + step, y);
  const double zy0 = terrain.height_at(x, y - step), zy1 = terrain.height_at(x, y + step);
  if (!std::isfinite(zx0 + zx1 + zy0 + zy1)) return hit.normal;
  Eigen::Vector3d n(-(zx1 - zx0) / (2.0 * step), -(zy1 - zy0) / (2.0 * step), 1.0);
  n.normalize();
  return n.dot(hit.normal) < 0.0 ? Eigen::Vector3d(-n) : n;
}

// Rays are traced in chunks of this many on the library's pool (a ray costs
// microseconds, so smaller chunks spend more on hand-out than on work); each
// result lands at its own index, so the output never depends on the thread
// count or schedule (Embree traces a committed scene from any thread).
constexpr std::size_t kRayGrain = 1024;

std::vector<std::optional<Hit>> cast_parallel(const Raycaster& raycaster, const Eigen::Vector3d& origin,
                                              const std::vector<Eigen::Vector3d>& rays, double max_range) {
  std::vector<std::optional<Hit>> hits(rays.size());
  parallel_for(
      rays.size(), [&](std::size_t i) { hits[i] = raycaster.cast(origin, rays[i], max_range); }, 0, kRayGrain);
  return hits;
}

}  // namespace

void CameraSimOptions::validate() const {
  const auto& c = camera;
  if (c.width < 16 || c.height < 16 || c.width > 16384 || c.height > 16384)
    throw UsageError("image size must be 16 to 16384 pixels a side");
  if (!(c.fx > 0.0) || !std::isfinite(c.fx) || !(c.fy > 0.0) || !std::isfinite(c.fy))
    throw UsageError("focal length must be positive");
  if (!(c.baseline > 0.0) || c.baseline > 10.0) throw UsageError("baseline must be positive, at most 10 m");
  if (!(exposure_range > 0.0) || !std::isfinite(exposure_range)) throw UsageError("exposure range must be positive");
  if (!(exposure_level > 0.0) || !std::isfinite(exposure_level)) throw UsageError("exposure level must be positive");
  if (!(attenuation >= 0.0) || attenuation > 100.0) throw QuantityError("attenuation", " must be 0 to 100 per metre");
  if (!(backscatter >= 0.0) || backscatter > 1.0) throw QuantityError("backscatter", " must be 0 to 1");
  if (!(noise_sigma >= 0.0) || noise_sigma > 255.0) throw QuantityError("noise", " must be 0 to 255 grey levels");
  if (!(max_range > 0.0) || !std::isfinite(max_range)) throw UsageError("maximum range must be positive");
}

CameraSimulator::CameraSimulator(const terrain::Terrain& terrain, CameraSimOptions options)
    : terrain_(terrain), options_(std::move(options)), raycaster_(terrain.mesh) {
  options_.validate();
}

RenderedPair CameraSimulator::render(const Pose& left_camera, std::size_t view) const {
  const auto& cam = options_.camera;
  const Eigen::Matrix3d rotation = left_camera.orientation.toRotationMatrix();
  const Eigen::Vector3d origins[2] = {left_camera.position,
                                      left_camera.position + rotation * Eigen::Vector3d(cam.baseline, 0.0, 0.0)};
  // One strobe midway between the lenses.
  const Eigen::Vector3d light = left_camera.position + rotation * Eigen::Vector3d(0.5 * cam.baseline, 0.0, 0.0);
  const double c = options_.attenuation;
  const double r0 = options_.exposure_range;
  const double gain = options_.exposure_level * r0 * r0 * std::exp(2.0 * c * r0);
  const double water = options_.backscatter * (1.0 - std::exp(-c * options_.max_range));
  const std::vector<Eigen::Vector3d> rays = pixel_rays(cam, rotation, 1);

  RenderedPair out;
  for (int side = 0; side < 2; ++side) {
    sensors::Image8& image = side == 0 ? out.left : out.right;
    image.width = cam.width;
    image.height = cam.height;
    image.channels = 3;
    image.pixels.resize(image.size() * 3);
    const auto hits = cast_parallel(raycaster_, origins[side], rays, options_.max_range);
    std::mt19937_64 rng = stream_for(options_.seed, view, side);
    std::normal_distribution<double> noise(0.0, options_.noise_sigma / 255.0);
    out.rays += rays.size();
    for (std::size_t i = 0; i < rays.size(); ++i) {
      Eigen::Vector3d radiance = Eigen::Vector3d::Constant(water);
      if (const auto& hit = hits[i]) {
        ++out.hits;
        const Eigen::Vector3d to_light = light - hit->point;
        const double light_distance = to_light.norm();
        const double lambert = std::max(0.0, shading_normal(terrain_, *hit).dot(to_light) / light_distance);
        const Eigen::Vector3d albedo = terrain_.albedo_at(hit->point.x(), hit->point.y());
        radiance = albedo * (lambert * gain / (light_distance * light_distance) *
                             std::exp(-c * (light_distance + hit->distance)));
        radiance.array() += options_.backscatter * (1.0 - std::exp(-c * hit->distance));
      }
      for (int k = 0; k < 3; ++k) {
        const double v = radiance[k] + (options_.noise_sigma > 0.0 ? noise(rng) : 0.0);
        image.pixels[3 * i + k] = static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0));
      }
    }
  }
  return out;
}

io::PointCloud CameraSimulator::fast_cloud(const Pose& left_camera, std::size_t view,
                                           const FastCloudOptions& options) const {
  if (options.pixel_step < 1 || options.pixel_step > 1024) throw UsageError("pixel step must be 1 to 1024");
  if (!(options.disparity_sigma >= 0.0) || !std::isfinite(options.disparity_sigma))
    throw UsageError("disparity sigma must not be negative");
  const auto& cam = options_.camera;
  const Eigen::Matrix3d rotation = left_camera.orientation.toRotationMatrix();
  const Eigen::Vector3d right_origin = left_camera.position + rotation * Eigen::Vector3d(cam.baseline, 0.0, 0.0);
  const std::vector<Eigen::Vector3d> rays = pixel_rays(cam, rotation, options.pixel_step);
  const double max_range = options.max_range > 0.0 ? std::min(options.max_range, options_.max_range) : options_.max_range;
  const auto hits = cast_parallel(raycaster_, left_camera.position, rays, max_range);
  std::mt19937_64 rng = stream_for(options_.seed, view, 2);
  std::normal_distribution<double> unit(0.0, 1.0);
  io::PointCloud cloud;
  cloud.viewpoint_position = left_camera.position;
  cloud.viewpoint_orientation = left_camera.orientation;
  cloud.has_viewpoint = true;
  cloud.stereo = io::StereoSource{cam.fx, cam.baseline, options.disparity_sigma};
  // Whether the right camera sees each hit: inside its image and not occluded.
  std::vector<char> seen_by_right(rays.size(), 1);
  if (options.require_right_view)
    parallel_for(rays.size(), [&](std::size_t i) {
      const auto& hit = hits[i];
      if (!hit) return;
      const Eigen::Vector3d in_right = rotation.transpose() * (hit->point - right_origin);
      const double u = cam.fx * in_right.x() / in_right.z() + cam.cx;
      if (in_right.z() <= 0.0 || u < -0.5 || u > cam.width - 0.5) {
        seen_by_right[i] = 0;
        return;
      }
      const Eigen::Vector3d to_point = hit->point - right_origin;
      const double distance = to_point.norm();
      const auto seen = raycaster_.cast(right_origin, to_point / distance, distance + 1.0);
      if (seen && seen->distance < distance - 1e-3 * std::max(1.0, distance)) seen_by_right[i] = 0;
    }, 0, kRayGrain);
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const auto& hit = hits[i];
    if (!hit || hit->distance < options.min_range) continue;
    // A draw for every hit, kept or not, so one point's fate never shifts
    // the noise of the others.
    const double draw = unit(rng);
    const Eigen::Vector3d in_camera = rotation.transpose() * (hit->point - left_camera.position);
    const double z = in_camera.z();
    if (z <= 0.0 || !seen_by_right[i]) continue;
    const double sigma = cam.depth_sigma(z, options.disparity_sigma);
    const double scale = (z + sigma * draw) / z;
    if (!(scale > 0.0)) continue;
    cloud.points.push_back(left_camera.position + rays[i] * (hit->distance * scale));
    cloud.rgb.push_back(pack(terrain_.albedo_at(hit->point.x(), hit->point.y())));
  }
  return cloud;
}

std::vector<Pose> camera_poses_from_path(const terrain::Terrain& terrain, const io::CsvTable& path, double altitude) {
  if (!(altitude > 0.0) || !std::isfinite(altitude) || altitude > 1000.0)
    throw QuantityError("altitude", " must be positive (at most 1000 m)");
  // The path-table rules of auvsurvey-formats(5): x_m, y_m, z_m required, a
  // missing yaw_rad is the direction to the next waypoint.
  const Path waypoints = io::read_path(path);
  std::vector<Pose> poses;
  for (std::size_t r = 0; r < waypoints.size(); ++r) {
    const double px = waypoints[r].position.x(), py = waypoints[r].position.y();
    const double ground = terrain.height_at(px, py);
    if (!std::isfinite(ground))
      throw Error(path.name(), path.line_of(r), "waypoint is off the terrain (no seafloor height under it)");
    poses.push_back(downward_camera_pose(Eigen::Vector3d(px, py, ground + altitude), waypoints[r].yaw));
  }
  return poses;
}

CloudToMeshDistance cloud_to_mesh_distance(const Raycaster& raycaster, const io::PointCloud& cloud) {
  CloudToMeshDistance result;
  result.points = cloud.points.size();
  std::vector<double> distances;
  distances.reserve(cloud.points.size());
  const Eigen::Vector3d up(0.0, 0.0, 1.0);
  for (const auto& p : cloud.points) {
    double best = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector3d& d : {up, Eigen::Vector3d(-up)})
      if (auto hit = raycaster.cast(p, d, 100.0)) best = std::min(best, hit->distance);
    if (cloud.has_viewpoint) {
      const Eigen::Vector3d ray = p - cloud.viewpoint_position;
      const double range = ray.norm();
      if (range > 0.0)
        if (auto hit = raycaster.cast(cloud.viewpoint_position, ray / range, range + 100.0))
          best = std::min(best, std::abs(hit->distance - range));
    }
    if (std::isfinite(best)) distances.push_back(best);
  }
  result.measured = distances.size();
  if (distances.empty()) return result;
  double sum = 0.0;
  for (double d : distances) sum += d;
  result.mean = sum / distances.size();
  const std::size_t k = std::min(distances.size() - 1, static_cast<std::size_t>(std::ceil(0.95 * distances.size())) - 1);
  std::nth_element(distances.begin(), distances.begin() + k, distances.end());
  result.p95 = distances[k];
  result.max = *std::max_element(distances.begin(), distances.end());
  return result;
}

}  // namespace auvsurvey::sim
