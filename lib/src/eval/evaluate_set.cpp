// evaluate() of a map set, tile by tile (issue 28 item 3).
//
// The one map's evaluation is a sequence of global steps: a height field over
// all the points, samples drawn over the whole mesh's area (ICP's, then the
// distances'), windows over the area, statistics over all samples and
// windows. Each is done here from blocks of the height field that a tile and
// its margin need, with the whole site's arithmetic:
//
// - A face of the height field depends on its cell's four grid points alone,
//   and grid points are world positions (lo + index x cell), so a block's
//   faces are the whole site's faces bit for bit, in the same relative order.
// - A sample is three numbers drawn in turn from the seeded engine, whatever
//   the mesh: the face it lands on is where the running sum of face areas,
//   in the whole mesh's face order (row-major over cells), first passes the
//   first number times the total. A sweep over the tiles' faces in that
//   order, one row of tiles at a time, makes the same running sum; a second
//   sweep finds every sample's face. Samples are few (--samples), faces many.
// - ICP aligns those samples onto the truth's, so its transform is the one
//   map's; each block is moved by it.
// - A window takes its faces in mesh order: the tile holding its centre
//   computes it from a block reaching past the window's edge. The windows
//   centred in a row of tiles are whole rows of the window grid: they are
//   held for that row only, then tallied in row-major order, which over the
//   rows of tiles in turn is the whole grid's order.
// - A truth sample's distance to the reconstruction is the distance to the
//   block around its tile once no face outside the block can be nearer;
//   otherwise the block grows.
// - Statistics are sums over samples and windows in their one-map order.

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <functional>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <list>
#include <map>
#include <memory>
#include <numeric>
#include <set>
#include <string>
#include <unordered_map>
#include <utility>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/core/stage_error.hpp"
#include "auvsurvey/eval/evaluate.hpp"
#include "auvsurvey/terrain/import.hpp"
#include "evaluate_detail.hpp"
#include "heightfield.hpp"
#include "polygon.hpp"
#include "sampling.hpp"

