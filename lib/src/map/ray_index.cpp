// The ray index: the occupied bricks of a map, and rays cast through them as
// stock castRay casts them (engine.hpp).

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "engine.hpp"

namespace auvsurvey::map::detail {
namespace {

constexpr float kNotOccupied = std::numeric_limits<float>::quiet_NaN();

}  // namespace

namespace {

std::uint64_t hash_brick(const OccupiedBrick& b) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned v = 0; v < 512; ++v) {
    if (std::isnan(b.log_odds[v])) continue;
    std::uint32_t bits;
    std::memcpy(&bits, &b.log_odds[v], sizeof bits);
    h = (h ^ v) * 1099511628211ull;
    h = (h ^ bits) * 1099511628211ull;
  }
  return h;
}

void finish_index(RayIndex& index) {
  index.grid.clear();
  index.column_top.clear();
  index.sparse_tops.clear();
  index.dense = true;
  if (index.bricks.empty()) {
    index.n[0] = index.n[1] = index.n[2] = 0;
    return;
  }
  int lo[3] = {1 << 30, 1 << 30, 1 << 30}, hi[3] = {-1, -1, -1};
  for (const auto& [id, b] : index.bricks) {
    const int c[3] = {int(id & 0xffff), int((id >> 16) & 0xffff), int((id >> 32) & 0xffff)};
    for (int i = 0; i < 3; ++i) lo[i] = std::min(lo[i], c[i]), hi[i] = std::max(hi[i], c[i]);
  }
  for (int i = 0; i < 3; ++i) index.b0[i] = lo[i], index.n[i] = hi[i] - lo[i] + 1;
  // Dense while the grid costs at most 32 MB, or at most 64 cells (512
  // bytes) an occupied brick, a quarter of what the bricks themselves hold.
  const std::size_t cells = static_cast<std::size_t>(index.n[0]) * index.n[1] * index.n[2];
  index.dense = cells <= std::max<std::size_t>(std::size_t{1} << 22, 64 * index.bricks.size());
  index.sparse_tops.clear();
  if (index.dense) {
    index.grid.assign(cells, nullptr);
    index.column_top.assign(static_cast<std::size_t>(index.n[0]) * index.n[1], -1);
  }
  index.lowest = 1 << 30;
  for (const auto& [id, b] : index.bricks) {
    const int bx = int(id & 0xffff) - lo[0], by = int((id >> 16) & 0xffff) - lo[1], bz = int((id >> 32) & 0xffff);
    int* top_of = nullptr;
    if (index.dense) {
      index.grid[(static_cast<std::size_t>(bz - lo[2]) * index.n[1] + by) * index.n[0] + bx] = b.get();
      top_of = &index.column_top[static_cast<std::size_t>(by) * index.n[0] + bx];
    } else {
      top_of = &index.sparse_tops.try_emplace(std::uint32_t(id & 0xffff) | std::uint32_t((id >> 16) & 0xffff) << 16, -1)
                    .first->second;
    }
    int& top = *top_of;
    top = std::max(top, bz * 8 + b->top);
    for (unsigned v = 0; v < 512; ++v)
      if (!std::isnan(b->log_odds[v])) {
        index.lowest = std::min(index.lowest, bz * 8 + int(v >> 6));
        break;  // voxels run z-major: the first is the lowest
      }
  }
  for (int i = 0; i < 3; ++i) {
    index.key_lo[i] = index.b0[i] * 8;
    index.key_hi[i] = (index.b0[i] + index.n[i]) * 8;
  }
  index.key_lo[2] = std::max(index.key_lo[2], index.lowest);
}

std::shared_ptr<OccupiedBrick> read_brick(const octomap::OcTree& tree, std::uint64_t id, float threshold) {
  auto b = std::make_shared<OccupiedBrick>();
  std::fill(std::begin(b->log_odds), std::end(b->log_odds), kNotOccupied);
  bool any = false;
  for_each_known_voxel(tree, id, [&](unsigned v, float lo) {
    if (lo >= threshold) {
      b->log_odds[v] = lo;
      b->top = std::max(b->top, int(v >> 6));
      b->bottom = std::min(b->bottom, int(v >> 6));
      any = true;
    }
  });
  if (!any) return nullptr;
  b->hash = hash_brick(*b);
  return b;
}

}  // namespace

