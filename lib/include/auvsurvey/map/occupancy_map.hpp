#pragma once
// The occupancy map every tool reads and writes. It owns an octomap::OcTree
// today; planners and map products reach the map only through this type, so
// that a faster storage (a hashed block grid) can replace the octree later.
//
// Frames. OctoMap addresses only +-(resolution x 2^15) around its origin
// (+-1.6 km at 0.05 m), so georeferenced data (UTM eastings of hundreds of km)
// lives in the octree in a local frame: world = local + frame.origin. Every
// method here takes and returns world coordinates; the offset is stored in the
// map file (as a header comment stock OctoMap tools skip, and in a sidecar,
// see frame_sidecar_path) and applied to every output, so users get grids,
// paths and meshes back in their own coordinates.

#include <octomap/OcTree.h>

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/map/coverage.hpp"

namespace auvsurvey::map {

// The inverse sensor model of one sensor: how much a hit and a pass-through
// move a voxel's belief, and where rays stop. Clamping bounds the belief so
// the map stays able to change (OctoMap's defaults 0.1192 / 0.971).
struct SensorModel {
  double p_hit = 0.7;
  double p_miss = 0.4;
  double max_range = -1.0;  // metres; <= 0: rays of any length
  double clamp_min = 0.1192;
  double clamp_max = 0.971;
  // Its hits are camera evidence: they mark their columns in the map's
  // camera-coverage record (map/coverage.hpp), which makes "observed".
  bool camera_evidence = false;

  // Throws UsageError naming the bad parameter.
  void validate() const;
  // Stereo camera: OctoMap's defaults, rays to 10 m, camera evidence.
  static SensorModel camera();
  // Multibeam sonar: weaker evidence (0.6 / 0.45), rays to 200 m. Its
  // footprint (about 0.5 m at 10 m altitude) is far coarser than the camera's.
  static SensorModel sonar();
};

struct MapFrame {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // world = local + origin
  std::string crs;                                   // e.g. "EPSG:32758"; empty when unknown
};

// Labels from probability: occupied above `occupied`, free below `free`,
// uncertain between (the paper's "known"), unknown where never observed.
enum class Label { unknown, free, uncertain, occupied };
struct LabelThresholds {
  double occupied = 0.5;
  double free = 0.35;
};
const char* label_name(Label label);

struct Leaf {
  Eigen::Vector3d center;  // world
  double size = 0.0;       // edge length, metres (a multiple of the resolution once pruned)
  float log_odds = 0.0f;
  double probability = 0.5;
  unsigned depth = 16;
};

// What a ray straight down meets in each finest column of an XY box: the
// first occupied voxel from above (the engine's occupancy test, as ray
// casting uses it). Row-major like ColumnGrid; NaN where a column has none.
struct TopSurface {
  double x0 = 0.0, y0 = 0.0, resolution = 0.0;
  std::size_t nx = 0, ny = 0;
  std::vector<float> probability;  // of that voxel
  std::vector<float> z;            // its centre, world
};

// One XY column of the finest resolution.
struct ColumnSummary {
  double max_probability = 0.5;    // over the known voxels of the column; 0.5 when none
  double top_occupied_z = std::numeric_limits<double>::quiet_NaN();  // highest occupied voxel centre
  // Mean height of the hits recorded inside that voxel and the voxels just
  // above and below it (SurfaceHeights, map/coverage.hpp); NaN where the map
  // recorded none there.
  double top_hit_z = std::numeric_limits<double>::quiet_NaN();
  std::size_t known_voxels = 0;
  std::size_t occupied_voxels = 0;
};

// Columns on the map's own XY lattice, row-major from (x0, y0), cell centres
// at x0 + i * resolution, y0 + j * resolution.
struct ColumnGrid {
  double x0 = 0.0, y0 = 0.0, resolution = 0.0;
  std::size_t nx = 0, ny = 0;
  std::vector<ColumnSummary> cells;
  const ColumnSummary& at(std::size_t i, std::size_t j) const { return cells[j * nx + i]; }
};

enum class MapFormat { bt, ot };

// Per-point evidence, for sensors whose confidence varies within a scan (a
// stereo camera's depth error grows with range): the probability a hit at
// the point and a pass-through on its ray stand for, instead of the model's
// constant p_hit and p_miss (clamping and max range still come from the
// model). A voxel met by several rays of one scan takes the strongest
// evidence: the largest hit log-odds, else the most negative pass-through.
struct PointEvidence {
  double p_hit = 0.7;
  double p_miss = 0.4;
};

// An 8 x 8 x 8 cube of the finest voxels (world box), the unit in which the
// map reports what changed.
struct Brick {
  std::uint64_t id = 0;  // stable for the map's lattice
  Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Zero();
  std::uint64_t hash = 0;  // occupied_bricks(): a fingerprint of its occupied voxels and their log-odds
  // occupied_bricks(): the bottom of its lowest occupied voxel; else NaN
  double lowest_z = std::numeric_limits<double>::quiet_NaN();
};

// The first occupied voxel a ray meets.
struct RayHit {
  Eigen::Vector3d center;  // world
  double probability = 0.5;
};

// A box of the octree's XY key columns, half-open: kx in [x0, x1), ky in
// [y0, y1) (keys run 0..65535; 65536 closes the last column). Map sets
// (map/map_set.hpp) cut maps into tiles with it.
struct ColumnBox {
  std::uint32_t x0 = 0, y0 = 0, x1 = 65536, y1 = 65536;
  bool contains(std::uint32_t kx, std::uint32_t ky) const { return kx >= x0 && kx < x1 && ky >= y0 && ky < y1; }
  bool empty() const { return x1 <= x0 || y1 <= y0; }
};

namespace detail {
struct Engine;
}

class OccupancyMap {
 public:
  explicit OccupancyMap(double resolution, MapFrame frame = {});
  OccupancyMap(OccupancyMap&&) noexcept;
  OccupancyMap& operator=(OccupancyMap&&) noexcept;
  ~OccupancyMap();