namespace auvsurvey::eval {

bool tile_local(const EvaluationOptions& options) {
  return options.reconstruction.method == ReconstructionMethod::heightfield;
}

namespace {

using detail::HeightfieldGrid;
using detail::HeightfieldPart;

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

long floor_div(long a, long b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

// "2^21" for a power of two, else the number.
std::string count_text(std::size_t n) {
  for (int bit = 0; bit < 64; ++bit)
    if (n == std::size_t{1} << bit) return "2^" + std::to_string(bit);
  return std::to_string(n);
}

// Window pairs in an unnamed temporary file (std::tmpfile: gone when the
// process is), read back in the order put: a map set's windows of the second
// and later sizes while the first size's are handed on.
class WindowSpill {
 public:
  WindowSpill() = default;
  ~WindowSpill() {
    if (file_) std::fclose(file_);
  }
  WindowSpill(const WindowSpill&) = delete;
  WindowSpill& operator=(const WindowSpill&) = delete;

  void put(const WindowPair& pair) {
    if (!file_) file_ = std::tmpfile();
    if (!file_) throw Error("windows: cannot make a temporary file: " + std::string(std::strerror(errno)));
    Record r;
    encode(pair.estimate, r.data());
    encode(pair.truth, r.data() + kFields);
    if (std::fwrite(r.data(), sizeof r, 1, file_) != 1)
      throw Error("windows: cannot write a temporary file: " + std::string(std::strerror(errno)));
    ++count_;
  }
  template <class Fn>
  void replay(Fn&& fn) {
    if (!file_) return;
    if (std::fflush(file_) != 0 || std::fseek(file_, 0, SEEK_SET) != 0)
      throw Error("windows: cannot read a temporary file back: " + std::string(std::strerror(errno)));
    Record r;
    for (std::size_t n = 0; n < count_; ++n) {
      if (std::fread(r.data(), sizeof r, 1, file_) != 1) throw Error("windows: cannot read a temporary file back");
      WindowPair pair;
      decode(r.data(), pair.estimate);
      decode(r.data() + kFields, pair.truth);
      fn(pair);
    }
  }

 private:
  // Every field of a WindowRugosity, as doubles (its indices, at most 2^53, exactly).
  static constexpr std::size_t kFields = 14;
  using Record = std::array<double, 2 * kFields>;
  static void encode(const WindowRugosity& w, double* v) {
    const double fields[kFields] = {w.size, static_cast<double>(w.column), static_cast<double>(w.row),
                                    w.center.x(), w.center.y(), w.surface_area, w.xy_area, w.plane_area,
                                    w.plane_normal.x(), w.plane_normal.y(), w.plane_normal.z(), w.coverage,
                                    w.rugosity, w.xy_rugosity};
    std::copy(fields, fields + kFields, v);
  }
  static void decode(const double* v, WindowRugosity& w) {
    w.size = v[0];
    w.column = static_cast<std::size_t>(v[1]);
    w.row = static_cast<std::size_t>(v[2]);
    w.center = Eigen::Vector2d(v[3], v[4]);
    w.surface_area = v[5];
    w.xy_area = v[6];
    w.plane_area = v[7];
    w.plane_normal = Eigen::Vector3d(v[8], v[9], v[10]);
    w.coverage = v[11];
    w.rugosity = v[12];
    w.xy_rugosity = v[13];
  }
  std::FILE* file_ = nullptr;
  std::size_t count_ = 0;
};

// The set's points as surface_points(set, area, top) takes them, a tile at a
// time, the near ones kept for the last few tiles asked for.
class SitePoints {
 public:
  SitePoints(const map::MapSet& set, const std::optional<Area>& area, metrics::TopSurface top, double occupied,
             const NearBox& box)
      : set_(set), area_(area), top_(top), occupied_(occupied), box_(box) {
    for (const auto key : set.tiles()) present_.insert(key);
    n_ = static_cast<long>(set.index().tile_voxels());
    res_ = set.index().resolution;
    origin_ = set.index().frame.origin.head<2>();
  }
  void set_capacity(std::size_t tiles) { capacity_ = std::max<std::size_t>(tiles, 4); }
  const std::set<map::TileKey>& present() const { return present_; }
  double resolution() const { return res_; }

  // The tile column (row) of a world x (y): the tiles' columns partition the plane.
  long tile_x(double x) const { return floor_div(static_cast<long>(std::floor((x - origin_.x()) / res_)), n_); }
  long tile_y(double y) const { return floor_div(static_cast<long>(std::floor((y - origin_.y()) / res_)), n_); }

  // The tile's share of the one map's points (each point comes from the
  // tile holding its column), far ones included.
  std::vector<Eigen::Vector3d> all(map::TileKey key) const {
    const map::OccupancyMap tile = set_.read_tile(key);
    if (top_ == metrics::TopSurface::voxel) return occupied_voxel_centres(tile, area_, occupied_);
    Eigen::Vector2d min, max;
    set_.box_of(key, min, max);
    Area b{min.array() - res_, max.array() + res_};
    if (area_) b = Area{b.min.cwiseMax(area_->min), b.max.cwiseMin(area_->max)};
    if (!(b.max.array() >= b.min.array()).all()) return {};
    return surface_points(tile, b, top_, occupied_);
  }

  // The tile's points inside near_box().
  const std::vector<Eigen::Vector3d>& near(map::TileKey key) {
    static const std::vector<Eigen::Vector3d> none;
    if (!present_.count(key)) return none;
    auto it = cache_.find(key);
    if (it != cache_.end()) {
      order_.splice(order_.begin(), order_, it->second.second);
      return it->second.first;
    }
    std::vector<Eigen::Vector3d> points = all(key);
    points.erase(std::remove_if(points.begin(), points.end(), [&](const Eigen::Vector3d& p) { return box_.excludes(p); }),
                 points.end());
    order_.push_front(key);
    auto& entry = cache_[key];
    entry = {std::move(points), order_.begin()};
    while (cache_.size() > capacity_) {
      cache_.erase(order_.back());
      order_.pop_back();
    }
    return entry.first;
  }

  // The near points whose XY lies in [min, max].
  std::vector<Eigen::Vector3d> in_box(const Eigen::Vector2d& min, const Eigen::Vector2d& max) {
    std::vector<Eigen::Vector3d> out;
    for (long ty = tile_y(min.y() - res_); ty <= tile_y(max.y() + res_); ++ty)
      for (long tx = tile_x(min.x() - res_); tx <= tile_x(max.x() + res_); ++tx)
        for (const auto& p : near(map::TileKey{static_cast<int>(tx), static_cast<int>(ty)}))
          if (p.x() >= min.x() && p.x() <= max.x() && p.y() >= min.y() && p.y() <= max.y()) out.push_back(p);
    return out;
  }

 private:
  const map::MapSet& set_;
  std::optional<Area> area_;
  metrics::TopSurface top_;
  double occupied_;
  NearBox box_;
  std::set<map::TileKey> present_;
  long n_ = 1;
  double res_ = 1.0;
  Eigen::Vector2d origin_;
  std::size_t capacity_ = 16;
  std::list<map::TileKey> order_;
  std::map<map::TileKey, std::pair<std::vector<Eigen::Vector3d>, std::list<map::TileKey>::iterator>> cache_;
};

// A face of the evaluated mesh: its corners and, for each, the grid point it
// is (>= 0) or the corner of the face's own clipped piece (-1 - k).
struct Face {
  Eigen::Vector3d v[3];
  std::int64_t id[3];
  bool new_piece = false;  // the first face of a clipped piece's fan
};

// The first index in [0, n] whose key reaches `at` (keys ascending).
template <class Key>
long first_reaching(long n, long at, const Key& key) {
  long lo = 0, hi = n;
  while (lo < hi) {
    const long mid = lo + (hi - lo) / 2;
    if (key(mid) >= at)
      hi = mid;
    else
      lo = mid + 1;
  }
  return lo;
}

class TiledEvaluation {
 public:
  TiledEvaluation(SitePoints& site, const HeightfieldGrid& grid, const Area& area, const EvaluationOptions& options)
      : site_(site), grid_(grid), area_(area), options_(options) {
    tx0_ = site.tile_x(grid.x(0));
    tx1_ = site.tile_x(grid.x(grid.nx - 1));
    ty0_ = site.tile_y(grid.y(0));
    ty1_ = site.tile_y(grid.y(grid.ny - 1));
    site.set_capacity(static_cast<std::size_t>(3 * (tx1_ - tx0_ + 3)));
  }

  void set_transform(const Eigen::Isometry3d& transform, double shift) {
    transform_ = transform;
    moved_ = true;
    shift_ = shift;
  }
  double shift() const { return shift_; }

  // The faces of the cells [i0, i1) x [j0, j1) (clamped to the grid).
  HeightfieldPart part(long i0, long i1, long j0, long j1) const {
    i0 = std::max(i0, 0L), j0 = std::max(j0, 0L);
    i1 = std::min(i1, grid_.nx - 1), j1 = std::min(j1, grid_.ny - 1);
    if (i1 <= i0 || j1 <= j0) return {};
    const double h = 0.51 * grid_.cell;
    const auto points = site_.in_box({grid_.x(i0) - h, grid_.y(j0) - h}, {grid_.x(i1) + h, grid_.y(j1) + h});
    return detail::heightfield_part(points, grid_, i0, i1, j0, j1);
  }

  // The grid points (rows) a tile column (row) holds.
  long first_column(long tx) const {
    return first_reaching(grid_.nx, tx, [&](long i) { return site_.tile_x(grid_.x(i)); });
  }
  long first_row(long ty) const {
    return first_reaching(grid_.ny, ty, [&](long j) { return site_.tile_y(grid_.y(j)); });
  }

  // The faces of the evaluated mesh that reconstruction face `f` of `part`
  // becomes (moved by ICP, clipped to the area), appended; its area after
  // ICP, before clipping, returned. With `final` false, the face as built.
  double faces_of(const HeightfieldPart& part, std::size_t f, bool final, std::vector<Face>& out) const {
    const auto& corners = part.mesh.faces[f];
    Face face;
    for (int k = 0; k < 3; ++k) {
      face.v[k] = part.mesh.vertices[static_cast<std::size_t>(corners[k])];
      face.id[k] = static_cast<std::int64_t>(part.vertex_id[static_cast<std::size_t>(corners[k])]);
    }
    // compact_mesh of the reconstruction drops faces of no area.
    if (!(triangle_area(face.v[0], face.v[1], face.v[2]) > 0.0)) return 0.0;
    if (!final) {
      out.push_back(face);
      return 0.0;
    }
    if (moved_)
      for (auto& v : face.v) v = transform_ * v;
    const double moved_area = triangle_area(face.v[0], face.v[1], face.v[2]);
    if (options_.whole_mesh) {
      out.push_back(face);
      return moved_area;
    }
    // As clip_mesh, then its compact_mesh: whole faces keep their corners,
    // cut ones are fans of new corners, and faces of no area go.
    int inside = 0;
    for (const auto& v : face.v) inside += area_.contains(v.x(), v.y());
    if (inside == 3) {
      if (moved_area > 0.0) out.push_back(face);
      return moved_area;
    }
    detail::Polygon triangle;
    triangle.size = 3;
    for (int k = 0; k < 3; ++k) triangle.corners[k] = face.v[k];
    const detail::Polygon piece =
        detail::clip_to_box(triangle, area_.min.x(), area_.min.y(), area_.max.x(), area_.max.y());
    bool first = true;
    for (int k = 1; k + 1 < piece.size; ++k) {
      Face fan;
      const int corner[3] = {0, k, k + 1};
      for (int c = 0; c < 3; ++c) {
        fan.v[c] = piece.corners[corner[c]];
        fan.id[c] = -1 - corner[c];
      }
      if (!(triangle_area(fan.v[0], fan.v[1], fan.v[2]) > 0.0)) continue;
      fan.new_piece = first;
      first = false;
      out.push_back(fan);
    }
    return moved_area;
  }

  // Calls fn(face) for every face of the reconstruction (`final` false) or
  // of the evaluated mesh, in the whole mesh's order: a row of tiles at a
  // time, and in it row of cells by row of cells across the tiles. Adds the
  // moved faces' area before clipping to *moved_area.
  template <class Fn>
  void sweep(bool final, Fn&& fn, double* moved_area = nullptr) const {
    std::vector<Face> faces;
    for (long ty = ty0_; ty <= ty1_; ++ty) {
      const long j0 = first_row(ty), j1 = std::min(first_row(ty + 1), grid_.ny - 1);
      if (j1 <= j0) continue;
      std::vector<HeightfieldPart> parts;
      for (long tx = tx0_; tx <= tx1_; ++tx) parts.push_back(part(first_column(tx), first_column(tx + 1), j0, j1));
      std::vector<std::size_t> next(parts.size(), 0);
      for (long j = j0; j < j1; ++j)
        for (std::size_t p = 0; p < parts.size(); ++p)
          for (; next[p] < parts[p].mesh.faces.size() && parts[p].face_row[next[p]] == j; ++next[p]) {
            faces.clear();
            const double a = faces_of(parts[p], next[p], final, faces);
            if (moved_area) *moved_area += a;
            for (const auto& face : faces) fn(face, j);
          }
    }
  }

  // The samples sample_surface would draw from the swept mesh with `draws`
  // (three numbers each, the second's square root taken), given its total area.
  std::vector<Eigen::Vector3d> samples(bool final, const std::vector<std::array<double, 3>>& draws, double total) const {
    std::vector<Eigen::Vector3d> out(draws.size());
    std::vector<double> pick(draws.size());
    for (std::size_t n = 0; n < draws.size(); ++n) pick[n] = draws[n][0] * total;
    std::vector<std::size_t> order(draws.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return pick[a] < pick[b]; });
    std::size_t k = 0;
    double cumulative = 0.0;
    Face last{};
    bool any = false;
    sweep(final, [&](const Face& f, long) {
      cumulative += triangle_area(f.v[0], f.v[1], f.v[2]);
      for (; k < order.size() && pick[order[k]] < cumulative; ++k) {
        const auto& d = draws[order[k]];
        out[order[k]] = detail::point_in_triangle(f.v[0], f.v[1], f.v[2], d[1], d[2]);
      }
      last = f;
      any = true;
    });
    if (!any) throw Error("mesh: the mesh has no faces");
    for (; k < order.size(); ++k) {
      const auto& d = draws[order[k]];
      out[order[k]] = detail::point_in_triangle(last.v[0], last.v[1], last.v[2], d[1], d[2]);
    }
    return out;
  }

  // The evaluated mesh's faces over the cells around a world box, grown by
  // `grow` metres, in mesh order, and the grid block they come from.
  struct Block {
    io::TriangleMesh mesh;
    long i0 = 0, i1 = 0, j0 = 0, j1 = 0;
  };
  Block block(const Eigen::Vector2d& min, const Eigen::Vector2d& max, double grow) const {
    Block b;
    const double c = grid_.cell;
    b.i0 = std::max(0L, static_cast<long>(std::floor((min.x() - grow - grid_.lo.x()) / c)) - 1);
    b.j0 = std::max(0L, static_cast<long>(std::floor((min.y() - grow - grid_.lo.y()) / c)) - 1);
    b.i1 = std::min(grid_.nx - 1, static_cast<long>(std::ceil((max.x() + grow - grid_.lo.x()) / c)) + 1);
    b.j1 = std::min(grid_.ny - 1, static_cast<long>(std::ceil((max.y() + grow - grid_.lo.y()) / c)) + 1);
    if (b.i1 <= b.i0 || b.j1 <= b.j0) return b;
    const HeightfieldPart p = part(b.i0, b.i1, b.j0, b.j1);
    std::vector<Face> faces;
    for (std::size_t f = 0; f < p.mesh.faces.size(); ++f) {
      faces.clear();
      faces_of(p, f, true, faces);
      for (const auto& face : faces) {
        const int first = static_cast<int>(b.mesh.vertices.size());
        for (const auto& v : face.v) b.mesh.vertices.push_back(v);
        b.mesh.faces.emplace_back(first, first + 1, first + 2);
      }
    }
    return b;
  }
  // How far from `p` (XY) a face outside the block can come: infinite on a
  // side where the block reaches the grid's edge.
  double clearance(const Block& b, const Eigen::Vector3d& p) const {
    const double inf = std::numeric_limits<double>::infinity();
    const double d = std::min({b.i0 > 0 ? p.x() - grid_.x(b.i0) : inf, b.i1 < grid_.nx - 1 ? grid_.x(b.i1) - p.x() : inf,
                               b.j0 > 0 ? p.y() - grid_.y(b.j0) : inf, b.j1 < grid_.ny - 1 ? grid_.y(b.j1) - p.y() : inf});
    return d - shift_;
  }

 private:
  SitePoints& site_;
  HeightfieldGrid grid_;
  Area area_;
  const EvaluationOptions& options_;
  long tx0_ = 0, tx1_ = -1, ty0_ = 0, ty1_ = -1;
  Eigen::Isometry3d transform_ = Eigen::Isometry3d::Identity();
  bool moved_ = false;
  double shift_ = 0.0;
};

std::vector<std::array<double, 3>> draw(std::mt19937_64& rng, std::size_t count) {
  std::vector<std::array<double, 3>> draws(count);
  for (auto& d : draws) {
    d[0] = detail::canonical(rng);
    d[1] = std::sqrt(detail::canonical(rng));
    d[2] = detail::canonical(rng);
  }
  return draws;
}

// The vertices of the evaluated mesh in its order: compact_mesh numbers them
// as faces first use them. A grid point is used by faces of its own row of
// cells and the one below, so numbers are kept for two rows of grid points.
class VertexNumbers {
 public:
  explicit VertexNumbers(long nx) : nx_(static_cast<std::uint64_t>(nx)) {}
  // Numbers the face's corners; calls fn(v) for each corner new to the mesh.
  // A cut piece's corners are its own, shared by the faces of its fan only.
  template <class Fn>
  std::array<std::uint64_t, 3> number(const Face& f, long row, Fn&& fn) {
    while (!rows_.empty() && rows_.begin()->first < row) rows_.erase(rows_.begin());
    if (f.new_piece) piece_.clear();
    std::array<std::uint64_t, 3> out{};
    for (int k = 0; k < 3; ++k) {
      const bool grid_point = f.id[k] >= 0;
      auto& numbers = grid_point ? rows_[static_cast<long>(static_cast<std::uint64_t>(f.id[k]) / nx_)] : piece_;
      auto [it, added] = numbers.emplace(static_cast<std::uint64_t>(f.id[k]), count_);
      if (added) {
        ++count_;
        fn(f.v[k]);
      }
      out[k] = it->second;
    }
    return out;
  }
  std::uint64_t count() const { return count_; }

