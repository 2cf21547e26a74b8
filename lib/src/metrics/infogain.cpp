#include "auvsurvey/metrics/infogain.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/core/parallel.hpp"
#include "auvsurvey/io/poses.hpp"
#include "auvsurvey/metrics/gain_cache.hpp"

namespace auvsurvey::metrics {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Each view costs tens of milliseconds at the default camera: a few million is already a day.
constexpr std::size_t kMaxGainCells = std::size_t{1} << 22;
const double kLn2 = std::log(2.0);

std::string metres(double v) { return human_number(v) + " m"; }

}  // namespace

double binary_entropy(double p) {
  if (!(p > 0.0 && p < 1.0)) return 0.0;
  return -p * std::log(p) - (1.0 - p) * std::log1p(-p);
}

void InfoGainOptions::validate() const {
  if (camera.width < 1 || camera.height < 1 || camera.width > 65536 || camera.height > 65536)
    throw UsageError("camera width and height must be between 1 and 65536 pixels");
  if (!(camera.fx > 0.0 && camera.fy > 0.0) || !std::isfinite(camera.fx) || !std::isfinite(camera.fy))
    throw UsageError("camera focal length must be positive (hfov between 0 and 180 degrees)");
  if (stride < 1 || stride > std::min(camera.width, camera.height))
    throw UsageError("stride must be between 1 and the smaller image side");
  if (!(max_range > 0.0 && max_range <= 1000.0)) throw UsageError("max-range must be in (0, 1000] m");
  if (!(altitude > 0.0 && altitude <= 1000.0))
    throw UsageError("altitude must be in (0, 1000] m: the camera must be above the seafloor");
  if (!(surface_radius >= 0.0 && surface_radius <= 100.0)) throw UsageError("surface-radius must be in [0, 100] m");
  if (!std::isfinite(yaw)) throw UsageError("yaw must be finite");
  if (threads < 1 || threads > 256) throw UsageError("threads must be between 1 and 256");
  if (hold_z && !std::isfinite(*hold_z)) throw UsageError("hold-z must be a finite number");
}

std::vector<Eigen::Vector3d> view_rays(const sensors::CameraModel& camera, int stride) {
  std::vector<Eigen::Vector3d> rays;
  const int cols = camera.width / stride, rows = camera.height / stride;
  rays.reserve(static_cast<std::size_t>(cols) * static_cast<std::size_t>(rows));
  const double centre = 0.5 * (stride - 1);  // of a stride x stride block of pixels
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) rays.push_back(camera.ray(c * stride + centre, r * stride + centre));
  return rays;
}

std::optional<double> first_occupied_probability(const map::OccupancyMap& map, const Eigen::Vector3d& origin,
                                                 const Eigen::Vector3d& direction, double max_range) {
  const std::optional<map::RayHit> hit = map.first_occupied(origin, direction, max_range);
  if (!hit) return std::nullopt;
  return hit->probability;
}

ViewGain view_gain(const map::OccupancyMap& map, const Pose& camera_pose, const std::vector<Eigen::Vector3d>& rays,
                   double max_range) {
  ViewGain gain;
  const Eigen::Matrix3d rotation = camera_pose.orientation.toRotationMatrix();
  // Kept between views (6 MB a thread at stride 1): fresh pages for every
  // view cost more than a tenth of casting its rays.
  thread_local std::vector<Eigen::Vector3d> directions;
  thread_local std::vector<double> p;
  directions.resize(rays.size());
  for (std::size_t i = 0; i < rays.size(); ++i) directions[i] = rotation * rays[i];
  map.first_occupied_probabilities(camera_pose.position, directions, max_range, p);
  // Summed in ray order, so the total is the same bytes however it was cast.
  // A map holds few distinct probabilities (clamped voxels, a few updates):
  // the entropy of each is computed once.
  struct Memo {
    double p = -1.0, h = 0.0;
  };
  Memo memo[64];
  for (double q : p) {
    ++gain.rays;
    if (!std::isnan(q)) {
      ++gain.rays_hit;
      std::uint64_t bits;
      std::memcpy(&bits, &q, sizeof bits);
      Memo& m = memo[(bits ^ (bits >> 29) ^ (bits >> 41)) & 63];
      if (m.p != q) m = Memo{q, binary_entropy(q)};
      gain.gain_nats += m.h;
    } else {
      gain.gain_nats += kLn2;
    }
  }
  return gain;
}

std::optional<double> local_surface_z(const map::OccupancyMap& map, double x, double y, double radius) {
  if (map.empty()) return std::nullopt;
  const map::ColumnGrid columns =
      map.columns(Eigen::Vector2d(x - radius, y - radius), Eigen::Vector2d(x + radius, y + radius));
  std::optional<double> top;
  for (const auto& c : columns.cells)
    if (!std::isnan(c.top_occupied_z) && (!top || c.top_occupied_z > *top)) top = c.top_occupied_z;
  if (!top) return top;
  // Back onto the voxel lattice: OctoMap's centres are floats.
  const double res = map.resolution(), z0 = map.frame().origin.z();
  return z0 + (std::round((*top - z0) / res - 0.5) + 0.5) * res;
}