  // Reads .bt or .ot, told apart by content ("-": stdin). Every header field
  // and the tree structure are checked before OctoMap sees the data.
  static OccupancyMap read(const std::string& path);
  // Writes the format the name ends in (.bt or .ot); for "-" (stdout) the
  // given format. .bt keeps only the maximum-likelihood tree (free/occupied),
  // .ot keeps the probabilities. Atomic: the old file survives any failure.
  void write(const std::string& path, std::optional<MapFormat> format = std::nullopt) const;

  double resolution() const;
  const MapFrame& frame() const { return frame_; }
  // Half the edge of the addressable cube around frame().origin, metres.
  double addressable_half_extent() const;
  bool addressable(const Eigen::Vector3d& world) const;

  // Casts a ray from `sensor_origin` to every point (world coordinates), with
  // OctoMap's update: each voxel at most once per scan, hits win over misses.
  // Throws Error when a point or the origin lies outside the addressable cube.
  // A model with `camera_evidence` set also records the scan's hit columns as camera
  // coverage.
  void insert_scan(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& sensor_origin,
                   const SensorModel& model);
  // The same with one PointEvidence a point (UsageError when the sizes
  // differ or a probability is out of range: 0.5 < p_hit < 1, 0 < p_miss < 0.5).
  void insert_scan(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& sensor_origin,
                   const SensorModel& model, const std::vector<PointEvidence>& evidence);

  // Forgets what the map knew of the voxels holding these points: a known
  // voxel goes back to even odds (log-odds 0, no evidence either way), an
  // unknown one stays unknown, and the sub-voxel heights recorded in either
  // are dropped (SurfaceHeights). A change, for version() and changed_since.
  // Points outside the addressable cube are skipped.
  void forget(const std::vector<Eigen::Vector3d>& points);

  // Counts insertions: 0 for a new or freshly read map, one more after each
  // insert_scan. With changed_since, a cache of anything derived from the map
  // (information gain) recomputes only where the map changed.
  std::uint64_t version() const;
  // The bricks that insertions touched after `version` (in id order); every
  // voxel whose log-odds changed lies in one of them. A consumer keeps its
  // place with a ChangeCursor (below).
  std::vector<Brick> changed_since(std::uint64_t version) const;
  // The brick holding a world point; its box.
  Brick brick_at(const Eigen::Vector3d& world) const;
  Brick brick(std::uint64_t id) const;
  // Every brick holding an occupied voxel, in id order, with its fingerprint:
  // what ray casting sees. Comparing two lists tells where a map changed for
  // anything that depends only on occupied voxels (information gain), also
  // across processes.
  std::vector<Brick> occupied_bricks() const;

  // nullopt where the map knows nothing.
  std::optional<double> probability(const Eigen::Vector3d& world) const;
  Label label(const Eigen::Vector3d& world, const LabelThresholds& thresholds = {}) const;

  // The first occupied voxel along the ray within max_range (world centre of
  // the voxel), or nullopt. Unknown voxels are passed through.
  std::optional<Eigen::Vector3d> cast_ray(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                          double max_range) const;
  // The same voxel as cast_ray, with its probability, from the engine's index
  // of occupied bricks (built once per version, shared between threads)
  // rather than a tree search a step.
  std::optional<RayHit> first_occupied(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                       double max_range) const;
  // first_occupied for many rays from one origin: the probability for each
  // direction, NaN where the ray meets nothing. Safe to call from many threads.
  void first_occupied_probabilities(const Eigen::Vector3d& origin, const std::vector<Eigen::Vector3d>& directions,
                                    double max_range, std::vector<double>& probabilities) const;