 private:
  std::uint64_t nx_;
  std::uint64_t count_ = 0;
  std::map<long, std::unordered_map<std::uint64_t, std::uint64_t>> rows_;
  std::unordered_map<std::uint64_t, std::uint64_t> piece_;
};

// The ground truth, a block of faces at a time: a mesh held whole (its faces
// found through buckets of the tile edge), or a DEM read a window at a time
// (terrain::DemTruth). Either gives the faces of the whole truth's mesh, bit
// for bit and in its order, so a sample or distance drawn from its blocks is
// the whole truth's.
class TruthBlocks {
 public:
  virtual ~TruthBlocks() = default;
  // Calls fn(part) for consecutive runs of the whole truth's faces, in its
  // order, each run a mesh of its own (faces and their vertices).
  virtual void sweep(const std::function<void(const io::TriangleMesh&)>& fn) = 0;
  // The faces whose XY box meets [min, max] (perhaps a few more), in the
  // whole truth's order.
  virtual io::TriangleMesh block(const Eigen::Vector2d& min, const Eigen::Vector2d& max) = 0;
  // What the whole truth spans, its first face's first vertex (SurfaceDistance's
  // origin) and its area summed in face order (sample_surface's total).
  Area bounds;
  double z_lo = 0.0, z_hi = 0.0;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  double total = 0.0;
};

// Faces a run of the truth's sweep holds.
constexpr std::size_t kRunFaces = std::size_t{1} << 19;

class MeshTruth final : public TruthBlocks {
 public:
  MeshTruth(const io::TriangleMesh& mesh, double bucket) : mesh_(mesh), bucket_(bucket) {
    validate_mesh(mesh, "truth");
    bounds = xy_bounds(mesh);
    z_lo = std::numeric_limits<double>::infinity(), z_hi = -z_lo;
    for (const auto& v : mesh.vertices) z_lo = std::min(z_lo, v.z()), z_hi = std::max(z_hi, v.z());
    origin = mesh.vertices[static_cast<std::size_t>(mesh.faces.front()[0])];
    // Counted first, so that each bucket holds its faces and no spare room.
    // A face over more than a few buckets (a skirt or base under the site)
    // is kept once, in wide_, rather than in each.
    std::map<std::pair<long, long>, std::size_t> counts;
    for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
      const auto [lo, hi] = face_box(f);
      total += triangle_area(corner(f, 0), corner(f, 1), corner(f, 2));
      if (wide(lo, hi)) {
        wide_.push_back(static_cast<std::uint32_t>(f));
        continue;
      }
      for (long y = cell(lo.y()); y <= cell(hi.y()); ++y)
        for (long x = cell(lo.x()); x <= cell(hi.x()); ++x) ++counts[{y, x}];
    }
    for (const auto& [key, n] : counts) buckets_[key].reserve(n);
    for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
      const auto [lo, hi] = face_box(f);
      if (wide(lo, hi)) continue;
      for (long y = cell(lo.y()); y <= cell(hi.y()); ++y)
        for (long x = cell(lo.x()); x <= cell(hi.x()); ++x) buckets_[{y, x}].push_back(static_cast<std::uint32_t>(f));
    }
  }
  void sweep(const std::function<void(const io::TriangleMesh&)>& fn) override {
    for (std::size_t f0 = 0; f0 < mesh_.faces.size(); f0 += kRunFaces) {
      const std::size_t f1 = std::min(mesh_.faces.size(), f0 + kRunFaces);
      io::TriangleMesh part;
      for (std::size_t f = f0; f < f1; ++f) add(part, f);
      fn(part);
    }
  }
  io::TriangleMesh block(const Eigen::Vector2d& min, const Eigen::Vector2d& max) override {
    std::vector<std::uint32_t> faces;
    for (long y = cell(min.y()); y <= cell(max.y()); ++y)
      for (long x = cell(min.x()); x <= cell(max.x()); ++x) {
        auto it = buckets_.find({y, x});
        if (it != buckets_.end()) faces.insert(faces.end(), it->second.begin(), it->second.end());
      }
    std::sort(faces.begin(), faces.end());
    faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
    // The wide faces, in face order among the others (no face is in both).
    std::vector<std::uint32_t> all(faces.size() + wide_.size());
    std::merge(faces.begin(), faces.end(), wide_.begin(), wide_.end(), all.begin());
    io::TriangleMesh part;
    for (const std::uint32_t f : all) {
      const auto [lo, hi] = face_box(f);
      if (hi.x() >= min.x() && lo.x() <= max.x() && hi.y() >= min.y() && lo.y() <= max.y()) add(part, f);
    }
    return part;
  }

