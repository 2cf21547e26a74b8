#include "auvsurvey/map/occupancy_map.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <unordered_map>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/map/resolution.hpp"
#include "engine.hpp"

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

// Where stock castRay starts a ray: any origin whose float local
// coordinates have a key, the cube's outermost voxel layer included (castRay
// stops at the key range's end itself), so that a ray from anywhere meets
// what castRay meets. Far-off origins are refused before the float and int
// conversions, which would overflow.
bool ray_origin_key(const octomap::OcTree& tree, const MapFrame& frame, double half_extent,
                    const Eigen::Vector3d& world, octomap::OcTreeKey& key) {
  if (!world.allFinite() || (world - frame.origin).cwiseAbs().maxCoeff() > 2.0 * half_extent) return false;
  return tree.coordToKeyChecked(to_local(world, frame), key);
}

void check_probability(const char* name, double p) {
  if (!(p > 0.0 && p < 1.0)) throw UsageError(std::string(name) + " must lie strictly between 0 and 1");
}


// OccupancyOcTreeBase::computeUpdate's voxels (stock insertPointCloud's):
// hits at the points within max_range, misses along the rays (to the point,
// or cut at max_range) where no hit is, each voxel once; update(key, is_hit)
// is called once for each. The rays are marked in the engine's byte box, not
// gathered in hash sets. False, having done nothing, when the scan's box is
// too large for its rays (a few long rays far apart): the caller walks them.
template <typename Update>
bool insert_marked(const octomap::OcTree& tree, detail::ScanMarks& marks, const std::vector<octomap::point3d>& cloud,
                   const octomap::point3d& origin, double max_range, const Update& update) {
  octomap::OcTreeKey origin_key;
  const bool rays = tree.coordToKeyChecked(origin, origin_key);
  int lo[3] = {65535, 65535, 65535}, hi[3] = {0, 0, 0};
  auto grow = [&](const octomap::OcTreeKey& k) {
    for (int i = 0; i < 3; ++i) lo[i] = std::min(lo[i], int(k[i])), hi[i] = std::max(hi[i], int(k[i]));
  };
  if (rays) grow(origin_key);
  std::vector<detail::RayEnd> ends;
  ends.reserve(cloud.size());
  std::size_t steps = 0;
  for (const octomap::point3d& p : cloud) {
    const bool in_range = max_range < 0.0 || (p - origin).norm() <= max_range;
    detail::RayEnd r;
    if (in_range) {
      r.end = p;
    } else {
      const octomap::point3d direction = (p - origin).normalized();
      r.end = origin + direction * static_cast<float>(max_range);
    }
    if (!tree.coordToKeyChecked(r.end, r.key)) continue;
    r.hit = in_range;
    grow(r.key);
    ends.push_back(r);
    if (rays)
      for (int d = 0; d < 3; ++d) steps += static_cast<std::size_t>(std::abs(int(r.key[d]) - int(origin_key[d])));
  }
  if (lo[0] > hi[0]) return true;  // no voxel to update
  // The box is cleared voxel by voxel as it is read, so its size is paid for
  // twice; a few bytes a ray step is cheaper than walking the rays' keys.
  const std::size_t budget = std::min<std::size_t>(std::size_t{1} << 25, std::max<std::size_t>(1 << 16, 4 * steps));
  if (!marks.reset(lo, hi, budget)) return false;
  if (rays) detail::mark_rays(tree, origin, origin_key, ends.data(), ends.size(), marks);
  for (const detail::RayEnd& r : ends)
    if (r.hit) marks.mark[marks.index(r.key)] = detail::ScanMarks::kHit;
  std::uint8_t* mark = marks.mark.data();
  for (int z = 0; z < marks.n[2]; ++z)
    for (int y = 0; y < marks.n[1]; ++y) {
      std::uint8_t* row = mark + (static_cast<std::size_t>(z) * marks.n[1] + y) * marks.n[0];
      for (int x = 0; x < marks.n[0]; ++x) {
        if (!row[x]) continue;
        update(octomap::OcTreeKey(static_cast<octomap::key_type>(x + marks.lo[0]),
                                  static_cast<octomap::key_type>(y + marks.lo[1]),
                                  static_cast<octomap::key_type>(z + marks.lo[2])),
               (row[x] & detail::ScanMarks::kHit) != 0);
        row[x] = 0;
      }
    }
  for (const octomap::OcTreeKey& k : marks.outside) update(k, false);
  marks.outside.clear();
  return true;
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
  if (!std::isfinite(resolution) || resolution < kMinResolution || resolution > kMaxResolution)
    throw UsageError("resolution must be between 0.0001 and 1000 m");
  if (!frame_.origin.allFinite()) throw UsageError("map frame origin must be finite");
  if (frame_.origin.cwiseAbs().maxCoeff() > kMaxFrameOrigin)
    throw Error("map frame origin (" + human_number(frame_.origin.x()) + ", " + human_number(frame_.origin.y()) + ", " +
                human_number(frame_.origin.z()) +
                ") lies more than 1e9 m from zero (past any planet): no map file could hold it");
  tree_ = std::make_unique<octomap::OcTree>(resolution);
  engine_ = std::make_unique<detail::Engine>();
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
  insert_keys(points, sensor_origin, model, nullptr);
  record_hits(points, sensor_origin, model.max_range > 0.0 ? model.max_range : -1.0, model.camera_evidence);
}