std::shared_ptr<const RayIndex> build_ray_index(const octomap::OcTree& tree, std::uint64_t version,
                                                const RayIndex* previous, const std::vector<std::uint64_t>& changed) {
  auto index = std::make_shared<RayIndex>();
  index->version = version;
  index->occupied_log_odds = tree.getOccupancyThresLog();
  if (previous && previous->occupied_log_odds == index->occupied_log_odds) {
    index->bricks = previous->bricks;
    for (std::uint64_t id : changed) {
      auto b = read_brick(tree, id, index->occupied_log_odds);
      if (b) index->bricks[id] = std::move(b);
      else index->bricks.erase(id);
    }
  } else {
    std::unordered_map<std::uint64_t, std::shared_ptr<OccupiedBrick>> bricks;
    const unsigned depth = tree.getTreeDepth();
    for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
      if (!tree.isNodeOccupied(*it)) continue;
      const unsigned size = 1u << (depth - it.getDepth());
      const octomap::OcTreeKey k = it.getKey();
      const unsigned mask = ~(size - 1);
      const unsigned x0 = k[0] & mask, y0 = k[1] & mask, z0 = k[2] & mask;
      const float lo = it->getLogOdds();
      for (unsigned z = z0; z < z0 + size; ++z)
        for (unsigned y = y0; y < y0 + size; ++y)
          for (unsigned x = x0; x < x0 + size; ++x) {
            const octomap::OcTreeKey key(static_cast<octomap::key_type>(x), static_cast<octomap::key_type>(y),
                                         static_cast<octomap::key_type>(z));
            auto& b = bricks[brick_id(key)];
            if (!b) {
              b = std::make_shared<OccupiedBrick>();
              std::fill(std::begin(b->log_odds), std::end(b->log_odds), kNotOccupied);
            }
            const unsigned v = voxel_index(key);
            b->log_odds[v] = lo;
            b->top = std::max(b->top, int(v >> 6));
            b->bottom = std::min(b->bottom, int(v >> 6));
          }
    }
    for (auto& [id, b] : bricks) {
      b->hash = hash_brick(*b);
      index->bricks.emplace(id, std::move(b));
    }
  }
  finish_index(*index);
  return index;
}

// --- ray casting ---------------------------------------------------------------

namespace {

// Stock castRay's range check: the voxel's centre, in floats, farther than
// max_range from the origin.
bool centre_beyond_range(const octomap::OcTree& tree, const octomap::point3d& origin, double max_range,
                         const octomap::OcTreeKey& k) {
  const octomap::point3d end = tree.keyToCoord(k);
  double d2 = 0.0;
  for (unsigned j = 0; j < 3; j++) d2 += ((end(j) - origin(j)) * (end(j) - origin(j)));
  return d2 > max_range * max_range;
}

// Stock castRay's walk (OccupancyOcTreeBase::castRay, OctoMap 1.9), step for
// step and with the same arithmetic, but looking voxels up in the index
// instead of searching the tree.
struct Walk {
  const octomap::OcTree& tree;
  const RayIndex& index;
  const octomap::point3d origin;
  octomap::point3d direction;
  double max_range;
  octomap::OcTreeKey key;
  int step[3];
  double t_max[3], t_delta[3];

  // True when the ray has left the occupied bricks' box along `dim` for good
  // (the box is convex) or is below every occupied voxel and going down.
  bool gone(unsigned dim) const {
    if (index.n[0] == 0) return true;
    return step[dim] > 0 ? int(key[dim]) >= index.key_hi[dim] : step[dim] < 0 && int(key[dim]) < index.key_lo[dim];
  }
  static unsigned min_dim(const double t[3]) {
    if (t[0] < t[1]) return t[0] < t[2] ? 0 : 2;
    return t[1] < t[2] ? 1 : 2;
  }
  bool overflow(unsigned dim) const {
    return (step[dim] < 0 && key[dim] == 0) || (step[dim] > 0 && key[dim] == 2 * 32768 - 1);
  }