 private:
  const Eigen::Vector3d& corner(std::size_t f, int k) const {
    return mesh_.vertices[static_cast<std::size_t>(mesh_.faces[f][k])];
  }
  using Box = std::pair<Eigen::Vector2d, Eigen::Vector2d>;
  Box face_box(std::size_t f) const {
    Eigen::Vector2d lo = corner(f, 0).head<2>(), hi = lo;
    for (int k = 1; k < 3; ++k) lo = lo.cwiseMin(corner(f, k).head<2>()), hi = hi.cwiseMax(corner(f, k).head<2>());
    return {lo, hi};
  }
  long cell(double v) const {
    return static_cast<long>(std::clamp(std::floor(v / bucket_), -1e15, 1e15));
  }
  // Whether the face's box spans more than kWideBuckets buckets.
  static constexpr double kWideBuckets = 16.0;
  bool wide(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) const {
    return static_cast<double>(cell(hi.x()) - cell(lo.x()) + 1) * static_cast<double>(cell(hi.y()) - cell(lo.y()) + 1) >
           kWideBuckets;
  }
  void add(io::TriangleMesh& part, std::size_t f) const {
    const int first = static_cast<int>(part.vertices.size());
    for (int k = 0; k < 3; ++k) part.vertices.push_back(corner(f, k));
    part.faces.emplace_back(first, first + 1, first + 2);
  }
  const io::TriangleMesh& mesh_;
  double bucket_;
  std::map<std::pair<long, long>, std::vector<std::uint32_t>> buckets_;
  std::vector<std::uint32_t> wide_;  // in face order
};

// Cells of a run of a DEM's sweep.
constexpr std::size_t kRunCells = std::size_t{1} << 18;

class DemBlocks final : public TruthBlocks {
 public:
  explicit DemBlocks(terrain::DemTruth& dem) : dem_(dem) {
    bounds = Area{{dem.x_lo(), dem.y_lo()}, {dem.x_hi(), dem.y_hi()}};
    z_lo = dem.z_lo(), z_hi = dem.z_hi();
    // validate_mesh's checks of the whole mesh (its vertices are the DEM's
    // checked heights): faces, and some area.
    bool any = false;
    sweep([&](const io::TriangleMesh& part) {
      for (const auto& f : part.faces) {
        if (!any) origin = part.vertices[static_cast<std::size_t>(f[0])];
        any = true;
        total += triangle_area(part.vertices[f[0]], part.vertices[f[1]], part.vertices[f[2]]);
      }
    });
    if (!any) throw Error(dem.name(), "the mesh has no faces");
    if (!(total > 0.0)) throw Error(dem.name(), "the mesh has no area (every face is degenerate)");
  }
  void sweep(const std::function<void(const io::TriangleMesh&)>& fn) override {
    const io::Raster& g = dem_.grid();
    const std::size_t rows = std::max<std::size_t>(1, kRunCells / g.cols);
    for (std::size_t r0 = 0; r0 + 1 < g.rows; r0 += rows) {
      const std::size_t r1 = std::min(r0 + rows, g.rows - 1);
      fn(dem_.cells(r0, r1, 0, g.cols - 1));
    }
  }
  io::TriangleMesh block(const Eigen::Vector2d& min, const Eigen::Vector2d& max) override {
    const io::Raster& g = dem_.grid();
    // Corner columns and rows of the cells that meet the box, one more on
    // every side for the rounding.
    const double last_c = static_cast<double>(g.cols - 1), last_r = static_cast<double>(g.rows - 1);
    const double c0 = std::clamp(std::floor((min.x() - g.x_min) / g.dx - 0.5) - 1.0, 0.0, last_c);
    const double c1 = std::clamp(std::ceil((max.x() - g.x_min) / g.dx - 0.5) + 1.0, 0.0, last_c);
    const double r0 = std::clamp(std::floor((g.y_max - max.y()) / g.dy - 0.5) - 1.0, 0.0, last_r);
    const double r1 = std::clamp(std::ceil((g.y_max - min.y()) / g.dy - 0.5) + 1.0, 0.0, last_r);
    if (!(c0 < c1) || !(r0 < r1)) return {};
    return dem_.cells(static_cast<std::size_t>(r0), static_cast<std::size_t>(r1), static_cast<std::size_t>(c0),
                      static_cast<std::size_t>(c1));
  }

 private:
  terrain::DemTruth& dem_;
};

bool has_area(const io::TriangleMesh& mesh) {
  for (const auto& f : mesh.faces)
    if (triangle_area(mesh.vertices[f[0]], mesh.vertices[f[1]], mesh.vertices[f[2]]) > 0.0) return true;
  return false;
}

// The XY distance from p to the box, a lower bound of its distance to what
// the box holds.
double xy_gap(const Eigen::Vector3d& p, const Eigen::Vector2d& min, const Eigen::Vector2d& max) {
  const double dx = std::max({min.x() - p.x(), 0.0, p.x() - max.x()});
  const double dy = std::max({min.y() - p.y(), 0.0, p.y() - max.y()});
  return std::hypot(dx, dy);
}

// A distance decided from a part is trusted only this far inside its
// clearance: the rounding of coordinates as large as p's (UTM northings are
// 1e7 m, whose ulp is 2e-9 m), with room to spare.
double slack(const Eigen::Vector3d& p) { return 1e-9 + 1e-12 * (std::abs(p.x()) + std::abs(p.y())); }

// The box of tile (tx, ty), MapSet::box_of's arithmetic, for any column and
// row (a TileKey's int may not hold them far from the frame).
void tile_box(const map::MapSet& set, long tx, long ty, Eigen::Vector2d& min, Eigen::Vector2d& max) {
  min = set.index().frame.origin.head<2>() +
        Eigen::Vector2d(static_cast<double>(tx), static_cast<double>(ty)) * set.index().tile_edge;
  max = min + Eigen::Vector2d::Constant(set.index().tile_edge);
}