void OccupancyMap::insert_scan(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& sensor_origin,
                               const SensorModel& model, const std::vector<PointEvidence>& evidence) {
  if (evidence.size() != points.size())
    throw UsageError("per-point evidence: " + std::to_string(evidence.size()) + " values for " +
                     std::to_string(points.size()) + " points");
  for (const auto& e : evidence) {
    if (!(e.p_hit > 0.5 && e.p_hit < 1.0)) throw UsageError("per-point p-hit must lie strictly between 0.5 and 1");
    if (!(e.p_miss > 0.0 && e.p_miss < 0.5)) throw UsageError("per-point p-miss must lie strictly between 0 and 0.5");
  }
  insert_keys(points, sensor_origin, model, &evidence);
  record_hits(points, sensor_origin, model.max_range > 0.0 ? model.max_range : -1.0, model.camera_evidence);
}

void OccupancyMap::insert_keys(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& sensor_origin,
                               const SensorModel& model, const std::vector<PointEvidence>* evidence) {
  model.validate();
  auto outside = [&](const Eigen::Vector3d& p, const std::string& what) {
    auto xyz = [](const Eigen::Vector3d& v) {
      return "(" + human_number(v.x()) + ", " + human_number(v.y()) + ", " + human_number(v.z()) + ")";
    };
    return Error(what + " " + xyz(p) + " lies outside the map's addressable cube of +-" +
                 human_number(addressable_half_extent()) + " m around its frame origin " + xyz(frame_.origin) +
                 "; use a coarser resolution or another frame origin");
  };
  if (!addressable(sensor_origin)) throw outside(sensor_origin, "sensor origin");
  std::vector<octomap::point3d> cloud;
  cloud.reserve(points.size());
  for (const auto& p : points) {
    if (!addressable(p)) throw outside(p, "point");
    cloud.push_back(to_local(p, frame_));
  }
  std::lock_guard<std::mutex> lock(engine_->mutex);
  octomap::OcTree& tree = *tree_;
  tree.setProbHit(model.p_hit);
  tree.setProbMiss(model.p_miss);
  tree.setClampingThresMin(model.clamp_min);
  tree.setClampingThresMax(model.clamp_max);
  const float lo = tree.getClampingThresMinLog(), hi = tree.getClampingThresMaxLog();
  const float hit = tree.getProbHitLog(), miss = tree.getProbMissLog();
  // OctoMap reads a negative range as "no limit" but 0 as "cut every ray at the sensor".
  const double max_range = model.max_range > 0.0 ? model.max_range : -1.0;
  const octomap::point3d origin = to_local(sensor_origin, frame_);

  detail::Engine& e = *engine_;
  detail::BrickGrid& bricks = e.bricks;
  // The grid's bricks hold every voxel where the tree would hold a pruned
  // leaf: a long run of scans (a sonar pass) is written into the tree now and
  // then, so that the grid never outgrows what the tree would hold.
  constexpr std::size_t kMaxBrickBytes = std::size_t{64} << 20;
  if (bricks.bytes() > kMaxBrickBytes) bricks.write_into(tree);
  const std::uint64_t version = ++e.version;
  e.pending = true;
  // OccupancyOcTreeBase::updateNode and updateNodeLogOdds, on a brick voxel.
  auto update = [&](detail::Brick& b, unsigned v, float u) {
    const std::uint64_t bit = std::uint64_t{1} << (v & 63);
    const bool known = b.known[v >> 6] & bit;
    if (known && ((u >= 0 && b.value[v] >= hi) || (u <= 0 && b.value[v] <= lo))) return;
    float x = b.value[v] + u;
    if (x < lo) x = lo;
    else if (x > hi) x = hi;
    b.value[v] = x;
    b.known[v >> 6] |= bit;
    b.dirty[v >> 6] |= bit;
  };
  auto voxel = [&](const octomap::OcTreeKey& key) -> detail::Brick& {
    detail::Brick& b = bricks.brick(tree, key);
    if (b.version != version) {
      b.version = version;
      e.changed_at[detail::brick_id(key)] = version;
    }
    return b;
  };
  auto in_range = [&](const octomap::point3d& p) { return max_range < 0.0 || (p - origin).norm() <= max_range; };
  // OccupancyOcTreeBase::computeUpdate's rays: to the point, or cut at max range.
  auto ray_keys = [&](const octomap::point3d& p) {
    if (in_range(p)) return tree.computeRayKeys(origin, p, e.ray);
    const octomap::point3d direction = (p - origin).normalized();
    const octomap::point3d new_end = origin + direction * static_cast<float>(max_range);
    return tree.computeRayKeys(origin, new_end, e.ray);
  };

  auto id_of = [](const octomap::OcTreeKey& k) { return detail::brick_id(k) << 9 | detail::voxel_index(k); };
  auto update_id = [&](std::uint64_t id, float u) {
    const octomap::OcTreeKey key = detail::brick_key(id >> 9, static_cast<unsigned>(id & 511));
    update(voxel(key), detail::voxel_index(key), u);
  };
  if (!evidence) {
    if (insert_marked(tree, e.marks, cloud, origin, max_range, [&](const octomap::OcTreeKey& key, bool is_hit) {
          update(voxel(key), detail::voxel_index(key), is_hit ? hit : miss);
        }))
      return;
    // Rays too far apart for the byte box: their keys, each voxel once, hits
    // winning over misses.
    std::vector<std::uint64_t> hit_ids, miss_ids;
    for (const auto& p : cloud) {
      octomap::OcTreeKey key;
      if (in_range(p) && tree.coordToKeyChecked(p, key)) hit_ids.push_back(id_of(key));
    }
    for (const auto& p : cloud)
      if (ray_keys(p))
        for (const auto& key : e.ray) miss_ids.push_back(id_of(key));
    for (auto* ids : {&hit_ids, &miss_ids}) {
      std::sort(ids->begin(), ids->end());
      ids->erase(std::unique(ids->begin(), ids->end()), ids->end());
    }
    for (std::uint64_t id : hit_ids) update_id(id, hit);
    std::size_t h = 0;
    for (std::uint64_t id : miss_ids) {
      while (h < hit_ids.size() && hit_ids[h] < id) ++h;
      if (h < hit_ids.size() && hit_ids[h] == id) continue;
      update_id(id, miss);
    }
    return;
  }
  // Per-point evidence: gather each voxel's strongest evidence, then update once.
  std::unordered_map<std::uint64_t, float> hits, misses;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    octomap::OcTreeKey key;
    if (!in_range(cloud[i]) || !tree.coordToKeyChecked(cloud[i], key)) continue;
    const float u = octomap::logodds((*evidence)[i].p_hit);
    auto [it, fresh] = hits.emplace(id_of(key), u);
    if (!fresh) it->second = std::max(it->second, u);
  }
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!ray_keys(cloud[i])) continue;
    const float u = octomap::logodds((*evidence)[i].p_miss);
    for (const auto& key : e.ray) {
      const std::uint64_t id = id_of(key);
      if (hits.count(id)) continue;
      auto [it, fresh] = misses.emplace(id, u);
      if (!fresh) it->second = std::min(it->second, u);
    }
  }
  for (const auto* set : {&hits, &misses})
    for (const auto& [id, u] : *set) {
      const octomap::OcTreeKey key = detail::brick_key(id >> 9, static_cast<unsigned>(id & 511));
      update(voxel(key), detail::voxel_index(key), u);
    }
}