std::vector<ViewGain> view_gains(const map::OccupancyMap& map, const std::vector<ViewPoint>& views,
                                 const InfoGainOptions& options, const ProgressFn& progress) {
  options.validate();
  const std::vector<Eigen::Vector3d> rays = view_rays(options.camera, options.stride);
  std::vector<ViewGain> gains(views.size());
  for (const auto& v : views)
    if (!map.addressable(v.position))
      throw Error("camera position " + human_number(v.position.x()) + "," + human_number(v.position.y()) + "," +
                  human_number(v.position.z()) + " lies outside the map's addressable cube");
  // Each view is computed whole by one thread, so sums (and so the output)
  // do not depend on the thread count.
  parallel_for(
      views.size(),
      [&](std::size_t k) {
        gains[k] = view_gain(map, downward_camera_pose(views[k].position, views[k].yaw), rays, options.max_range);
      },
      options.threads, 1, [&](std::size_t done) { report_progress(progress, "information gain", done, views.size()); });
  report_progress(progress, "information gain", views.size(), views.size());
  return gains;
}

std::vector<ViewPoint> views_from_table(const map::OccupancyMap& map, const io::CsvTable& table,
                                        const InfoGainOptions& options, bool use_altitude) {
  options.validate();
  const std::size_t cx = table.column("x_m"), cy = table.column("y_m");
  const std::size_t cz = use_altitude ? 0 : table.column("z_m");
  const std::optional<std::size_t> cyaw = table.find_column("yaw_rad");
  const bool quaternion = !cyaw && table.find_column("qw").has_value();
  // A path table without yaw_rad heads along the path (auvsurvey-formats(5)).
  std::vector<double> along;
  if (!cyaw && !quaternion) {
    std::vector<Eigen::Vector3d> points;
    for (std::size_t r = 0; r < table.rows(); ++r)
      points.emplace_back(table.number(r, cx), table.number(r, cy), use_altitude ? 0.0 : table.number(r, cz));
    along = io::headings_along(points);
  }
  std::vector<ViewPoint> views;
  views.reserve(table.rows());
  for (std::size_t r = 0; r < table.rows(); ++r) {
    ViewPoint v;
    v.position.x() = table.number(r, cx);
    v.position.y() = table.number(r, cy);
    // Past 1e9 m no map frame holds a camera (and the surface window's cells overflow).
    if (!(std::abs(v.position.x()) <= 1e9 && std::abs(v.position.y()) <= 1e9))
      throw Error(table.name(), table.line_of(r), "position is more than 1e9 m from the origin");
    if (cyaw) v.yaw = table.number(r, *cyaw);
    else if (quaternion) v.yaw = io::roll_pitch_yaw(io::pose_of_row(table, r).orientation).z();
    else v.yaw = along[r];
    const std::optional<double> surface = local_surface_z(map, v.position.x(), v.position.y(), options.surface_radius);
    if (use_altitude) {
      if (!surface)
        throw Error(table.name(), table.line_of(r),
                    "no top surface within " + metres(options.surface_radius) + " to hold the altitude above; give z_m");
      v.position.z() = *surface + options.altitude;
    } else {
      v.position.z() = table.number(r, cz);
      if (surface && v.position.z() <= *surface)
        throw Error(table.name(), table.line_of(r),
                    "camera at z " + metres(v.position.z()) + " is at or under the seafloor (top surface at z " +
                        metres(*surface) + ")");
    }
    if (!map.addressable(v.position))
      throw Error(table.name(), table.line_of(r), "camera position lies outside the map's addressable cube");
    views.push_back(v);
  }
  return views;
}

void write_view_gains_csv(std::ostream& out, const io::CsvTable& table, const std::vector<ViewPoint>& views,
                          const std::vector<ViewGain>& gains) {
  std::vector<std::string> header = table.header();
  for (const char* name : {"camera_z_m", "gain_nats", "gain_fraction", "rays", "rays_hit"}) header.push_back(name);
  io::CsvWriter csv(out, header);
  for (std::size_t r = 0; r < table.rows(); ++r) {
    for (std::size_t c = 0; c < table.header().size(); ++c) csv << std::string(table.field(r, c));
    const ViewGain& g = gains[r];
    csv << views[r].position.z() << g.gain_nats << (g.rays ? g.gain_nats / (g.rays * kLn2) : kNaN) << g.rays
        << g.rays_hit;
    csv.end_row();
  }
}

Grid infogain_grid(const map::OccupancyMap& map, const Area& area, double step, const InfoGainOptions& options,
                   const ProgressFn& progress) {
  options.validate();
  Grid grid;
  grid.lattice = lattice_over(area, step, kMaxGainCells);
  GainCache cache(grid.lattice, options);
  return cache.grid(map, progress);
}

double hold_surface_z(const map::OccupancyMap& map, const Area& area, double step, const InfoGainOptions& options) {
  options.validate();
  if (options.hold_z) return *options.hold_z;
  GainCache cache(lattice_over(area, step, kMaxGainCells), options);
  return cache.hold_z(map);
}

}  // namespace auvsurvey::metrics