// The distances of points[i] for i in `which` (all in the box [from_min,
// from_max]) to the nearest face of the blocks that block(min, max) gives of
// the tiles [tx0, tx1] x [ty0, ty1] (the faces that meet each tile's box,
// moved by up to `shift`), lowering best[i] (the distance to some face
// already). Tiles are visited in square rings about the box's tile, a tile's
// block queried for the points it may hold a nearer face for, until a ring
// lies farther in XY than any point's distance still to beat: one block held
// at a time, and the minimum over the blocks is the whole mesh's distance.
template <class BlockFn>
void nearest_over_tiles(const map::MapSet& set, long tx0, long tx1, long ty0, long ty1,
                        const Eigen::Vector2d& from_min, const Eigen::Vector2d& from_max, double shift,
                        const std::vector<Eigen::Vector3d>& points, const std::vector<std::size_t>& which,
                        std::vector<double>& best, const Eigen::Vector3d& origin, BlockFn&& block) {
  if (which.empty() || tx0 > tx1 || ty0 > ty1) return;
  // The ring's centre: the tile of the box's middle, brought into the range.
  const double edge = set.index().tile_edge;
  const Eigen::Vector2d mid = 0.5 * (from_min + from_max) - set.index().frame.origin.head<2>();
  auto centre = [&](double v, long lo, long hi) {
    const double t = std::floor(v / edge);
    return std::isnan(t) ? lo : static_cast<long>(std::clamp(t, static_cast<double>(lo), static_cast<double>(hi)));
  };
  const long cx = centre(mid.x(), tx0, tx1), cy = centre(mid.y(), ty0, ty1);
  const long rings = std::max({cx - tx0, tx1 - cx, cy - ty0, ty1 - cy});
  Eigen::Vector2d min, max;
  // The XY gap from the box to a tile box, and its X (Y) part alone: no
  // greater than the gap of any tile of that column (row).
  auto gap_x = [&](double lo, double hi) { return std::max({lo - from_max.x(), 0.0, from_min.x() - hi}); };
  auto gap_y = [&](double lo, double hi) { return std::max({lo - from_max.y(), 0.0, from_min.y() - hi}); };
  auto visit = [&](long tx, long ty) {
    double worst = 0.0;
    for (const std::size_t i : which) worst = std::max(worst, best[i] + slack(points[i]));
    tile_box(set, tx, ty, min, max);
    const double gap = std::hypot(gap_x(min.x(), max.x()), gap_y(min.y(), max.y()));
    if (!(gap - shift < worst)) return;
    std::vector<std::size_t> near;
    for (const std::size_t i : which)
      if (xy_gap(points[i], min, max) - shift < best[i] + slack(points[i])) near.push_back(i);
    if (near.empty()) return;
    const io::TriangleMesh faces = block(min, max);
    if (!has_area(faces)) return;
    const SurfaceDistance distance(faces, origin);
    for (const std::size_t i : near) best[i] = std::min(best[i], distance.distance(points[i]));
  };
  for (long k = 0; k <= rings; ++k) {
    if (k > 0) {
      // Ring k and those past it lie in columns cx -+ k and beyond or rows
      // cy -+ k and beyond, whose gaps only grow outward.
      double worst = 0.0;
      for (const std::size_t i : which) worst = std::max(worst, best[i] + slack(points[i]));
      Eigen::Vector2d a, b, c, d;
      tile_box(set, cx - k, cy - k, a, b);
      tile_box(set, cx + k, cy + k, c, d);
      const double ring_gap = std::min({gap_x(a.x(), b.x()), gap_x(c.x(), d.x()), gap_y(a.y(), b.y()), gap_y(c.y(), d.y())});
      if (!(ring_gap - shift < worst)) break;
    }
    const long x0 = std::max(cx - k, tx0), x1 = std::min(cx + k, tx1);
    const long y0 = std::max(cy - k + 1, ty0), y1 = std::min(cy + k - 1, ty1);
    if (cy - k >= ty0)
      for (long tx = x0; tx <= x1; ++tx) visit(tx, cy - k);
    if (k > 0 && cy + k <= ty1)
      for (long tx = x0; tx <= x1; ++tx) visit(tx, cy + k);
    if (k > 0 && cx - k >= tx0)
      for (long ty = y0; ty <= y1; ++ty) visit(cx - k, ty);
    if (k > 0 && cx + k <= tx1)
      for (long ty = y0; ty <= y1; ++ty) visit(cx + k, ty);
  }
}

// The truth's samples as sample_surface(truth, options.samples) draws them,
// from a sweep of its faces, inside the area and the polygon (as
// detail::sample_truth keeps them).
void sample_truth(TruthBlocks& truth, const Area& area, const EvaluationOptions& options, std::mt19937_64& rng,
                  std::vector<Eigen::Vector3d>& samples, std::vector<Eigen::Vector3d>& normals) {
  std::vector<std::array<double, 3>> draws(options.samples);
  for (auto& d : draws) {
    d[0] = detail::canonical(rng) * truth.total;
    d[1] = std::sqrt(detail::canonical(rng));
    d[2] = detail::canonical(rng);
  }
  std::vector<std::size_t> order(draws.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return draws[a][0] < draws[b][0]; });
  std::vector<Eigen::Vector3d> all(draws.size()), all_normals(draws.size());
  std::size_t k = 0;
  double cumulative = 0.0;
  std::array<Eigen::Vector3d, 3> last;
  auto put = [&](std::size_t n, const std::array<Eigen::Vector3d, 3>& f) {
    all[n] = detail::point_in_triangle(f[0], f[1], f[2], draws[n][1], draws[n][2]);
    all_normals[n] = (f[1] - f[0]).cross(f[2] - f[0]).normalized();
  };
  truth.sweep([&](const io::TriangleMesh& part) {
    for (const auto& f : part.faces) {
      last = {part.vertices[f[0]], part.vertices[f[1]], part.vertices[f[2]]};
      cumulative += triangle_area(last[0], last[1], last[2]);
      for (; k < order.size() && draws[order[k]][0] < cumulative; ++k) put(order[k], last);
    }
  });
  for (; k < order.size(); ++k) put(order[k], last);
  samples.clear();
  normals.clear();
  for (std::size_t i = 0; i < all.size(); ++i)
    if (area.contains(all[i].x(), all[i].y()) && detail::in_polygon(options, all[i])) {
      samples.push_back(all[i]);
      normals.push_back(all_normals[i]);
    }
}

// SurfaceDistance(truth).distances(points), tile by tile: each tile's points
// against the truth's faces that come within a margin of the tile, measured
// about the whole truth's first vertex, so that a distance is the whole
// truth's wherever no face outside can be nearer. The margin starts at 1 m
// and doubles for the points it does not decide, up to the tile's edge; the
// points still left (farther from the truth than that) are measured against
// the truth's tiles in rings about theirs (nearest_over_tiles): the same distance,
// with no more than a tile's faces held.
constexpr double kTruthMargin = 1.0;  // metres