  // The stock walk, from the start.
  float exact(const octomap::OcTreeKey& start) {
    key = start;
    double t[3] = {t_max[0], t_max[1], t_max[2]};
    for (;;) {
      const unsigned dim = min_dim(t);
      if (overflow(dim)) return kNotOccupied;
      key[dim] += step[dim];
      t[dim] += t_delta[dim];
      if (max_range > 0.0 && centre_beyond_range(tree, origin, max_range, key)) return kNotOccupied;
      const float v = index.log_odds_at(key);
      if (v >= index.occupied_log_odds) return v;
      if (gone(dim)) return kNotOccupied;
    }
  }
};

constexpr double kInf = std::numeric_limits<double>::infinity();
// Stock sums tMax += tDelta step by step; the fast walk computes tMax0 + n
// tDelta. Both lie within 1e-12 m of the exact value for any ray shorter than
// a kilometre, so a decision whose candidates differ by more than this is the
// same in both; closer ones are left to the stock walk.
constexpr double kTie = 1e-9;

}  // namespace

ViewStart view_origin(const octomap::OcTree& tree, const RayIndex& index, const octomap::OcTreeKey& origin_key) {
  ViewStart v;
  v.origin_key = origin_key;
  for (unsigned i = 0; i < 3; ++i) v.centre[i] = tree.keyToCoord(origin_key[i]);
  v.origin_log_odds = index.log_odds_at(origin_key);
  return v;
}

ViewStart view_start(const octomap::OcTree& tree, const RayIndex& index, const octomap::OcTreeKey& origin_key,
                     double slope_x, double slope_y) {
  ViewStart v = view_origin(tree, index, origin_key);
  if (index.n[0] == 0) return v;
  // The highest occupied voxel where the rays can be while above key z `level`.
  auto highest_under = [&](int level) {
    const double drop = (int(origin_key[2]) - level) * tree.getResolution();
    if (drop <= 0.0) return -1;
    const int rx = int(std::ceil(drop * slope_x / tree.getResolution())) + 1;
    const int ry = int(std::ceil(drop * slope_y / tree.getResolution())) + 1;
    const int x0 = (int(origin_key[0]) - rx) >> 3, x1 = (int(origin_key[0]) + rx) >> 3;
    const int y0 = (int(origin_key[1]) - ry) >> 3, y1 = (int(origin_key[1]) + ry) >> 3;
    int top = -1;
    for (int by = std::max(y0, index.b0[1]); by <= std::min(y1, index.b0[1] + index.n[1] - 1); ++by)
      for (int bx = std::max(x0, index.b0[0]); bx <= std::min(x1, index.b0[0] + index.n[0] - 1); ++bx)
        top = std::max(top, index.top_of_column(bx, by));
    return top;
  };
  int guess = index.top_of_column(origin_key[0] >> 3, origin_key[1] >> 3);
  if (guess < 0) guess = index.lowest;
  if (guess >= int(origin_key[2])) return v;
  // The region shrinks as the level rises: a level at or above the highest
  // voxel under the guess's region is a ceiling.
  const int top = highest_under(guess);
  v.ceiling = std::max(guess, top);
  if (v.ceiling >= int(origin_key[2])) v.ceiling = -1;
  return v;
}

