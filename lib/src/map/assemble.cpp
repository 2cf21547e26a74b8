// OccupancyMap::assemble: maps cut to a box of columns and put together, for
// map sets (map/map_set.hpp).
//
// The result is built as the bytes of an .ot tree (per node in pre-order: its
// float log-odds, then a byte whose bits say which children follow) and read
// with OctoMap's own readData, so that its node count and structure are
// exactly what OctoMap makes of such a file. Nodes inside the box are copied
// as they are; a node that crosses the box's edge is walked down, a pruned
// leaf there split into children of its value (what expandNode does); an
// inner node takes the largest log-odds of its children, as
// updateInnerOccupancy gives it.

#include <algorithm>
#include <cstring>
#include <limits>
#include <sstream>
#include <vector>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/map/occupancy_map.hpp"

namespace auvsurvey::map {
namespace {

constexpr unsigned kDepth = 16;

enum class Overlap { outside, inside, partial };

Overlap overlap(const ColumnBox& box, std::uint32_t kx0, std::uint32_t ky0, std::uint32_t size) {
  const std::uint32_t kx1 = kx0 + size, ky1 = ky0 + size;
  if (kx1 <= box.x0 || kx0 >= box.x1 || ky1 <= box.y0 || ky0 >= box.y1) return Overlap::outside;
  if (kx0 >= box.x0 && kx1 <= box.x1 && ky0 >= box.y0 && ky1 <= box.y1) return Overlap::inside;
  return Overlap::partial;
}

class Emitter {
 public:
  Emitter(const ColumnBox& box, std::string& out) : box_(box), out_(out) {}

  // Emits the node at `depth` whose XY keys start at (kx0, ky0), made of the
  // parts' nodes there (each an inner node, or a leaf at or above this
  // depth). False, having written nothing, when it holds no voxel of the box.
  bool emit(const std::vector<std::pair<const octomap::OcTree*, const octomap::OcTreeNode*>>& here, unsigned depth,
            std::uint32_t kx0, std::uint32_t ky0, float& value, bool& leaf) {
    if (here.empty()) return false;
    const std::uint32_t size = std::uint32_t{1} << (kDepth - depth);
    const Overlap o = overlap(box_, kx0, ky0, size);
    if (o == Overlap::outside) return false;
    std::size_t leaves = 0;
    for (const auto& [tree, node] : here) leaves += !tree->nodeHasChildren(node);
    if (here.size() > 1 && (depth == kDepth || (leaves >= 2 && o == Overlap::inside)))
      throw Error("map parts overlap: two of them know the voxels of key column " + std::to_string(kx0) + ", " +
                  std::to_string(ky0));
    if (here.size() == 1 && o == Overlap::inside) {
      value = here.front().second->getLogOdds();
      leaf = !here.front().first->nodeHasChildren(here.front().second);
      copy(*here.front().first, here.front().second);
      return true;
    }
    const std::size_t at = out_.size();
    out_.append(5, '\0');
    unsigned char bits = 0;
    float largest = -std::numeric_limits<float>::infinity();
    bool uniform = true;  // eight leaves of one value so far
    float first_value = 0.0f;
    std::vector<std::pair<const octomap::OcTree*, const octomap::OcTreeNode*>> below;
    const std::uint32_t half = size / 2;
    for (unsigned i = 0; i < 8; ++i) {
      below.clear();
      for (const auto& [tree, node] : here) {
        if (!tree->nodeHasChildren(node))
          below.emplace_back(tree, node);  // a pruned leaf: its children all have its value
        else if (tree->nodeChildExists(node, i))
          below.emplace_back(tree, tree->getNodeChild(node, i));
      }
      float v = 0.0f;
      bool child_leaf = false;
      if (emit(below, depth + 1, kx0 + ((i & 1u) ? half : 0), ky0 + ((i & 2u) ? half : 0), v, child_leaf)) {
        bits |= static_cast<unsigned char>(1u << i);
        largest = std::max(largest, v);
        if (i == 0) first_value = v;
        uniform = uniform && child_leaf && v == first_value;
      } else {
        uniform = false;
      }
    }
    if (!bits) {
      out_.resize(at);
      return false;
    }
    value = largest;
    leaf = false;
    if (uniform) {
      // Pieces put together (tiles into one map) prune as OctoMap's update
      // would have pruned the one map: eight equal leaves are one.
      out_.resize(at + 5);
      leaf = true;
      bits = 0;
    }
    std::memcpy(&out_[at], &value, 4);
    out_[at + 4] = static_cast<char>(bits);
    return true;
  }

 private:
  void copy(const octomap::OcTree& tree, const octomap::OcTreeNode* node) {
    const float v = node->getLogOdds();
    char bytes[5];
    std::memcpy(bytes, &v, 4);
    unsigned char bits = 0;
    if (tree.nodeHasChildren(node))
      for (unsigned i = 0; i < 8; ++i)
        if (tree.nodeChildExists(node, i)) bits |= static_cast<unsigned char>(1u << i);
    bytes[4] = static_cast<char>(bits);
    out_.append(bytes, 5);
    for (unsigned i = 0; i < 8; ++i)
      if ((bits >> i) & 1u) copy(tree, tree.getNodeChild(node, i));
  }

  const ColumnBox& box_;
  std::string& out_;
};

}  // namespace

OccupancyMap OccupancyMap::assemble(const std::vector<const OccupancyMap*>& parts, const ColumnBox& box) {
  if (parts.empty()) throw UsageError("assemble needs at least one map");
  const OccupancyMap& first = *parts.front();
  for (const OccupancyMap* p : parts)
    if (p->resolution() != first.resolution() || p->frame().origin != first.frame().origin ||
        p->frame().crs != first.frame().crs)
      throw Error("map parts differ in resolution or frame (" + human_number(p->resolution()) + " m against " +
                  human_number(first.resolution()) + " m)");
  OccupancyMap out(first.resolution(), first.frame());
  std::vector<std::pair<const octomap::OcTree*, const octomap::OcTreeNode*>> roots;
  for (const OccupancyMap* p : parts) {
    p->sync();
    if (p->tree_->getRoot()) roots.emplace_back(p->tree_.get(), p->tree_->getRoot());
  }
  std::string bytes;
  float unused = 0.0f;
  bool root_leaf = false;
  if (!box.empty() && Emitter(box, bytes).emit(roots, 0, 0, 0, unused, root_leaf)) {
    std::istringstream in(bytes);
    out.tree_->readData(in);
    if (!in) throw Error("could not assemble the map parts");
  }
  auto column_inside = [&](std::uint32_t column) { return box.contains(column >> 16, column & 0xFFFFu); };
  auto voxel_inside = [&](std::uint64_t voxel) {
    return box.contains(static_cast<std::uint32_t>((voxel >> 32) & 0xFFFFu), static_cast<std::uint32_t>((voxel >> 16) & 0xFFFFu));
  };
  bool records = true;
  for (const OccupancyMap* p : parts) {
    out.coverage_.absorb(p->coverage_, column_inside);
    out.heights_.absorb(p->heights_, voxel_inside);
    records = records && p->coverage_.has_record();
  }
  // A part whose record a stock tool dropped makes the whole unknown, as it would be for the one map.
  out.coverage_.set_has_record(records);
  return out;
}

}  // namespace auvsurvey::map