std::vector<double> distances_to_truth(const SitePoints& site, const map::MapSet& set, TruthBlocks& truth,
                                       const std::vector<Eigen::Vector3d>& points) {
  std::vector<double> out(points.size(), std::nan(""));
  std::map<std::pair<long, long>, std::vector<std::size_t>> points_of;  // (row, column) of tiles
  for (std::size_t i = 0; i < points.size(); ++i)
    points_of[{site.tile_y(points[i].y()), site.tile_x(points[i].x())}].push_back(i);
  const double limit = std::max(kTruthMargin, set.index().tile_edge);
  std::vector<double> best(points.size(), std::numeric_limits<double>::infinity());
  // The tiles over the truth.
  const long tx0 = site.tile_x(truth.bounds.min.x()), tx1 = site.tile_x(truth.bounds.max.x());
  const long ty0 = site.tile_y(truth.bounds.min.y()), ty1 = site.tile_y(truth.bounds.max.y());
  for (const auto& [tile, indices] : points_of) {
    Eigen::Vector2d min, max;
    tile_box(set, tile.second, tile.first, min, max);
    std::vector<std::size_t> pending = indices;
    for (double margin = kTruthMargin; !pending.empty(); margin *= 2.0) {
      const io::TriangleMesh part = truth.block(min.array() - margin, max.array() + margin);
      std::vector<std::size_t> farther;
      if (!has_area(part)) {
        farther = pending;
      } else {
        const SurfaceDistance distance(part, truth.origin);
        for (const std::size_t i : pending) {
          const Eigen::Vector3d& p = points[i];
          // A face left out lies wholly outside the tile grown by the margin.
          const double clearance =
              margin - slack(p) + std::min({p.x() - min.x(), max.x() - p.x(), p.y() - min.y(), max.y() - p.y()});
          const double d = distance.distance(p);
          best[i] = std::min(best[i], d);
          if (d < clearance)
            out[i] = d;
          else
            farther.push_back(i);
        }
      }
      pending.swap(farther);
      if (!pending.empty() && margin >= limit) {
        // Farther from the truth than that: the truth's tiles, in rings about this one.
        nearest_over_tiles(set, tx0, tx1, ty0, ty1, min, max, 0.0, points, pending, best, truth.origin,
                           [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return truth.block(a, b); });
        for (const std::size_t i : pending) out[i] = best[i];
        break;
      }
    }
  }
  return out;
}

}  // namespace

namespace {

EvaluationResult evaluate_blocks(const map::MapSet& set, metrics::TopSurface top, double occupied_probability,
                                 TruthBlocks& truth, const EvaluationOptions& options, const std::string& mesh_out,
                                 const ProgressFn& progress) {
  const Area area = options.area ? *options.area : truth.bounds;
  validate_area(area);
  const double spacing = set.index().resolution;
  EvaluationResult result;
  result.method = "heightfield";
  result.reconstruction.spacing = spacing;
  const NearBox box = near_box(truth.z_lo, truth.z_hi, area);
  SitePoints site(set, options.area, top, occupied_probability, box);

  // The window grids, addressable, and their bands (the windows centred in a
  // row of tiles) no larger than options.max_windows: refused before any work.
  const std::size_t sizes = options.window_sizes.size();
  std::vector<WindowRange> window_grids;
  double largest = 0.0;
  for (std::size_t k = 0; k < sizes; ++k) {
    window_grids.push_back(window_grid(area, options.window_sizes[k], kAddressableWindows));
    largest = std::max(largest, options.window_sizes[k]);
  }
  // The rows of windows of size k centred in tile row ty.
  auto band_rows = [&](std::size_t k, long ty) {
    const double size = options.window_sizes[k];
    auto cy = [&](long r) { return site.tile_y(area.min.y() + (static_cast<double>(r) + 0.5) * size); };
    const long rows = static_cast<long>(window_grids[k].r1);
    return std::make_pair(static_cast<std::size_t>(first_reaching(rows, ty, cy)),
                          static_cast<std::size_t>(first_reaching(rows, ty + 1, cy)));
  };
  // options.max_windows applies to a band (below), not the site.
  for (std::size_t k = 0; k < sizes; ++k)
    for (long ty = site.tile_y(area.min.y()); ty <= site.tile_y(area.max.y()); ++ty) {
      const auto [r0, r1] = band_rows(k, ty);
      const double windows = static_cast<double>(window_grids[k].c1) * static_cast<double>(r1 - r0);
      if (windows > static_cast<double>(options.max_windows))
        throw Error("windows of " + human_number(options.window_sizes[k]) + " m centred in a row of tiles of " +
                    human_number(set.index().tile_edge) + " m across an area " + human_number(area.width()) +
                    " m wide would be more than " + count_text(options.max_windows) + " windows");
    }

  // The site's extent, counts and far points, a tile at a time.
  auto start = std::chrono::steady_clock::now();
  std::size_t near_count = 0;
  std::optional<Eigen::Vector3d> first_far;
  // Where a point comes in the one map's order (surface_points): the
  // sub-voxel top's columns row by row, the voxel top's voxels in the
  // octree's leaf order (the Morton code of the voxel's key).
  const Eigen::Vector3d& frame_origin = set.index().frame.origin;
  auto rank = [&](const Eigen::Vector3d& p) {
    std::uint64_t key[3];
    for (int a = 0; a < 3; ++a)
      key[a] = static_cast<std::uint64_t>(std::llround((p[a] - frame_origin[a]) / spacing - 0.5) + 32768) & 0xFFFFu;
    if (top == metrics::TopSurface::subvoxel) return (key[1] << 16) | key[0];
    std::uint64_t code = 0;
    for (int bit = 15; bit >= 0; --bit)
      code = (code << 3) | (((key[2] >> bit) & 1u) << 2) | (((key[1] >> bit) & 1u) << 1) | ((key[0] >> bit) & 1u);
    return code;
  };
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  double z_lo = std::numeric_limits<double>::infinity(), z_hi = -z_lo;
  std::vector<Eigen::Vector3d> few;  // the first near points, for the one map's refusal of too few
  {
    std::size_t done = 0;
    for (const auto key : site.present()) {
      report_progress(progress, "reading tiles", done++, site.present().size());
      const auto points = site.all(key);
      result.input_points += points.size();
      for (const auto& p : points) {
        if (box.excludes(p)) {
          ++result.far_points;
          if (!first_far || rank(p) < rank(*first_far)) first_far = p;
          continue;
        }
        if (!p.allFinite()) throw StageError("reconstruction", "a point has a non-finite coordinate");
        ++near_count;
        if (few.size() < 3) few.push_back(p);
        lo = lo.cwiseMin(p.head<2>());
        hi = hi.cwiseMax(p.head<2>());
        z_lo = std::min(z_lo, p.z());
        z_hi = std::max(z_hi, p.z());
      }
    }
  }
  if (first_far) detail::warn_far_points(result.far_points, result.input_points, box, *first_far);
  if (near_count < 3) validate_points(few, "reconstruction", 3, PointSpread::coplanar, 0.0);
  const double cell = options.reconstruction.cell > 0.0 ? options.reconstruction.cell : spacing;
  if (!(cell > 0.0) || !std::isfinite(cell)) throw UsageError("the height-field cell must be a positive length");
  // A tile's block, not the site, is held: the one map's limit of 2^28 cells
  // applies to a tile, and the site's grid must be addressable at all.
  const double tile_cells = std::ceil(set.index().tile_edge / cell) + 1.0;
  const double site_x = std::floor((hi.x() - lo.x()) / cell + 0.5) + 1.0;
  const double site_y = std::floor((hi.y() - lo.y()) / cell + 0.5) + 1.0;
  if (tile_cells * tile_cells > static_cast<double>(std::size_t{1} << 28) || !(site_x < 2147483647.0) ||
      !(site_y < 2147483647.0))
    throw UsageError("heightfield: cells of " + std::to_string(cell) + " m are too many for a tile of " +
                     std::to_string(set.index().tile_edge) + " m; use a larger --cell");
  const HeightfieldGrid grid = detail::heightfield_grid(lo, hi, cell);
  TiledEvaluation tiles(site, grid, area, options);
  {
    std::size_t faces = 0;
    tiles.sweep(false, [&](const Face&, long) { ++faces; });
    if (faces == 0)
      throw Error("heightfield: no two neighbouring cells of " + std::to_string(cell) +
                  " m hold points; the points are too sparse for this cell");
  }
  result.times.reconstruct_s = seconds_since(start);

  // The truth's samples, as measure() draws them.
  start = std::chrono::steady_clock::now();
  std::mt19937_64 rng(options.seed);
  report_progress(progress, "sampling the ground truth", 0, 1);
  std::vector<Eigen::Vector3d> truth_samples, truth_normals;
  sample_truth(truth, area, options, rng, truth_samples, truth_normals);
  // Tile keys over the area: the tiles that hold its windows and samples.
  const long ax0 = site.tile_x(area.min.x()), ax1 = site.tile_x(area.max.x());
  const long ay0 = site.tile_y(area.min.y()), ay1 = site.tile_y(area.max.y());
  Eigen::Vector2d tile_min, tile_max;
  auto tile_box = [&](long tx, long ty) {
    set.box_of(map::TileKey{static_cast<int>(tx), static_cast<int>(ty)}, tile_min, tile_max);
  };
  if (options.observed_only) {
    // A sample is observed where a point lies in its cell of the spacing or
    // the next: the points within two cells of its tile decide.
    std::vector<char> keep(truth_samples.size(), 0);
    std::map<std::pair<long, long>, std::vector<std::size_t>> samples_of;
    for (std::size_t i = 0; i < truth_samples.size(); ++i)
      samples_of[{site.tile_y(truth_samples[i].y()), site.tile_x(truth_samples[i].x())}].push_back(i);
    for (const auto& [tile, indices] : samples_of) {
      tile_box(tile.second, tile.first);
      const double g = 2.5 * spacing;
      const detail::ObservedCells observed(site.in_box(tile_min.array() - g, tile_max.array() + g), area.min, spacing);
      for (const std::size_t i : indices) keep[i] = observed.contains(truth_samples[i]);
    }
    std::size_t kept = 0;
    for (std::size_t i = 0; i < truth_samples.size(); ++i)
      if (keep[i]) {
        truth_samples[kept] = truth_samples[i];
        truth_normals[kept] = truth_normals[i];
        ++kept;
      }
    truth_samples.resize(kept);
    truth_normals.resize(kept);
  }
  detail::require_truth_samples(truth_samples.size(), options);
  const double sampling_s = seconds_since(start);

  start = std::chrono::steady_clock::now();
  if (options.icp) {
    report_progress(progress, "icp", 0, 1);
    double total = 0.0;
    tiles.sweep(false, [&](const Face& f, long) { total += triangle_area(f.v[0], f.v[1], f.v[2]); });
    const auto draws = draw(rng, std::min(options.samples, options.icp_options.max_points));
    std::vector<Eigen::Vector3d> source;
    for (const auto& p : tiles.samples(false, draws, total))
      if (area.contains(p.x(), p.y()) && detail::in_polygon(options, p)) source.push_back(p);
    const IcpResult icp = align_icp(source, truth_samples, options.icp_options, truth_normals);
    // How far the transform moves any point of the site: a rigid motion's
    // displacement is largest at a corner of a box, here the grid's points'
    // box (its last column and row lie up to half a cell past the points).
    double shift = 0.0;
    const double x_lo = grid.x(0), x_hi = grid.x(grid.nx - 1), y_lo = grid.y(0), y_hi = grid.y(grid.ny - 1);
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner((c & 1) ? std::max(hi.x(), x_hi) : std::min(lo.x(), x_lo),
                                   (c & 2) ? std::max(hi.y(), y_hi) : std::min(lo.y(), y_lo), (c & 4) ? z_hi : z_lo);
      shift = std::max(shift, ((icp.transform * corner) - corner).head<2>().norm());
    }
    // (With room for the rounding of coordinates as large as the grid's.)
    const double magnitude = std::max({std::abs(x_lo), std::abs(x_hi), std::abs(y_lo), std::abs(y_hi)});
    tiles.set_transform(icp.transform, shift * (1.0 + 1e-9) + 1e-9 + 1e-12 * magnitude);
    result.icp = icp;
  }
  result.times.icp_s = seconds_since(start);