void OccupancyMap::sync() const {
  if (!engine_->pending.load(std::memory_order_acquire)) return;
  std::lock_guard<std::mutex> lock(engine_->mutex);
  if (!engine_->pending.load()) return;
  engine_->bricks.write_into(*tree_);
  engine_->pending.store(false, std::memory_order_release);
}

void OccupancyMap::forget(const std::vector<Eigen::Vector3d>& points) {
  if (points.empty()) return;
  std::lock_guard<std::mutex> lock(engine_->mutex);
  detail::Engine& e = *engine_;
  const std::uint64_t version = ++e.version;
  for (const auto& p : points) {
    octomap::OcTreeKey key;
    if (!addressable(p) || !tree_->coordToKeyChecked(to_local(p, frame_), key)) continue;
    // Where the forgotten sensor's hits fell inside the voxel goes with its
    // evidence: kept, the sonar's heights would pull the sub-voxel surface of
    // the camera's later hits toward the sonar's smoothed one.
    heights_.erase(SurfaceHeights::voxel(key[0], key[1], key[2]));
    // In the brick grid, like an insertion, so that nothing is written into
    // the tree until the map is next read.
    detail::Brick& b = e.bricks.brick(*tree_, key);
    const unsigned v = detail::voxel_index(key);
    const std::uint64_t bit = std::uint64_t{1} << (v & 63);
    if (!(b.known[v >> 6] & bit) || b.value[v] == 0.0f) continue;
    b.value[v] = 0.0f;
    b.dirty[v >> 6] |= bit;
    b.version = version;
    e.changed_at[detail::brick_id(key)] = version;
    e.pending = true;
  }
}

