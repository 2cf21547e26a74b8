#include "auvsurvey/metrics/infogain.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <thread>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/poses.hpp"

namespace auvsurvey::metrics {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kLn2 = std::log(2.0);

std::string metres(double v) { return io::format_double(v) + " m"; }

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
  const std::optional<Eigen::Vector3d> hit = map.cast_ray(origin, direction, max_range);
  if (!hit) return std::nullopt;
  return map.probability(*hit);
}

ViewGain view_gain(const map::OccupancyMap& map, const Pose& camera_pose, const std::vector<Eigen::Vector3d>& rays,
                   double max_range) {
  ViewGain gain;
  const Eigen::Matrix3d rotation = camera_pose.orientation.toRotationMatrix();
  for (const auto& ray : rays) {
    const std::optional<double> p = first_occupied_probability(map, camera_pose.position, rotation * ray, max_range);
    ++gain.rays;
    if (p) {
      ++gain.rays_hit;
      gain.gain_nats += binary_entropy(*p);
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
      throw Error("camera position " + io::format_double(v.position.x()) + "," + io::format_double(v.position.y()) + "," +
                  io::format_double(v.position.z()) + " lies outside the map's addressable cube");
  // Each view is computed whole by one thread, so sums (and so the output)
  // do not depend on the thread count.
  std::atomic<std::size_t> next{0}, done{0};
  auto work = [&] {
    for (std::size_t k = next++; k < views.size(); k = next++) {
      gains[k] = view_gain(map, downward_camera_pose(views[k].position, views[k].yaw), rays, options.max_range);
      ++done;
    }
  };
  const unsigned threads = std::min<unsigned>(options.threads, static_cast<unsigned>(std::max<std::size_t>(1, views.size())));
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back(work);
  if (threads == 1 || !progress) {
    work();
  } else {
    // The calling thread works too and reports between views.
    for (std::size_t k = next++; k < views.size(); k = next++) {
      gains[k] = view_gain(map, downward_camera_pose(views[k].position, views[k].yaw), rays, options.max_range);
      ++done;
      report_progress(progress, "information gain", done.load(), views.size());
    }
  }
  for (auto& t : pool) t.join();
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
    for (std::size_t c = 0; c < table.header().size(); ++c) csv << table.field(r, c);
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
  // Each view costs about a second at the default camera: a few million is already days.
  grid.lattice = lattice_over(area, step, std::size_t{1} << 22);
  grid.crs = map.frame().crs;
  const Lattice& g = grid.lattice;

  std::vector<double> surface(g.size(), kNaN);
  double highest = kNaN;
  for (std::size_t j = 0; j < g.ny; ++j)
    for (std::size_t i = 0; i < g.nx; ++i) {
      report_progress(progress, "local seafloor", j * g.nx + i, g.size());
      if (auto z = local_surface_z(map, g.x_of(i), g.y_of(j), options.surface_radius)) {
        surface[j * g.nx + i] = *z;
        if (!(*z <= highest)) highest = *z;
      }
    }
  if (std::isnan(highest))
    throw Error("the map has no occupied voxel under the grid, so no seafloor to hold the altitude above");

  std::vector<ViewPoint> views(g.size());
  for (std::size_t j = 0; j < g.ny; ++j)
    for (std::size_t i = 0; i < g.nx; ++i) {
      const std::size_t k = j * g.nx + i;
      const double z = (std::isnan(surface[k]) ? highest : surface[k]) + options.altitude;
      views[k] = ViewPoint{Eigen::Vector3d(g.x_of(i), g.y_of(j), z), options.yaw};
    }
  const std::vector<ViewGain> gains = view_gains(map, views, options, progress);

  grid.layers.reserve(3);
  Layer& gain = grid.add_layer("gain_nats");
  Layer& fraction = grid.add_layer("gain_fraction");
  Layer& camera_z = grid.add_layer("camera_z_m");
  fraction.unit = "fraction of the maximum";
  for (std::size_t k = 0; k < g.size(); ++k) {
    gain.values[k] = gains[k].gain_nats;
    fraction.values[k] = gains[k].rays ? gains[k].gain_nats / (gains[k].rays * kLn2) : kNaN;
    camera_z.values[k] = views[k].position.z();
  }
  return grid;
}

}  // namespace auvsurvey::metrics