  // The evaluated mesh's counts and areas, in its order.
  start = std::chrono::steady_clock::now();
  report_progress(progress, "distances", 0, 2);
  double moved_area = 0.0, final_area = 0.0;
  VertexNumbers numbers(grid.nx);
  Eigen::Vector3d first_vertex = Eigen::Vector3d::Zero();  // SurfaceDistance's origin for the whole mesh
  tiles.sweep(true, [&](const Face& f, long row) {
    if (result.recon_faces == 0) first_vertex = f.v[0];
    final_area += triangle_area(f.v[0], f.v[1], f.v[2]);
    ++result.recon_faces;
    numbers.number(f, row, [](const Eigen::Vector3d&) {});
  }, &moved_area);
  result.recon_vertices = numbers.count();
  result.recon_area_m2 = final_area;
  if (!options.whole_mesh) {
    if (result.recon_faces == 0)
      throw StageError("reconstruction", "no part of the reconstruction lies inside the area");
    result.outside_area_m2 = std::max(0.0, moved_area - final_area);
  }
  auto estimate_samples = tiles.samples(true, draw(rng, options.samples), final_area);
  if (options.polygon)
    estimate_samples.erase(std::remove_if(estimate_samples.begin(), estimate_samples.end(),
                                          [&](const Eigen::Vector3d& p) { return !detail::in_polygon(options, p); }),
                           estimate_samples.end());
  const std::vector<double> to_truth = distances_to_truth(site, set, truth, estimate_samples);
  report_progress(progress, "distances", 1, 2);