float first_occupied_log_odds(const octomap::OcTree& tree, const RayIndex& index, const octomap::point3d& origin,
                              const octomap::point3d& direction_in, double max_range, octomap::OcTreeKey* hit,
                              const ViewStart* view) {
  const octomap::point3d direction = direction_in.normalized();  // as castRay normalises it
  ViewStart single;
  if (!view) {
    octomap::OcTreeKey k;
    if (!tree.coordToKeyChecked(origin, k)) return kNotOccupied;
    single = view_origin(tree, index, k);
    view = &single;
  }
  const octomap::OcTreeKey start = view->origin_key;
  const float occupied = index.occupied_log_odds;
  if (view->origin_log_odds >= occupied) {
    if (hit) *hit = start;
    return view->origin_log_odds;
  }
  if (index.n[0] == 0) return kNotOccupied;
  // castRay's initialisation, expression for expression.
  const double res = tree.getResolution();
  int step[3];
  double t_max[3], t_delta[3];
  for (unsigned i = 0; i < 3; ++i) {
    if (direction(i) > 0.0) step[i] = 1;
    else if (direction(i) < 0.0) step[i] = -1;
    else step[i] = 0;
    if (step[i] != 0) {
      double voxelBorder = view->centre[i];
      voxelBorder += double(step[i] * res * 0.5);
      t_max[i] = (voxelBorder - origin(i)) / direction(i);
      t_delta[i] = res / std::fabs(direction(i));
    } else {
      t_max[i] = std::numeric_limits<double>::max();
      t_delta[i] = std::numeric_limits<double>::max();
    }
  }
  if (step[0] == 0 && step[1] == 0 && step[2] == 0) return kNotOccupied;

  // Per axis, what the walk compares a key with, signed by the step so that
  // one comparison serves both directions: the ray has left the occupied
  // bricks' box for good (it is convex), or is below every occupied voxel
  // going down, once step * key >= gone_at; it would leave the key range
  // (castRay gives up there) once key == overflow_at.
  int gone_at[3], overflow_at[3];
  for (unsigned i = 0; i < 3; ++i) {
    gone_at[i] = step[i] > 0 ? index.key_hi[i] : step[i] < 0 ? 1 - index.key_lo[i] : std::numeric_limits<int>::max();
    overflow_at[i] = step[i] > 0 ? 2 * 32768 - 1 : step[i] < 0 ? 0 : -1;
  }
  octomap::OcTreeKey key = start;
  auto gone = [&](unsigned i) { return step[i] * int(key[i]) >= gone_at[i]; };
  for (unsigned i = 0; i < 3; ++i)
    if (step[i] != 0 && gone(i)) return kNotOccupied;

  // The ray can reach beyond max_range only in a voxel it enters after
  // `near_t`: a voxel's centre lies within sqrt(3)/2 voxel sizes of the
  // point where the ray enters it. The margin covers stock's float arithmetic
  // (coordinates and differences rounded to float, relative 6e-8).
  const bool ranged = max_range > 0.0;
  const double near_t =
      ranged ? max_range - res - 1e-5 * (std::fabs(origin(0)) + std::fabs(origin(1)) + std::fabs(origin(2)) + 2.0 * max_range) - 1e-6
             : kInf;
  auto finish = [&](float value) {
    if (hit) *hit = key;
    return value;
  };

  // The fast walk: the same voxels, skipping the empty ones a brick or a
  // column at a time. An axis the ray does not move along crosses at
  // infinity (tm = inf, td = 0), so that the crossings need no test.
  long n[3] = {0, 0, 0};
  double tm[3], td[3], inv_delta[3], t[3];
  const double inv_res = 1.0 / res;
  for (unsigned i = 0; i < 3; ++i) {
    tm[i] = step[i] ? t_max[i] : kInf;
    td[i] = step[i] ? t_delta[i] : 0.0;
    inv_delta[i] = std::fabs(direction(i)) * inv_res;  // only for estimates
    t[i] = tm[i];
  }
  auto crossing = [&](unsigned i, long m) { return tm[i] + double(m) * td[i]; };
  // Where a skip goes: crossing number `m` of `axis`, at t.
  struct Target {
    double t = kInf;
    unsigned axis = 0;
    long m = 0;
  };
  auto consider = [&](Target& best, unsigned axis, long m) {
    const double c = crossing(axis, m);
    if (c < best.t) best = Target{c, axis, m};
  };
  // The crossing (of axis i) that leaves the current brick.
  auto brick_exit = [&](Target& best, unsigned i) {
    if (!step[i]) return;
    const long m = step[i] > 0 ? 8 - long(key[i] & 7u) : long(key[i] & 7u) + 1;
    consider(best, i, n[i] + m - 1);
  };
  int ceiling = step[2] < 0 ? view->ceiling : -1;
  // The brick of the last look for a skip. Looking again before the walk
  // leaves it would find nothing: the brick's exits and its column's top
  // stay where they were, and a ray going down stays below the top once
  // there.
  std::uint64_t looked_from = ~std::uint64_t{0};
  // The brick the key lies in, found again only when the key leaves it.
  std::uint64_t brick_of_key = 0;
  const OccupiedBrick* brick = nullptr;
  auto find_brick = [&] {
    brick_of_key = brick_id(key);
    brick = index.brick_at(key[0] >> 3, key[1] >> 3, key[2] >> 3);
  };
  find_brick();
  // Skips above every occupied voxel of the key's brick column (going down),
  // or through its brick when that has none.
  auto skip = [&] {
    Target target;
    const int bx = key[0] >> 3, by = key[1] >> 3;
    if (ceiling >= 0 && int(key[2]) > ceiling) {
      // Down to the view's ceiling in one go.
      consider(target, 2, n[2] + (long(key[2]) - ceiling) - 1);
      ceiling = -1;
    } else {
      const int top = step[2] < 0 ? index.top_of_column(bx, by) : 0;
      if (step[2] < 0 && int(key[2]) > top) {
        brick_exit(target, 0);
        brick_exit(target, 1);
        if (top >= 0) consider(target, 2, n[2] + (long(key[2]) - top) - 1);
      } else if (!brick) {
        brick_exit(target, 0);
        brick_exit(target, 1);
        brick_exit(target, 2);
      }
    }
    const double now = std::min({t[0], t[1], t[2]});
    if (target.t < kInf && target.t > now && !(ranged && target.t + 2.0 * res > max_range)) {
      // Each axis goes to its first crossing at or after the target: the
      // target's own axis to the target, the others to the next integer of
      // an estimate, which is exact unless the target lies within a few
      // kTie of one of their crossings (then: step instead; a step settles
      // ties exactly where it can).
      bool ok = true;
      long to[3] = {n[0], n[1], n[2]};
      for (unsigned i = 0; i < 3; ++i) {
        if (!step[i]) continue;
        if (i == target.axis) {
          to[i] = target.m;
          continue;
        }
        const double x = (target.t - tm[i]) * inv_delta[i];
        // ceil(x), without a call to libm or a branch that half the rays mispredict
        const long m = long(x) + long(double(long(x)) < x);
        const double mx = double(m) - x;
        if ((mx * td[i] <= 4.0 * kTie) | ((m > 0) & ((1.0 - mx) * td[i] <= 4.0 * kTie))) {
          ok = false;
          break;
        }
        to[i] = std::max(n[i], m);
      }
      if (ok) {
        for (unsigned i = 0; i < 3; ++i) {
          if (!step[i]) continue;
          key[i] = static_cast<octomap::key_type>(int(key[i]) + step[i] * int(to[i] - n[i]));
          n[i] = to[i];
          t[i] = crossing(i, n[i]);
        }
        find_brick();
      }
    }
  };
  for (;;) {
    if (brick_of_key != looked_from || ceiling >= 0) {
      looked_from = brick_of_key;
      skip();
    }
    // One step of the stock walk.
    const unsigned dim = Walk::min_dim(t);
    const double entered = t[dim];
    if ((t[0] - entered <= kTie) + (t[1] - entered <= kTie) + (t[2] - entered <= kTie) > 1) {
      // A near tie is decided as stock decides it when both values are stock's
      // own bits (at most one addition so far), or when both axes run the
      // same sequence (stock's sums are then equal too, and the same rule
      // breaks the tie). Anything else: the stock walk from the start.
      for (unsigned j = 0; j < 3; ++j) {
        if (j == dim || t[j] - entered > kTie) continue;
        const bool stock_bits = n[j] <= 1 && n[dim] <= 1;
        const bool same_sequence = n[j] == n[dim] && tm[j] == tm[dim] && td[j] == td[dim];
        if (!stock_bits && !same_sequence) {
          Walk w{tree, index, origin, direction, max_range, start, {step[0], step[1], step[2]},
                 {t_max[0], t_max[1], t_max[2]}, {t_delta[0], t_delta[1], t_delta[2]}};
          const float value = w.exact(start);
          if (hit && !std::isnan(value)) *hit = w.key;
          return value;
        }
      }
    }
    if (int(key[dim]) == overflow_at[dim]) return kNotOccupied;
    key[dim] = static_cast<octomap::key_type>(key[dim] + step[dim]);
    t[dim] = crossing(dim, ++n[dim]);
    if (entered > near_t && centre_beyond_range(tree, origin, max_range, key)) return kNotOccupied;
    if (brick_id(key) != brick_of_key) find_brick();
    const float v = brick ? brick->log_odds[voxel_index(key)] : kNotOccupied;
    if (v >= occupied) return finish(v);
    if (gone(dim)) return kNotOccupied;
  }
}

}  // namespace auvsurvey::map::detail
