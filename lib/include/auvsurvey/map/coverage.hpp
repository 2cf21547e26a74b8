#pragma once
// Provenance: which XY columns of a map a camera has seen a surface in.
//
// The occupancy probabilities fuse every sensor, so they cannot say who saw a
// voxel: ten sonar pings move a voxel as far as one camera view. The planners'
// frontiers need "seen by the camera", so the camera's evidence is kept apart,
// one count per column of the octree's XY key lattice: how many camera scans
// put a hit (a ray end point within the sensor's range) in the column. Sonar
// and other sensors leave it untouched however often they hit a voxel.
//
// The record travels inside the map file, after the tree data, where stock
// OctoMap readers stop reading (octovis, bt2vrml, compare_octrees read such a
// file as a plain map); see auvsurvey-formats(5). A stock tool that rewrites
// the map drops it, and such a map reads back with no record (has_record()
// false): its camera evidence is lost, not zero, and the tools say so.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>
#include <unordered_map>
#include <vector>

namespace auvsurvey::map {

class CameraCoverage {
 public:
  // The column of octree keys (kx, ky).
  static std::uint32_t column(std::uint16_t kx, std::uint16_t ky) {
    return (static_cast<std::uint32_t>(kx) << 16) | ky;
  }

  // One scan's hit columns, duplicates allowed: each column counts once per
  // scan (as OctoMap updates a voxel at most once per scan).
  void add_scan(std::vector<std::uint32_t> columns);
  // Camera scans that hit the column; 0 where no camera saw it.
  std::uint32_t hits(std::uint32_t column) const;
  std::size_t size() const { return hits_.size(); }
  bool empty() const { return hits_.empty(); }
  // Map sets (map/map_set.hpp): adds the counts of other's columns that
  // `keep` accepts (a tile's, or the margin a neighbour lends).
  void absorb(const CameraCoverage& other, const std::function<bool(std::uint32_t column)>& keep);

  // False for a map read from a file that carries no record (a stock tool
  // rewrote it): then nothing is known about camera coverage.
  bool has_record() const { return has_record_; }
  void set_has_record(bool has) { has_record_ = has; }

  // The record as written after the tree data: a line
  //   "auvsurvey camera_coverage 1 <columns>\n"
  // then per column, in increasing column order, kx, ky (uint16) and the
  // hit count (uint32), little-endian. Writes nothing for a map read
  // without a record that no camera has updated since, so that the loss
  // stays visible to the next reader.
  void write(std::ostream& out) const;
  // Parses bytes[offset..). Returns false (and leaves has_record() false)
  // when they do not start with the record's line (a stock file, or bytes a
  // stock reader ignores too); throws Error naming `name` when the record is
  // damaged (truncated, columns out of order, zero counts). What follows it
  // (the surface-heights record) is the caller's to read: see end().
  bool read(const std::string& bytes, std::size_t offset, const std::string& name);
  // Where the record read last ended (bytes.size() when none was read).
  std::size_t end() const { return end_; }

 private:
  std::unordered_map<std::uint32_t, std::uint32_t> hits_;
  bool has_record_ = true;
  std::size_t end_ = 0;
};

// Where inside their voxels the hits fell: per voxel that any scan's point
// landed in (a ray end within the sensor's range, every sensor), the number
// of hits and the sum of their heights above the voxel's centre. The map
// quantises a surface to its voxels; this keeps the sub-voxel height of the
// surface the sensors saw, for oct-rugosity's --top subvoxel: the mean height
// of the hits in a column's top occupied voxel and the voxels just above and
// below it (ColumnSummary::top_hit_z).
//
// It travels in the map file after the camera-coverage record, where stock
// readers have stopped; a map without it (written before it existed, or by a
// stock tool) reads back with none, and the sub-voxel top surface falls back
// to the smoothest surface inside the top voxels (metrics/rugosity.hpp).
class SurfaceHeights {
 public:
  // Voxel key (kx, ky, kz) as one number.
  static std::uint64_t voxel(std::uint16_t kx, std::uint16_t ky, std::uint16_t kz) {
    return (std::uint64_t{kx} << 32) | (std::uint64_t{ky} << 16) | kz;
  }
  struct Sum {
    std::uint32_t n = 0;
    double offset = 0.0;
  };
  // Where the last add() of a scan went: a run of hits in one voxel
  // (neighbouring pixels) looks it up once. Valid until erase() or read().
  struct Cursor {
    std::uint64_t voxel = 0;
    Sum* sum = nullptr;
  };
  // A hit `offset` metres above the centre of `voxel`.
  void add(std::uint64_t voxel, double offset, Cursor& cursor);
  // The voxel's hit count and the sum of their offsets; 0 where none.
  std::uint32_t hits(std::uint64_t voxel, double& offset_sum) const;
  // Drops the voxel's hits, with its evidence (OccupancyMap::forget).
  void erase(std::uint64_t voxel) { hits_.erase(voxel); }
  std::size_t size() const { return hits_.size(); }
  bool empty() const { return hits_.empty(); }
  // Map sets: adds other's sums of the voxels that `keep` accepts.
  void absorb(const SurfaceHeights& other, const std::function<bool(std::uint64_t voxel)>& keep);

  // After the camera-coverage record: a line
  //   "auvsurvey surface_heights 1 <voxels>\n"
  // then per voxel, in increasing key order, kx, ky, kz (uint16), the hit
  // count (uint32) and the sum of offsets (float64), little-endian.
  // Nothing is written when it is empty.
  void write(std::ostream& out) const;
  // Parses bytes[offset..), which must then end; false when they do not
  // start with the record's line. Throws Error naming `name` when damaged.
  bool read(const std::string& bytes, std::size_t offset, const std::string& name);

 private:
  std::unordered_map<std::uint64_t, Sum> hits_;
};

}  // namespace auvsurvey::map