  void for_each_leaf(const std::function<void(const Leaf&)>& visit) const;
  std::size_t leaf_count() const;
  bool empty() const;
  // World bounding box of the known space; zero-size when the map is empty.
  void bounds(Eigen::Vector3d& min, Eigen::Vector3d& max) const;

  // The top surface over the XY box, from the engine's index of occupied
  // bricks: milliseconds for a whole site. Throws Error past max_cells.
  TopSurface top_surface(const Eigen::Vector2d& min, const Eigen::Vector2d& max,
                         std::size_t max_cells = std::size_t{1} << 28) const;

  // Column summaries on the map's lattice over the XY box (world metres).
  // Throws Error when the box would hold more than max_cells columns.
  ColumnGrid columns(const Eigen::Vector2d& min, const Eigen::Vector2d& max,
                     std::size_t max_cells = std::size_t{1} << 28) const;

  // Provenance (map/coverage.hpp): how many camera scans hit the column that
  // holds world (x, y); 0 where only other sensors, or nothing, saw it.
  std::uint32_t camera_hits(double x, double y) const;
  const CameraCoverage& camera_coverage() const { return coverage_; }
  // Where inside their voxels the hits fell (map/coverage.hpp).
  const SurfaceHeights& surface_heights() const { return heights_; }

  // For code that must talk to OctoMap directly (conformance tests, ray
  // casting engines). Coordinates inside are local: world - frame().origin.
  const octomap::OcTree& octree() const {
    sync();
    return *tree_;
  }

  // A new map holding what `parts` know in the columns of `box`: their
  // voxels with their log-odds and tree structure (a pruned leaf that
  // crosses the box's edge is split there), their camera coverage and
  // surface heights. The parts share one resolution and frame (Error
  // otherwise) and know disjoint voxels inside the box (Error where two
  // know one). One part cuts a tile out of a map; several put tiles, or a
  // tile and the margins of its neighbours, into one map (map/map_set.hpp).
  static OccupancyMap assemble(const std::vector<const OccupancyMap*>& parts, const ColumnBox& box);

 private:
  // Writes pending insertions into the tree; every reader calls it first.
  void sync() const;
  void insert_keys(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& sensor_origin,
                   const SensorModel& model, const std::vector<PointEvidence>* evidence);

  MapFrame frame_;
  std::unique_ptr<octomap::OcTree> tree_;
  CameraCoverage coverage_;
  SurfaceHeights heights_;
  // Every scan's hits into heights_, a camera's also into coverage_.
  void record_hits(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& sensor_origin, double max_range,
                   bool camera);
  std::unique_ptr<detail::Engine> engine_;
  friend OccupancyMap read_map_bytes(const std::string& bytes, const std::string& name);
  friend class ChangeCursor;
};

// The one way to learn what changed in a map: a cursor is a consumer's place
// in one map's changes (the scorer's tiles, the planner's gains and 2D maps
// each keep one). It follows a map, not an address: a map moved into another
// object goes on where it was, and a map read, made or assembled anew is
// another map.
//
//   map::ChangeCursor cursor;
//   cursor.changes(map);                 // nullopt: everything is new to it
//   map.insert_scan(...);
//   for (const map::Brick& b : *cursor.changes(map)) ...  // the scan's bricks
class ChangeCursor {
 public:
  // The bricks the map changed since the last call (changed_since, in id
  // order; empty when nothing changed), and the cursor moved to now.
  // nullopt on the first call and for another map than the last call's:
  // the caller takes everything as changed.
  std::optional<std::vector<Brick>> changes(const OccupancyMap& map);
  // Forgets the map: the next call answers nullopt.
  void reset() { serial_ = 0; }

 private:
  std::uint64_t serial_ = 0;  // the map's (never 0)
  std::uint64_t version_ = 0;
};

// The frame's sidecar beside a map file: the name with its extension
// replaced by .frame (utm.ot and utm.bt share utm.frame, so the frame survives
// `convert_octree utm.ot utm.bt`). read() uses it when the map has no frame
// header comment, and warns when there is neither; write() writes it (or
// removes a stale one when the frame is the default: origin 0, no CRS).
std::string frame_sidecar_path(const std::string& map_path);

// Parses map bytes (the content of a .bt or .ot file); `name` is used in messages.
OccupancyMap read_map_bytes(const std::string& bytes, const std::string& name);

// The map format an output name asks for; "-" and a device or FIFO give `fallback`.
MapFormat map_format_for(const std::string& path, MapFormat fallback = MapFormat::ot);

// The frame origin for a new map: zero when the first data already fit the
// addressable cube comfortably (synthetic terrain around 0), else their
// centroid rounded to 100 m, so georeferenced data keep full precision.
Eigen::Vector3d choose_frame_origin(const std::vector<Eigen::Vector3d>& points,
                                    const Eigen::Vector3d& sensor_origin, double resolution);

}  // namespace auvsurvey::map