std::uint64_t OccupancyMap::version() const { return engine_->version; }

Brick OccupancyMap::brick_at(const Eigen::Vector3d& world) const {
  octomap::OcTreeKey key;
  if (!addressable(world) || !tree_->coordToKeyChecked(to_local(world, frame_), key))
    throw Error("point lies outside the map's addressable cube");
  return brick(detail::brick_id(key));
}

Brick OccupancyMap::brick(std::uint64_t id) const {
  Brick b;
  b.id = id;
  const double res = resolution();
  const octomap::OcTreeKey k0 = detail::brick_key(id, 0);
  for (int i = 0; i < 3; ++i) {
    b.min[i] = frame_.origin[i] + (double(int(k0[i]) - 32768)) * res;
    b.max[i] = b.min[i] + 8.0 * res;
  }
  return b;
}

std::vector<Brick> OccupancyMap::changed_since(std::uint64_t version) const {
  std::vector<std::uint64_t> ids;
  {
    std::lock_guard<std::mutex> lock(engine_->mutex);
    for (const auto& [id, v] : engine_->changed_at)
      if (v > version) ids.push_back(id);
  }
  std::sort(ids.begin(), ids.end());
  std::vector<Brick> bricks;
  bricks.reserve(ids.size());
  for (std::uint64_t id : ids) bricks.push_back(brick(id));
  return bricks;
}

std::uint64_t detail::Engine::next_serial() {
  static std::atomic<std::uint64_t> next{1};
  return next.fetch_add(1, std::memory_order_relaxed);
}

std::optional<std::vector<Brick>> ChangeCursor::changes(const OccupancyMap& map) {
  const detail::Engine& e = *map.engine_;
  const std::uint64_t now = map.version();
  if (serial_ != e.serial || now < version_) {
    serial_ = e.serial;
    version_ = now;
    return std::nullopt;
  }
  std::vector<Brick> bricks;
  if (now != version_) bricks = map.changed_since(version_);
  version_ = now;
  return bricks;
}

