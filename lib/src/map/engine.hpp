#pragma once
// The engine behind OccupancyMap (private to lib/map).
//
// A brick is 8^3 voxels (brick_id); both parts of the engine work by bricks.
//
// Insertion (brick_grid.cpp): scans update a hashed grid of bricks, fed by
// OctoMap's own ray keys (computeRayKeys) with OctoMap's own arithmetic (float
// log-odds, clamping after each update, each voxel at most once a scan, hits
// winning), and the bricks are written once into the OcTree when the map is
// next read.
// The OcTree stays the exchange format and the reference: its leaves are the
// same as stock insertPointCloud's (tests/unit/map/conformance_test.cpp).
//
// Ray casting (ray_index.cpp): the occupied voxels of each brick, indexed densely over
// the bounding box of the occupied bricks, plus the top occupied voxel of
// each brick column. Built once per map version (incrementally from the
// bricks that changed), shared read-only between threads.

#include <octomap/OcTree.h>

#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <vector>

namespace auvsurvey::map::detail {

// A brick is the 8^3 voxels whose keys agree but for the low three bits.
inline std::uint64_t brick_id(const octomap::OcTreeKey& k) {
  return std::uint64_t(k[0] >> 3) | std::uint64_t(k[1] >> 3) << 16 | std::uint64_t(k[2] >> 3) << 32;
}
inline unsigned voxel_index(const octomap::OcTreeKey& k) { return (k[0] & 7u) | (k[1] & 7u) << 3 | (k[2] & 7u) << 6; }
inline octomap::OcTreeKey brick_key(std::uint64_t id, unsigned voxel) {
  return octomap::OcTreeKey(static_cast<octomap::key_type>(((id & 0xffff) << 3) | (voxel & 7u)),
                            static_cast<octomap::key_type>((((id >> 16) & 0xffff) << 3) | ((voxel >> 3) & 7u)),
                            static_cast<octomap::key_type>((((id >> 32) & 0xffff) << 3) | ((voxel >> 6) & 7u)));
}

constexpr unsigned kBrickDepth = 13;  // of 16: a node at depth 13 covers one brick

template <typename Visit>
void visit_subtree(const octomap::OcTree& tree, const octomap::OcTreeNode* node, unsigned size, unsigned ox,
                   unsigned oy, unsigned oz, const Visit& visit) {
  if (!tree.nodeHasChildren(node)) {
    const float v = node->getLogOdds();
    for (unsigned z = oz; z < oz + size; ++z)
      for (unsigned y = oy; y < oy + size; ++y)
        for (unsigned x = ox; x < ox + size; ++x) visit(x | y << 3 | z << 6, v);
    return;
  }
  const unsigned half = size / 2;
  for (unsigned c = 0; c < 8; ++c)
    if (tree.nodeChildExists(node, c))
      visit_subtree(tree, tree.getNodeChild(node, c), half, ox + (c & 1 ? half : 0), oy + (c & 2 ? half : 0),
                    oz + (c & 4 ? half : 0), visit);
}

// Visits the voxels of brick `id` that the tree knows: visit(voxel_index, log_odds).
template <typename Visit>
void for_each_known_voxel(const octomap::OcTree& tree, std::uint64_t id, const Visit& visit) {
  const octomap::OcTreeNode* node = tree.getRoot();
  if (!node) return;
  const octomap::OcTreeKey base = brick_key(id, 0);
  for (unsigned d = 0; d < kBrickDepth; ++d) {
    if (!tree.nodeHasChildren(node)) break;  // a pruned leaf covering the whole brick
    const unsigned child = octomap::computeChildIdx(base, static_cast<int>(tree.getTreeDepth() - 1 - d));
    if (!tree.nodeChildExists(node, child)) return;
    node = tree.getNodeChild(node, child);
  }
  visit_subtree(tree, node, 8, 0, 0, 0, visit);
}

// --- insertion ---------------------------------------------------------------

struct Brick {
  float value[512];
  std::uint64_t known[8];     // bit set: the voxel exists (in the tree or updated)
  std::uint64_t dirty[8];     // bit set: updated since the last write into the tree
  std::uint64_t version = 0;  // map version of the last update
};

class BrickGrid {
 public:
  // The brick holding `key`, read from the tree when first met.
  Brick& brick(const octomap::OcTree& tree, const octomap::OcTreeKey& key);
  bool empty() const { return bricks_.empty(); }
  std::size_t bytes() const { return bricks_.size() * sizeof(Brick); }
  // Writes every updated voxel into the tree, prunes it, and empties the grid.
  void write_into(octomap::OcTree& tree);

