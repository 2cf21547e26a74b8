#include "auvsurvey/map/occupancy_map.hpp"

#include <cmath>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/csv.hpp"

namespace auvsurvey::map {
namespace {

// OctoMap's tree depth: keys are 16 bits, leaves sit at depth 16.
constexpr unsigned kTreeDepth = 16;

octomap::point3d to_local(const Eigen::Vector3d& world, const MapFrame& frame) {
  Eigen::Vector3d local = world - frame.origin;
  return octomap::point3d(static_cast<float>(local.x()), static_cast<float>(local.y()),
                          static_cast<float>(local.z()));
}

Eigen::Vector3d to_world(const octomap::point3d& local, const MapFrame& frame) {
  return Eigen::Vector3d(local.x(), local.y(), local.z()) + frame.origin;
}

void check_probability(const char* name, double p) {
  if (!(p > 0.0 && p < 1.0)) throw UsageError(std::string(name) + " must lie strictly between 0 and 1");
}

}  // namespace

void SensorModel::validate() const {
  check_probability("p-hit", p_hit);
  check_probability("p-miss", p_miss);
  check_probability("clamp-min", clamp_min);
  check_probability("clamp-max", clamp_max);
  if (p_hit <= 0.5) throw UsageError("p-hit must be above 0.5 (a hit is evidence of occupancy)");
  if (p_miss >= 0.5) throw UsageError("p-miss must be below 0.5 (a pass-through is evidence of free space)");
  if (clamp_min >= clamp_max) throw UsageError("clamp-min must be below clamp-max");
  if (!std::isfinite(max_range)) throw UsageError("max-range must be finite");
}

SensorModel SensorModel::camera() { return SensorModel{0.7, 0.4, 10.0, 0.1192, 0.971, true}; }
SensorModel SensorModel::sonar() { return SensorModel{0.6, 0.45, 200.0, 0.1192, 0.971}; }

const char* label_name(Label label) {
  switch (label) {
    case Label::free: return "free";
    case Label::uncertain: return "uncertain";
    case Label::occupied: return "occupied";
    default: return "unknown";
  }
}

OccupancyMap::OccupancyMap(double resolution, MapFrame frame) : frame_(std::move(frame)) {
  if (!std::isfinite(resolution) || resolution < 1e-4 || resolution > 1e3)
    throw UsageError("resolution must be between 0.0001 and 1000 m");
  if (!frame_.origin.allFinite()) throw UsageError("map frame origin must be finite");
  tree_ = std::make_unique<octomap::OcTree>(resolution);
}

OccupancyMap::OccupancyMap(OccupancyMap&&) noexcept = default;
OccupancyMap& OccupancyMap::operator=(OccupancyMap&&) noexcept = default;
OccupancyMap::~OccupancyMap() = default;

double OccupancyMap::resolution() const { return tree_->getResolution(); }

double OccupancyMap::addressable_half_extent() const {
  return resolution() * static_cast<double>(1 << (kTreeDepth - 1));
}

bool OccupancyMap::addressable(const Eigen::Vector3d& world) const {
  if (!world.allFinite()) return false;
  octomap::OcTreeKey key;
  // Stay one voxel inside: OctoMap's ray walk needs the neighbouring key too.
  Eigen::Vector3d local = world - frame_.origin;
  if (local.cwiseAbs().maxCoeff() >= addressable_half_extent() - resolution()) return false;
  return tree_->coordToKeyChecked(to_local(world, frame_), key);
}

void OccupancyMap::insert_scan(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& sensor_origin,
                               const SensorModel& model) {
  model.validate();
  auto outside = [&](const Eigen::Vector3d& p, const std::string& what) {
    auto xyz = [](const Eigen::Vector3d& v) {
      return "(" + io::format_double(v.x()) + ", " + io::format_double(v.y()) + ", " + io::format_double(v.z()) + ")";
    };
    return Error(what + " " + xyz(p) + " lies outside the map's addressable cube of +-" +
                 io::format_double(addressable_half_extent()) + " m around its frame origin " + xyz(frame_.origin) +
                 "; use a coarser resolution or another frame origin");
  };
  if (!addressable(sensor_origin)) throw outside(sensor_origin, "sensor origin");
  octomap::Pointcloud cloud;
  cloud.reserve(points.size());
  for (const auto& p : points) {
    if (!addressable(p)) throw outside(p, "point");
    cloud.push_back(to_local(p, frame_));
  }
  tree_->setProbHit(model.p_hit);
  tree_->setProbMiss(model.p_miss);
  tree_->setClampingThresMin(model.clamp_min);
  tree_->setClampingThresMax(model.clamp_max);
  // OctoMap reads a negative range as "no limit" but 0 as "cut every ray at the sensor".
  const double max_range = model.max_range > 0.0 ? model.max_range : -1.0;
  tree_->insertPointCloud(cloud, to_local(sensor_origin, frame_), max_range, false, false);
  if (model.camera_evidence) record_camera_hits(points, sensor_origin, max_range);
}

std::optional<double> OccupancyMap::probability(const Eigen::Vector3d& world) const {
  if (!addressable(world)) return std::nullopt;
  const octomap::OcTreeNode* node = tree_->search(to_local(world, frame_));
  if (!node) return std::nullopt;
  return node->getOccupancy();
}

Label OccupancyMap::label(const Eigen::Vector3d& world, const LabelThresholds& thresholds) const {
  auto p = probability(world);
  if (!p) return Label::unknown;
  if (*p > thresholds.occupied) return Label::occupied;
  if (*p < thresholds.free) return Label::free;
  return Label::uncertain;
}

std::optional<Eigen::Vector3d> OccupancyMap::cast_ray(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                                      double max_range) const {
  if (!addressable(origin) || !direction.allFinite() || direction.norm() == 0.0) return std::nullopt;
  octomap::point3d end;
  const Eigen::Vector3d d = direction.normalized();
  octomap::point3d dir(static_cast<float>(d.x()), static_cast<float>(d.y()), static_cast<float>(d.z()));
  if (!tree_->castRay(to_local(origin, frame_), dir, end, /*ignoreUnknownCells=*/true, max_range)) return std::nullopt;
  return to_world(end, frame_);
}

void OccupancyMap::for_each_leaf(const std::function<void(const Leaf&)>& visit) const {
  for (auto it = tree_->begin_leafs(), end = tree_->end_leafs(); it != end; ++it) {
    Leaf leaf;
    leaf.center = to_world(it.getCoordinate(), frame_);
    leaf.size = it.getSize();
    leaf.log_odds = it->getLogOdds();
    leaf.probability = it->getOccupancy();
    leaf.depth = it.getDepth();
    visit(leaf);
  }
}

std::size_t OccupancyMap::leaf_count() const { return tree_->getNumLeafNodes(); }
bool OccupancyMap::empty() const { return tree_->size() == 0; }

void OccupancyMap::bounds(Eigen::Vector3d& min, Eigen::Vector3d& max) const {
  if (empty()) {
    min = max = frame_.origin;
    return;
  }
  double x0, y0, z0, x1, y1, z1;
  tree_->getMetricMin(x0, y0, z0);
  tree_->getMetricMax(x1, y1, z1);
  min = Eigen::Vector3d(x0, y0, z0) + frame_.origin;
  max = Eigen::Vector3d(x1, y1, z1) + frame_.origin;
}

ColumnGrid OccupancyMap::columns(const Eigen::Vector2d& min, const Eigen::Vector2d& max, std::size_t max_cells) const {
  if (!min.allFinite() || !max.allFinite() || (max.array() < min.array()).any())
    throw UsageError("column box must have finite corners with min <= max");
  const double res = resolution();
  ColumnGrid grid;
  grid.resolution = res;
  // Snap the box to the octree's voxel lattice (voxel centres at (k + 0.5) res in local frame).
  const Eigen::Vector2d o = frame_.origin.head<2>();
  const double kx0 = std::floor((min.x() - o.x()) / res), kx1 = std::floor((max.x() - o.x()) / res);
  const double ky0 = std::floor((min.y() - o.y()) / res), ky1 = std::floor((max.y() - o.y()) / res);
  const double nx = kx1 - kx0 + 1, ny = ky1 - ky0 + 1;
  if (nx * ny > static_cast<double>(max_cells))
    throw Error("column grid of " + std::to_string(static_cast<long long>(nx)) + " x " +
                std::to_string(static_cast<long long>(ny)) + " cells is larger than the limit");
  grid.nx = static_cast<std::size_t>(nx);
  grid.ny = static_cast<std::size_t>(ny);
  grid.x0 = o.x() + (kx0 + 0.5) * res;
  grid.y0 = o.y() + (ky0 + 0.5) * res;
  grid.cells.assign(grid.nx * grid.ny, ColumnSummary{});
  if (empty()) return grid;

  Eigen::Vector3d bmin, bmax;
  bounds(bmin, bmax);
  // The box of the first and last column centres: the box's own corners may
  // fall on a voxel face, where float keys and the double lattice above can
  // disagree and lose the edge column.
  const double x_last = grid.x0 + static_cast<double>(grid.nx - 1) * res;
  const double y_last = grid.y0 + static_cast<double>(grid.ny - 1) * res;
  const octomap::point3d lo = to_local(Eigen::Vector3d(grid.x0, grid.y0, bmin.z()), frame_);
  const octomap::point3d hi = to_local(Eigen::Vector3d(x_last, y_last, bmax.z()), frame_);
  const double thres = tree_->getOccupancyThres();
  for (auto it = tree_->begin_leafs_bbx(lo, hi), end = tree_->end_leafs_bbx(); it != end; ++it) {
    const double size = it.getSize();
    const octomap::point3d c = it.getCoordinate();
    const double p = it->getOccupancy();
    const bool occupied = p > thres;
    const auto cells_per_edge = static_cast<long long>(std::llround(size / res));
    // A pruned leaf covers cells_per_edge^2 columns and cells_per_edge voxels in each.
    const double left = c.x() - size / 2.0, bottom = c.y() - size / 2.0;
    const long long ix_first = std::llround(left / res - kx0), iy_first = std::llround(bottom / res - ky0);
    const double top_voxel_z = c.z() + size / 2.0 - res / 2.0 + frame_.origin.z();
    for (long long dy = 0; dy < cells_per_edge; ++dy) {
      const long long iy = iy_first + dy;
      if (iy < 0 || iy >= static_cast<long long>(grid.ny)) continue;
      for (long long dx = 0; dx < cells_per_edge; ++dx) {
        const long long ix = ix_first + dx;
        if (ix < 0 || ix >= static_cast<long long>(grid.nx)) continue;
        ColumnSummary& cell = grid.cells[static_cast<std::size_t>(iy) * grid.nx + static_cast<std::size_t>(ix)];
        if (cell.known_voxels == 0 || p > cell.max_probability) cell.max_probability = p;
        cell.known_voxels += static_cast<std::size_t>(cells_per_edge);
        if (occupied) {
          cell.occupied_voxels += static_cast<std::size_t>(cells_per_edge);
          if (std::isnan(cell.top_occupied_z) || top_voxel_z > cell.top_occupied_z) cell.top_occupied_z = top_voxel_z;
        }
      }
    }
  }
  return grid;
}

Eigen::Vector3d choose_frame_origin(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& sensor_origin,
                                    double resolution) {
  const double comfortable = resolution * static_cast<double>(1 << (kTreeDepth - 1)) / 4.0;
  bool fits = sensor_origin.cwiseAbs().maxCoeff() < comfortable;
  Eigen::Vector3d sum = sensor_origin;
  for (const auto& p : points) {
    fits = fits && p.cwiseAbs().maxCoeff() < comfortable;
    sum += p;
  }
  if (fits) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d centroid = sum / static_cast<double>(points.size() + 1);
  return (centroid / 100.0).array().round().matrix() * 100.0;
}

}  // namespace auvsurvey::map