std::optional<double> OccupancyMap::probability(const Eigen::Vector3d& world) const {
  if (!addressable(world)) return std::nullopt;
  sync();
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
  octomap::OcTreeKey key;
  if (!ray_origin_key(*tree_, frame_, addressable_half_extent(), origin, key) || !direction.allFinite() ||
      direction.norm() == 0.0)
    return std::nullopt;
  sync();
  octomap::point3d end;
  const Eigen::Vector3d d = direction.normalized();
  octomap::point3d dir(static_cast<float>(d.x()), static_cast<float>(d.y()), static_cast<float>(d.z()));
  if (!tree_->castRay(to_local(origin, frame_), dir, end, /*ignoreUnknownCells=*/true, max_range)) return std::nullopt;
  return to_world(end, frame_);
}

namespace {

// The engine's index for the map's current version, updated from the bricks
// that changed since the last one.
std::shared_ptr<const detail::RayIndex> current_index(detail::Engine& e, const octomap::OcTree& tree) {
  std::lock_guard<std::mutex> lock(e.mutex);
  if (e.index && e.index->version == e.version) return e.index;
  std::vector<std::uint64_t> changed;
  if (e.index)
    for (const auto& [id, v] : e.changed_at)
      if (v > e.index->version) changed.push_back(id);
  e.index = detail::build_ray_index(tree, e.version, e.index.get(), changed);
  return e.index;
}

octomap::point3d ray_direction(const Eigen::Vector3d& direction) {
  // As cast_ray hands it to OctoMap.
  const Eigen::Vector3d d = direction.normalized();
  return octomap::point3d(static_cast<float>(d.x()), static_cast<float>(d.y()), static_cast<float>(d.z()));
}

}  // namespace

std::optional<RayHit> OccupancyMap::first_occupied(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                                   double max_range) const {
  octomap::OcTreeKey key;
  if (!ray_origin_key(*tree_, frame_, addressable_half_extent(), origin, key) || !direction.allFinite() ||
      direction.norm() == 0.0)
    return std::nullopt;
  sync();
  const auto index = current_index(*engine_, *tree_);
  const float lo = detail::first_occupied_log_odds(*tree_, *index, to_local(origin, frame_), ray_direction(direction),
                                                   max_range, &key);
  if (std::isnan(lo)) return std::nullopt;
  return RayHit{to_world(tree_->keyToCoord(key), frame_), octomap::probability(lo)};
}

void OccupancyMap::first_occupied_probabilities(const Eigen::Vector3d& origin,
                                                const std::vector<Eigen::Vector3d>& directions, double max_range,
                                                std::vector<double>& probabilities) const {
  probabilities.assign(directions.size(), std::numeric_limits<double>::quiet_NaN());
  octomap::OcTreeKey key;
  if (!ray_origin_key(*tree_, frame_, addressable_half_extent(), origin, key)) return;
  sync();
  const auto index = current_index(*engine_, *tree_);
  const octomap::point3d o = to_local(origin, frame_);
  // The rays' spread, for the view's ceiling (only when all go down).
  double sx = 0.0, sy = 0.0;
  bool down = true;
  for (const auto& d : directions) {
    if (!(d.z() < 0.0)) {
      down = false;
      break;
    }
    sx = std::max(sx, std::abs(d.x() / d.z()));
    sy = std::max(sy, std::abs(d.y() / d.z()));
  }
  // Margin for the float directions OctoMap walks.
  const detail::ViewStart view = down ? detail::view_start(*tree_, *index, key, sx * (1 + 1e-6) + 1e-6, sy * (1 + 1e-6) + 1e-6)
                                      : detail::view_origin(*tree_, *index, key);
  // A map holds few distinct log-odds (clamped voxels, a few updates): each
  // one's probability is computed once.
  struct Memo {
    float log_odds = std::numeric_limits<float>::quiet_NaN();
    double probability = 0.0;
  };
  Memo memo[64];
  for (std::size_t i = 0; i < directions.size(); ++i) {
    const Eigen::Vector3d& d = directions[i];
    if (!d.allFinite() || d.squaredNorm() == 0.0) continue;
    const float lo = detail::first_occupied_log_odds(*tree_, *index, o, ray_direction(d), max_range, nullptr, &view);
    if (std::isnan(lo)) continue;
    std::uint32_t bits;
    std::memcpy(&bits, &lo, sizeof bits);
    Memo& m = memo[(bits ^ (bits >> 13) ^ (bits >> 23)) & 63];
    if (!(m.log_odds == lo)) m = Memo{lo, octomap::probability(lo)};
    probabilities[i] = m.probability;
  }
}