 private:
  std::unordered_map<std::uint64_t, std::unique_ptr<Brick>> bricks_;
  std::uint64_t last_id_ = ~std::uint64_t{0};
  Brick* last_ = nullptr;
};

// One scan's rays, marked in a dense byte grid over the key box of its sensor
// origin and ray ends, so that each voxel a ray passes costs a byte store
// rather than a hash lookup. The keys are computeRayKeys' own: mark_ray
// repeats its arithmetic step for step (tests/unit/map/conformance_test.cpp).
struct ScanMarks {
  static constexpr std::uint8_t kFree = 1, kHit = 2;  // a hit overwrites a free mark
  int lo[3] = {0, 0, 0}, n[3] = {0, 0, 0};
  std::vector<std::uint8_t> mark;  // all zero between scans
  // Keys a ray reached outside the box (rounding where a ray ends on a face).
  std::vector<octomap::OcTreeKey> outside;

  // Sizes the box to [lo, hi] (inclusive keys) grown by one voxel; false when
  // it would hold more than `max_voxels`.
  bool reset(const int lo_key[3], const int hi_key[3], std::size_t max_voxels);
  std::size_t index(const octomap::OcTreeKey& k) const {
    return (static_cast<std::size_t>(k[2] - lo[2]) * n[1] + (k[1] - lo[1])) * n[0] + (k[0] - lo[0]);
  }
  std::size_t volume() const { return static_cast<std::size_t>(n[0]) * n[1] * n[2]; }
};

// A ray's end and its key (in the box); hit: a return ends there.
struct RayEnd {
  octomap::point3d end;
  octomap::OcTreeKey key;
  bool hit;
};
// Sets kFree on every key of tree.computeRayKeys(origin, ray.end) for each
// of the rays (origin_key is the key of origin; it lies in the box).
void mark_rays(const octomap::OcTree& tree, const octomap::point3d& origin, const octomap::OcTreeKey& origin_key,
               const RayEnd* rays, std::size_t count, ScanMarks& marks);

// --- ray casting -----------------------------------------------------------------

struct OccupiedBrick {
  float log_odds[512];  // NaN where the voxel is not occupied
  int top = -1;         // highest occupied voxel's z within the brick (0..7)
  int bottom = 8;       // lowest occupied voxel's z within the brick (0..7)
  std::uint64_t hash = 0;  // of the occupied voxels and their log-odds
};

struct RayIndex {
  std::uint64_t version = 0;
  float occupied_log_odds = 0.0f;  // the tree's occupancy threshold
  std::unordered_map<std::uint64_t, std::shared_ptr<const OccupiedBrick>> bricks;
  // The bricks' bounding box [b0, b0 + n); n[0] == 0: no occupied voxel.
  int b0[3] = {0, 0, 0}, n[3] = {0, 0, 0};
  // Dense over the box while it is small beside the bricks it holds (see
  // finish_index); otherwise empty, and the lookups go to `bricks` and
  // `sparse_tops`: data far apart (a stray sounding a kilometre off, voxels
  // at opposite corners of the cube) would need a grid of terabytes.
  bool dense = true;
  std::vector<const OccupiedBrick*> grid;
  std::vector<int> column_top;  // per brick column: highest occupied voxel key z, or -1
  std::unordered_map<std::uint32_t, int> sparse_tops;  // brick column bx | by << 16 -> its top
  int lowest = 0;               // lowest occupied voxel key z
  // A walk has passed every occupied voxel for good once its key, along an
  // axis, reaches key_hi going up or falls below key_lo going down.
  int key_lo[3] = {0, 0, 0}, key_hi[3] = {0, 0, 0};