  // Tile by tile: the windows centred in the tile, and the distances of the
  // truth's samples in it. The windows centred in a row of tiles are whole
  // rows of the window grid, across the site: a band of it, held until the
  // row's tiles are done and then tallied row-major, so that the bands in
  // turn tally the whole grid in the one map's order, and no more than a
  // band of windows is held.
  std::vector<double> from_truth(truth_samples.size(), std::nan(""));
  // A band's windows as the tally reads them (and whole, with keep_windows),
  // and the tally of the bands so far.
  struct BandWindow {
    WindowScore estimate, truth;
    bool inside = true;  // in the polygon
  };
  std::vector<std::vector<BandWindow>> band(sizes);
  std::vector<std::vector<WindowPair>> band_pairs(sizes), kept(sizes);
  // With a window sink: the first size's pairs handed on band by band, the
  // others' spilled until the first's are done.
  std::vector<std::unique_ptr<WindowSpill>> spills(sizes);
  for (auto& spill : spills) spill = std::make_unique<WindowSpill>();
  std::vector<std::pair<std::size_t, std::size_t>> rows_of_band(sizes);
  std::vector<RugosityTally> tallies(sizes, RugosityTally(options.min_coverage));
  // A truth sample's block grows to this margin at most; the samples it
  // leaves (no reconstruction within about a tile) are measured below.
  const double grow_limit = std::max(0.5 * largest + tiles.shift() + 2.0 * cell, set.index().tile_edge);
  std::vector<double> best(truth_samples.size(), std::numeric_limits<double>::infinity());
  std::map<std::pair<long, long>, std::vector<std::size_t>> samples_of;
  for (std::size_t i = 0; i < truth_samples.size(); ++i)
    samples_of[{site.tile_y(truth_samples[i].y()), site.tile_x(truth_samples[i].x())}].push_back(i);
  auto whole = [&](const TiledEvaluation::Block& b) {
    return b.i0 == 0 && b.j0 == 0 && b.i1 == grid.nx - 1 && b.j1 == grid.ny - 1;
  };
  double rugosity_s = 0.0;
  const std::size_t tile_count = static_cast<std::size_t>((ax1 - ax0 + 1) * (ay1 - ay0 + 1));
  std::size_t done = 0;
  for (long ty = ay0; ty <= ay1; ++ty) {
    for (std::size_t k = 0; k < sizes; ++k) {
      rows_of_band[k] = band_rows(k, ty);
      const std::size_t n = window_grids[k].c1 * (rows_of_band[k].second - rows_of_band[k].first);
      band[k].assign(n, BandWindow{});
      if (options.keep_windows) band_pairs[k].assign(n, WindowPair{});
    }
    for (long tx = ax0; tx <= ax1; ++tx) {
      report_progress(progress, "tiles", done++, tile_count);
      tile_box(tx, ty);
      const auto block_start = std::chrono::steady_clock::now();
      double grow = 0.5 * largest + tiles.shift() + 2.0 * cell;
      auto b = tiles.block(tile_min, tile_max, grow);
      for (std::size_t k = 0; k < sizes; ++k) {
        const double size = options.window_sizes[k];
        const WindowRange& all = window_grids[k];
        auto cx = [&](long c) { return site.tile_x(area.min.x() + (static_cast<double>(c) + 0.5) * size); };
        WindowRange range;
        range.c0 = static_cast<std::size_t>(first_reaching(static_cast<long>(all.c1), tx, cx));
        range.c1 = static_cast<std::size_t>(first_reaching(static_cast<long>(all.c1), tx + 1, cx));
        range.r0 = rows_of_band[k].first;
        range.r1 = rows_of_band[k].second;
        if (range.c1 <= range.c0 || range.r1 <= range.r0) continue;
        const auto windows = window_rugosity(b.mesh, area, size, range);
        // The truth's windows from its faces that meet them.
        const Eigen::Vector2d pad = Eigen::Vector2d::Constant(1e-6 + 1e-12 * area.min.cwiseAbs().sum());
        const Eigen::Vector2d w_min = area.min + size * Eigen::Vector2d(static_cast<double>(range.c0), static_cast<double>(range.r0));
        const Eigen::Vector2d w_max = area.min + size * Eigen::Vector2d(static_cast<double>(range.c1), static_cast<double>(range.r1));
        const auto truth_windows = window_rugosity(truth.block(w_min - pad, w_max + pad), area, size, range);
        std::size_t w = 0;
        for (std::size_t r = range.r0; r < range.r1; ++r)
          for (std::size_t c = range.c0; c < range.c1; ++c, ++w) {
            const std::size_t i = (r - range.r0) * all.c1 + c;
            band[k][i] = {windows[w], truth_windows[w], !options.polygon || window_inside(*options.polygon, windows[w])};
            if (options.keep_windows) band_pairs[k][i] = {windows[w], truth_windows[w]};
          }
      }
      rugosity_s += seconds_since(block_start);
      auto it = samples_of.find({ty, tx});
      if (it == samples_of.end()) continue;
      std::vector<std::size_t> pending = it->second;
      while (!pending.empty()) {
        std::vector<std::size_t> farther;
        double needed = 0.0;
        std::optional<SurfaceDistance> distance;
        if (!b.mesh.faces.empty()) distance.emplace(b.mesh, first_vertex);
        for (const std::size_t i : pending) {
          const Eigen::Vector3d& p = truth_samples[i];
          const double d = distance ? distance->distance(p) : std::numeric_limits<double>::infinity();
          best[i] = std::min(best[i], d);
          if (d < tiles.clearance(b, p) - slack(p) || whole(b)) {
            from_truth[i] = d;
          } else {
            farther.push_back(i);
            needed = std::max(needed, d);
          }
        }
        if (farther.empty()) break;
        if (grow >= grow_limit) {
          // No reconstruction within about a tile: the tiles, in rings about this one.
          nearest_over_tiles(set, site.tile_x(grid.x(0)), site.tile_x(grid.x(grid.nx - 1)),
                             site.tile_y(grid.y(0)), site.tile_y(grid.y(grid.ny - 1)), tile_min, tile_max,
                             tiles.shift(), truth_samples, farther, best, first_vertex,
                             [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return tiles.block(a, b, 0.0).mesh; });
          for (const std::size_t i : farther) from_truth[i] = best[i];
          break;
        }
        // Faces outside the block may be nearer: grow it past the distance found.
        const double next = std::isfinite(needed) ? needed + tiles.shift() + 2.0 * cell : 2.0 * grow + tile_max.x() - tile_min.x();
        grow = std::min(grow_limit, std::max(next, 2.0 * grow));
        b = tiles.block(tile_min, tile_max, grow);
        pending = farther;
      }
    }
    // The row's band, tallied.
    const auto band_start = std::chrono::steady_clock::now();
    for (std::size_t k = 0; k < sizes; ++k)
      for (std::size_t i = 0; i < band[k].size(); ++i) {
        if (!band[k][i].inside) continue;
        tallies[k].add(band[k][i].estimate, band[k][i].truth);
        if (!options.keep_windows) continue;
        if (!options.window_sink)
          kept[k].push_back(band_pairs[k][i]);
        else if (k == 0)
          options.window_sink(band_pairs[k][i]);
        else
          spills[k]->put(band_pairs[k][i]);
      }
    rugosity_s += seconds_since(band_start);
  }
  report_progress(progress, "distances", 2, 2);
  detail::put_distances(result, options, estimate_samples, to_truth, truth_samples, from_truth);
  result.times.distance_s = sampling_s + seconds_since(start) - rugosity_s;

  start = std::chrono::steady_clock::now();
  for (std::size_t k = 0; k < sizes; ++k) {
    result.rugosity.push_back(tallies[k].result(options.window_sizes[k]));
    // The windows kept, or handed on, size by size as put_rugosity does.
    if (options.window_sink) spills[k]->replay(options.window_sink);
    spills[k].reset();
    if (result.windows.empty())
      result.windows.swap(kept[k]);
    else
      result.windows.insert(result.windows.end(), kept[k].begin(), kept[k].end());
    std::vector<WindowPair>().swap(kept[k]);
  }
  result.times.rugosity_s = rugosity_s + seconds_since(start);

  if (!mesh_out.empty()) {
    // Vertices in the order faces first use them, then the faces.
    io::PlyStreamWriter ply(mesh_out, result.recon_vertices, result.recon_faces);
    {
      VertexNumbers write(grid.nx);
      tiles.sweep(true, [&](const Face& f, long row) {
        write.number(f, row, [&](const Eigen::Vector3d& v) { ply.add_vertex(v.x(), v.y(), v.z()); });
      });
    }
    VertexNumbers faces(grid.nx);
    tiles.sweep(true, [&](const Face& f, long row) {
      const auto n = faces.number(f, row, [](const Eigen::Vector3d&) {});
      ply.add_face(static_cast<std::int64_t>(n[0]), static_cast<std::int64_t>(n[1]), static_cast<std::int64_t>(n[2]));
    });
    ply.commit();
  }
  return result;
}

void check_tile_local(const EvaluationOptions& options) {
  if (!tile_local(options))
    throw UsageError("a map set is evaluated tile by tile with the heightfield reconstruction only");
  detail::validate_options(options);
}

}  // namespace

EvaluationResult evaluate_map_set(const map::MapSet& set, metrics::TopSurface top, double occupied_probability,
                                  const io::TriangleMesh& truth, const EvaluationOptions& options,
                                  const std::string& mesh_out, const ProgressFn& progress) {
  check_tile_local(options);
  MeshTruth blocks(truth, set.index().tile_edge);
  return evaluate_blocks(set, top, occupied_probability, blocks, options, mesh_out, progress);
}

EvaluationResult evaluate_map_set(const map::MapSet& set, metrics::TopSurface top, double occupied_probability,
                                  terrain::DemTruth& truth, const EvaluationOptions& options,
                                  const std::string& mesh_out, const ProgressFn& progress) {
  check_tile_local(options);
  DemBlocks blocks(truth);
  return evaluate_blocks(set, top, occupied_probability, blocks, options, mesh_out, progress);
}

}  // namespace auvsurvey::eval