std::vector<Brick> OccupancyMap::occupied_bricks() const {
  sync();
  const auto index = current_index(*engine_, *tree_);
  std::vector<Brick> bricks;
  bricks.reserve(index->bricks.size());
  for (const auto& [id, b] : index->bricks) {
    bricks.push_back(brick(id));
    bricks.back().hash = b->hash;
    bricks.back().lowest_z = bricks.back().min.z() + b->bottom * resolution();
  }
  std::sort(bricks.begin(), bricks.end(), [](const Brick& a, const Brick& b) { return a.id < b.id; });
  return bricks;
}

TopSurface OccupancyMap::top_surface(const Eigen::Vector2d& min, const Eigen::Vector2d& max, std::size_t max_cells) const {
  if (!min.allFinite() || !max.allFinite() || (max.array() < min.array()).any())
    throw UsageError("column box must have finite corners with min <= max");
  const double res = resolution();
  const Eigen::Vector2d o = frame_.origin.head<2>();
  const double kx0 = std::floor((min.x() - o.x()) / res), kx1 = std::floor((max.x() - o.x()) / res);
  const double ky0 = std::floor((min.y() - o.y()) / res), ky1 = std::floor((max.y() - o.y()) / res);
  if (!((kx1 - kx0 + 1) * (ky1 - ky0 + 1) <= static_cast<double>(max_cells)))  // NaN: a box at 1e308 m
    throw Error("top surface of more columns than the limit");
  TopSurface top;
  top.resolution = res;
  top.nx = static_cast<std::size_t>(kx1 - kx0 + 1);
  top.ny = static_cast<std::size_t>(ky1 - ky0 + 1);
  top.x0 = o.x() + (kx0 + 0.5) * res;
  top.y0 = o.y() + (ky0 + 0.5) * res;
  top.probability.assign(top.nx * top.ny, std::numeric_limits<float>::quiet_NaN());
  top.z.assign(top.nx * top.ny, std::numeric_limits<float>::quiet_NaN());
  sync();
  const auto index = current_index(*engine_, *tree_);
  if (index->n[0] == 0) return top;
  // Keys of the box's first column (OctoMap keys are offset by 2^15).
  const long key_x0 = static_cast<long>(kx0) + 32768, key_y0 = static_cast<long>(ky0) + 32768;
  for (std::size_t j = 0; j < top.ny; ++j)
    for (std::size_t i = 0; i < top.nx; ++i) {
      const long kx = key_x0 + static_cast<long>(i), ky = key_y0 + static_cast<long>(j);
      if (kx < 0 || ky < 0 || kx > 65535 || ky > 65535) continue;
      const int bx = int(kx >> 3), by = int(ky >> 3);
      const int column_top = index->top_of_column(bx, by);
      if (column_top < 0) continue;
      const unsigned vxy = unsigned(kx & 7) | unsigned(ky & 7) << 3;
      for (int kz = column_top; kz >= index->lowest; --kz) {
        const detail::OccupiedBrick* b = index->brick_at(bx, by, kz >> 3);
        if (!b) {
          kz &= ~7;  // skip the rest of an empty brick
          continue;
        }
        const float lo = b->log_odds[vxy | unsigned(kz & 7) << 6];
        if (std::isnan(lo)) continue;
        top.probability[j * top.nx + i] = static_cast<float>(octomap::probability(lo));
        top.z[j * top.nx + i] = static_cast<float>(frame_.origin.z() + (double(kz - 32768) + 0.5) * res);
        break;
      }
    }
  return top;
}