  const OccupiedBrick* brick_at(int bx, int by, int bz) const {
    bx -= b0[0], by -= b0[1], bz -= b0[2];
    if (bx < 0 || by < 0 || bz < 0 || bx >= n[0] || by >= n[1] || bz >= n[2]) return nullptr;
    if (dense) return grid[(static_cast<std::size_t>(bz) * n[1] + by) * n[0] + bx];
    const auto it = bricks.find(std::uint64_t(bx + b0[0]) | std::uint64_t(by + b0[1]) << 16 |
                                std::uint64_t(bz + b0[2]) << 32);
    return it == bricks.end() ? nullptr : it->second.get();
  }
  // The log-odds of the voxel at `k` when it is occupied, else NaN.
  float log_odds_at(const octomap::OcTreeKey& k) const {
    const OccupiedBrick* b = brick_at(k[0] >> 3, k[1] >> 3, k[2] >> 3);
    return b ? b->log_odds[voxel_index(k)] : std::numeric_limits<float>::quiet_NaN();
  }
  int top_of_column(int bx, int by) const {
    bx -= b0[0], by -= b0[1];
    if (bx < 0 || by < 0 || bx >= n[0] || by >= n[1]) return -1;
    if (dense) return column_top[static_cast<std::size_t>(by) * n[0] + bx];
    const auto it = sparse_tops.find(std::uint32_t(bx + b0[0]) | std::uint32_t(by + b0[1]) << 16);
    return it == sparse_tops.end() ? -1 : it->second;
  }
};

// A fresh index of the whole tree, or one updated from `previous` where the
// bricks in `changed` differ.
std::shared_ptr<const RayIndex> build_ray_index(const octomap::OcTree& tree, std::uint64_t version,
                                                const RayIndex* previous, const std::vector<std::uint64_t>& changed);

// The log-odds of the first occupied voxel along the ray, exactly as stock
// OcTree::castRay(origin, direction, end, ignoreUnknown = true, max_range)
// finds it; NaN when it finds none. `view`, when given, holds what many
// rays from one origin share.
struct ViewStart {
  octomap::OcTreeKey origin_key;  // checked by the caller
  double centre[3] = {0.0, 0.0, 0.0};  // of the origin's voxel, as keyToCoord gives it
  float origin_log_odds = std::numeric_limits<float>::quiet_NaN();  // NaN: not occupied
  // No occupied voxel at or above key z `ceiling` + 1 lies where any of the
  // view's rays can pass before they reach that height; -1: none known.
  int ceiling = -1;
};
// The ViewStart of any rays from the voxel at `origin_key`, with no ceiling.
ViewStart view_origin(const octomap::OcTree& tree, const RayIndex& index, const octomap::OcTreeKey& origin_key);
// The ViewStart of rays from `origin_key` whose horizontal travel per metre
// of descent is at most slope_x, slope_y (all going down).
ViewStart view_start(const octomap::OcTree& tree, const RayIndex& index, const octomap::OcTreeKey& origin_key,
                     double slope_x, double slope_y);
float first_occupied_log_odds(const octomap::OcTree& tree, const RayIndex& index, const octomap::point3d& origin,
                              const octomap::point3d& direction, double max_range, octomap::OcTreeKey* hit = nullptr,
                              const ViewStart* view = nullptr);

// Everything OccupancyMap keeps beside its tree.
struct Engine {
  std::mutex mutex;
  // One a map, from 1 up across the process: a moved map keeps its engine
  // and so its serial (ChangeCursor follows it).
  const std::uint64_t serial = next_serial();
  static std::uint64_t next_serial();
  std::atomic<bool> pending{false};  // the brick grid holds updates the tree lacks
  BrickGrid bricks;
  std::uint64_t version = 0;
  std::unordered_map<std::uint64_t, std::uint64_t> changed_at;  // brick -> version of its last update
  std::shared_ptr<const RayIndex> index;
  octomap::KeyRay ray;
  ScanMarks marks;
};

}  // namespace auvsurvey::map::detail
