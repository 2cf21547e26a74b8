// Insertion: the brick grid that takes a scan's updates and writes them into
// the tree, and each scan's ray marks (engine.hpp).

#include <algorithm>
#include <cmath>
#include <cstring>

#include "engine.hpp"

namespace auvsurvey::map::detail {

Brick& BrickGrid::brick(const octomap::OcTree& tree, const octomap::OcTreeKey& key) {
  const std::uint64_t id = brick_id(key);
  if (id == last_id_) return *last_;
  auto& slot = bricks_[id];
  if (!slot) {
    slot = std::make_unique<Brick>();
    Brick& b = *slot;
    std::fill(std::begin(b.value), std::end(b.value), 0.0f);  // OctoMap's new nodes start at log-odds 0
    std::fill(std::begin(b.known), std::end(b.known), std::uint64_t{0});
    std::fill(std::begin(b.dirty), std::end(b.dirty), std::uint64_t{0});
    for_each_known_voxel(tree, id, [&](unsigned v, float lo) {
      b.value[v] = lo;
      b.known[v >> 6] |= std::uint64_t{1} << (v & 63);
    });
  }
  last_id_ = id;
  last_ = slot.get();
  return *last_;
}

namespace {

// OccupancyOcTreeBase::updateNodeRecurs' way down: the child at `idx`,
// expanding a pruned leaf or creating the child as it does.
octomap::OcTreeNode* child_for_update(octomap::OcTree& tree, octomap::OcTreeNode* node, unsigned idx,
                                      bool& just_created) {
  if (tree.nodeChildExists(node, idx)) {
    just_created = false;
  } else if (!tree.nodeHasChildren(node) && !just_created) {
    tree.expandNode(node);
    just_created = false;
  } else {
    tree.createNodeChild(node, idx);
    just_created = true;
  }
  return tree.getNodeChild(node, idx);
}

// updateNodeRecurs' way up, for a node some update passed through.
void settle(octomap::OcTree& tree, octomap::OcTreeNode* node) {
  if (!tree.pruneNode(node)) node->updateOccupancyChildren();
}

}  // namespace

void BrickGrid::write_into(octomap::OcTree& tree) {
  // Stock updateNode, done once a voxel: down each path creating or
  // expanding nodes, the leaf set to the brick's (already clamped) value,
  // then every node passed through pruned or given its children's maximum,
  // deepest first. A brick's own subtree is settled as soon as it is
  // written, so the tree never holds a brick's unpruned voxels for long.
  std::vector<std::uint64_t> ids;
  ids.reserve(bricks_.size());
  for (const auto& [id, b] : bricks_) ids.push_back(id);
  std::sort(ids.begin(), ids.end());
  if (!tree.getRoot()) {
    // Only setNodeValue makes a root: it makes the path to one updated voxel
    // (whose value is written again below).
    for (std::uint64_t id : ids) {
      const Brick& b = *bricks_[id];
      unsigned w = 0;
      while (w < 8 && !b.dirty[w]) ++w;
      if (w == 8) continue;
      const unsigned v = w * 64 + static_cast<unsigned>(__builtin_ctzll(b.dirty[w]));
      const double lo = tree.getClampingThresMin(), hi = tree.getClampingThresMax();
      tree.setClampingThresMin(1e-6);
      tree.setClampingThresMax(1.0 - 1e-6);
      tree.setNodeValue(brick_key(id, v), b.value[v], /*lazy_eval=*/true);
      tree.setClampingThresMin(lo);
      tree.setClampingThresMax(hi);
      break;
    }
  }
  const unsigned depth = tree.getTreeDepth();  // 16
  std::vector<std::vector<octomap::OcTreeNode*>> passed(kBrickDepth);  // nodes above the bricks, by depth
  for (std::uint64_t id : ids) {
    std::unique_ptr<Brick>& b = bricks_[id];
    bool any = false;
    for (unsigned w = 0; w < 8; ++w) any |= b->dirty[w] != 0;
    if (!any) {
      b.reset();
      continue;
    }
    const octomap::OcTreeKey base = brick_key(id, 0);
    octomap::OcTreeNode* node = tree.getRoot();
    bool just_created = false;
    for (unsigned d = 0; d < kBrickDepth; ++d) {
      passed[d].push_back(node);
      node = child_for_update(tree, node, octomap::computeChildIdx(base, static_cast<int>(depth - 1 - d)),
                              just_created);
    }
    octomap::OcTreeNode* const brick = node;
    const bool brick_created = just_created;
    std::uint8_t touched14 = 0;  // children of the brick node passed through
    std::uint64_t touched15 = 0;  // their children (8 x 8)
    for (unsigned w = 0; w < 8; ++w)
      for (std::uint64_t bits = b->dirty[w]; bits; bits &= bits - 1) {
        const unsigned v = w * 64 + static_cast<unsigned>(__builtin_ctzll(bits));
        const octomap::OcTreeKey key = brick_key(id, v);
        const unsigned c14 = octomap::computeChildIdx(key, 2), c15 = octomap::computeChildIdx(key, 1),
                       c16 = octomap::computeChildIdx(key, 0);
        bool created = brick_created;
        octomap::OcTreeNode* n14 = child_for_update(tree, brick, c14, created);
        octomap::OcTreeNode* n15 = child_for_update(tree, n14, c15, created);
        octomap::OcTreeNode* leaf = child_for_update(tree, n15, c16, created);
        leaf->setLogOdds(b->value[v]);
        touched14 |= std::uint8_t(1u << c14);
        touched15 |= std::uint64_t{1} << (c14 * 8 + c15);
      }
    for (unsigned c14 = 0; c14 < 8; ++c14) {
      if (!(touched14 >> c14 & 1u)) continue;
      octomap::OcTreeNode* n14 = tree.getNodeChild(brick, c14);
      for (unsigned c15 = 0; c15 < 8; ++c15)
        if (touched15 >> (c14 * 8 + c15) & 1u) settle(tree, tree.getNodeChild(n14, c15));
      settle(tree, n14);
    }
    settle(tree, brick);
    b.reset();  // give the memory back as the tree grows
  }
  for (unsigned d = kBrickDepth; d-- > 0;) {
    auto& nodes = passed[d];
    std::sort(nodes.begin(), nodes.end());
    nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
    for (octomap::OcTreeNode* n : nodes) settle(tree, n);
  }
  bricks_.clear();
  last_id_ = ~std::uint64_t{0};
  last_ = nullptr;
}

// --- per-scan ray marks --------------------------------------------------------

bool ScanMarks::reset(const int lo_key[3], const int hi_key[3], std::size_t max_voxels) {
  std::size_t volume = 1;
  for (int i = 0; i < 3; ++i) {
    lo[i] = std::max(0, lo_key[i] - 1);
    n[i] = std::min(65535, hi_key[i] + 1) - lo[i] + 1;
    volume *= static_cast<std::size_t>(n[i]);
  }
  if (volume > max_voxels) return false;
  if (mark.size() < volume) mark.resize(volume, 0);
  outside.clear();
  return true;
}

namespace {

// One ray in flight: OcTreeBaseImpl::computeRayKeys' state (OctoMap 1.9),
// with the key kept as an offset into the box.
struct KeyWalk {
  double t_max[3], t_delta[3];
  std::ptrdiff_t stride[3];
  int k[3], step[3];
  std::size_t idx, end_idx;
  float length;
};

// computeRayKeys' initialisation, expression for expression, so that every
// double rounds the same way. False when the ray has no key at all.
bool start_walk(const octomap::OcTree& tree, const octomap::point3d& origin, const octomap::OcTreeKey& origin_key,
                const RayEnd& ray, const ScanMarks& m, KeyWalk& w) {
  if (origin_key == ray.key) return false;
  octomap::point3d direction = (ray.end - origin);
  w.length = static_cast<float>(direction.norm());
  direction /= w.length;
  const double resolution = tree.getResolution();
  for (unsigned i = 0; i < 3; ++i) {
    if (direction(i) > 0.0) w.step[i] = 1;
    else if (direction(i) < 0.0) w.step[i] = -1;
    else w.step[i] = 0;
    if (w.step[i] != 0) {
      double voxel_border = tree.keyToCoord(origin_key[i]);
      voxel_border += static_cast<float>(w.step[i] * resolution * 0.5);
      w.t_max[i] = (voxel_border - origin(i)) / direction(i);
      w.t_delta[i] = resolution / std::fabs(direction(i));
    } else {
      w.t_max[i] = std::numeric_limits<double>::max();
      w.t_delta[i] = std::numeric_limits<double>::max();
    }
    w.k[i] = origin_key[i] - m.lo[i];
  }
  w.stride[0] = w.step[0];
  w.stride[1] = std::ptrdiff_t{w.step[1]} * m.n[0];
  w.stride[2] = std::ptrdiff_t{w.step[2]} * m.n[0] * m.n[1];
  w.idx = m.index(origin_key);
  w.end_idx = m.index(ray.key);
  return true;
}

// computeRayKeys' loop, marking each key on the ray. The state lives in
// locals rather than arrays indexed by the axis, so that it stays in
// registers: a step is then a few compares and one add. Returns false when
// the ray left the box, with `w` at the key that lies outside it.
inline bool walk_in_box(KeyWalk& w, const int n[3], std::uint8_t* mark) {
  double t0 = w.t_max[0], t1 = w.t_max[1], t2 = w.t_max[2];
  const double d0 = w.t_delta[0], d1 = w.t_delta[1], d2 = w.t_delta[2];
  int k0 = w.k[0], k1 = w.k[1], k2 = w.k[2];
  std::size_t idx = w.idx;
  const std::size_t end_idx = w.end_idx;
  const double length = w.length;
  bool inside = true;
  for (;;) {
    if (t0 < t1 ? t0 < t2 : false) {
      k0 += w.step[0];
      t0 += d0;
      if (static_cast<unsigned>(k0) >= static_cast<unsigned>(n[0])) { inside = false; break; }
      idx += w.stride[0];
    } else if (!(t0 < t1) && t1 < t2) {
      k1 += w.step[1];
      t1 += d1;
      if (static_cast<unsigned>(k1) >= static_cast<unsigned>(n[1])) { inside = false; break; }
      idx += w.stride[1];
    } else {
      // A run of z steps, the most a steep ray takes: with t0 and t1 fixed,
      // stock picks z again exactly while t2 <= min(t0, t1), so the run's
      // loop tests that alone, besides the three ways a walk ends.
      const double m = std::min(t0, t1);
      const bool past_length = m > length;
      do {
        k2 += w.step[2];
        t2 += d2;
        if (static_cast<unsigned>(k2) >= static_cast<unsigned>(n[2])) {
          inside = false;
          goto done;
        }
        idx += w.stride[2];
        if (idx == end_idx || (past_length && t2 > length)) goto done;
        mark[idx] = ScanMarks::kFree;
      } while (t2 <= m);
      continue;
    }
    if (idx == end_idx) break;
    if (std::min(std::min(t0, t1), t2) > length) break;
    mark[idx] = ScanMarks::kFree;
  }
done:
  w.t_max[0] = t0, w.t_max[1] = t1, w.t_max[2] = t2;
  w.k[0] = k0, w.k[1] = k1, w.k[2] = k2;
  return inside;
}

// The rest of a ray that left the box (it never comes back: each key moves
// one way), walked as stock walks it, keys and all.
void finish_outside(KeyWalk& w, const octomap::OcTreeKey& end_key, ScanMarks& m) {
  octomap::OcTreeKey key(static_cast<octomap::key_type>(w.k[0] + m.lo[0]),
                         static_cast<octomap::key_type>(w.k[1] + m.lo[1]),
                         static_cast<octomap::key_type>(w.k[2] + m.lo[2]));
  for (;;) {
    if (key == end_key) return;
    const double dist_from_origin = std::min(std::min(w.t_max[0], w.t_max[1]), w.t_max[2]);
    if (dist_from_origin > w.length) return;
    m.outside.push_back(key);
    const unsigned dim = w.t_max[0] < w.t_max[1] ? (w.t_max[0] < w.t_max[2] ? 0 : 2) : (w.t_max[1] < w.t_max[2] ? 1 : 2);
    key[dim] = static_cast<octomap::key_type>(key[dim] + w.step[dim]);
    w.t_max[dim] += w.t_delta[dim];
  }
}

}  // namespace

void mark_rays(const octomap::OcTree& tree, const octomap::point3d& origin, const octomap::OcTreeKey& origin_key,
               const RayEnd* rays, std::size_t count, ScanMarks& m) {
  std::uint8_t* mark = m.mark.data();
  KeyWalk w;
  for (std::size_t i = 0; i < count; ++i) {
    if (!start_walk(tree, origin, origin_key, rays[i], m, w)) continue;
    mark[w.idx] = ScanMarks::kFree;
    if (!walk_in_box(w, m.n, mark)) finish_outside(w, rays[i].key, m);
  }
}

}  // namespace auvsurvey::map::detail