void OccupancyMap::for_each_leaf(const std::function<void(const Leaf&)>& visit) const {
  sync();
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

std::size_t OccupancyMap::leaf_count() const {
  sync();
  return tree_->getNumLeafNodes();
}
bool OccupancyMap::empty() const {
  sync();
  return tree_->size() == 0;
}

void OccupancyMap::bounds(Eigen::Vector3d& min, Eigen::Vector3d& max) const {
  if (empty()) {
    min = max = frame_.origin;
    return;
  }
  sync();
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
  // Negated: a box at 1e308 m gives inf - inf = NaN cells, which no limit stops.
  if (!(nx * ny <= static_cast<double>(max_cells)))
    throw Error("column grid of " + std::to_string(static_cast<long long>(nx)) + " x " +
                std::to_string(static_cast<long long>(ny)) + " cells is larger than the limit");
  grid.nx = static_cast<std::size_t>(nx);
  grid.ny = static_cast<std::size_t>(ny);
  grid.x0 = o.x() + (kx0 + 0.5) * res;
  grid.y0 = o.y() + (ky0 + 0.5) * res;
  grid.cells.assign(grid.nx * grid.ny, ColumnSummary{});
  if (empty()) return grid;
  sync();

  Eigen::Vector3d bmin, bmax;
  bounds(bmin, bmax);
  // The box of the first and last column centres: the box's own corners may
  // fall on a voxel face, where float keys and the double lattice above can
  // disagree and lose the edge column.
  const double x_last = grid.x0 + static_cast<double>(grid.nx - 1) * res;
  const double y_last = grid.y0 + static_cast<double>(grid.ny - 1) * res;
  octomap::point3d lo = to_local(Eigen::Vector3d(grid.x0, grid.y0, bmin.z()), frame_);
  octomap::point3d hi = to_local(Eigen::Vector3d(x_last, y_last, bmax.z()), frame_);
  // The bounds of a leaf at the edge of the addressable cube lie on its face,
  // one key past the last; OctoMap's bbx iterator then never reaches its end
  // and reads freed stack (a crash), so keep the box on the outermost centres.
  const float edge = static_cast<float>((std::ldexp(1.0, kTreeDepth - 1) - 0.5) * res);
  for (unsigned i = 0; i < 3; ++i) {
    lo(i) = std::clamp(lo(i), -edge, edge);
    hi(i) = std::clamp(hi(i), -edge, edge);
  }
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
  if (!heights_.empty())
    for (std::size_t iy = 0; iy < grid.ny; ++iy)
      for (std::size_t ix = 0; ix < grid.nx; ++ix) {
        ColumnSummary& cell = grid.cells[iy * grid.nx + ix];
        if (std::isnan(cell.top_occupied_z)) continue;
        const double kz = std::round((cell.top_occupied_z - frame_.origin.z()) / res - 0.5);
        const auto key = [](double k) { return static_cast<std::uint16_t>(static_cast<long long>(k) + 32768); };
        // The hits of the top voxel and of its neighbours above and below.
        // Depth noise spreads a surface that lies near a voxel face over the
        // voxels on both sides, and the top voxel alone keeps one tail of
        // that spread: a bias of up to the noise's deviation, which changes
        // sign where the surface crosses a face (the rings again).
        double sum = 0.0;
        std::uint64_t n = 0;
        for (int dz = -1; dz <= 1; ++dz) {
          if (kz + dz < -32768.0 || kz + dz > 32767.0) continue;  // past the addressable cube's top or bottom face
          double offsets = 0.0;
          const std::uint32_t k = heights_.hits(
              SurfaceHeights::voxel(key(kx0 + double(ix)), key(ky0 + double(iy)), key(kz + dz)), offsets);
          n += k;
          sum += offsets + dz * res * k;
        }
        if (n > 0)
          cell.top_hit_z = frame_.origin.z() + (kz + 0.5) * res + std::clamp(sum / double(n), -1.5 * res, 1.5 * res);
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
