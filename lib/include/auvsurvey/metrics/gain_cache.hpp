#pragma once
// Information gain for planning: the gain of the downward view over each cell
// of a lattice (placed as infogain_grid places them), computed only for the
// cells a caller asks about (lazily), kept (memoised), and recomputed only
// where the map changed: a cell is dropped when a brick whose occupied voxels
// changed lies within reach of its camera (rays stop at the first occupied
// voxel, so free and unknown space never matter) or within surface_radius of
// it (its camera height). The cache can be saved beside the map and loaded
// by the next process, which finds what changed by comparing brick
// fingerprints (auvsurvey-formats(5), "Gain cache").
//
//   metrics::GainCache cache(lattice, options);
//   double g = cache.gain(map, i, j).gain_nats;   // computed once
//   map.insert_scan(...);
//   g = cache.gain(map, i, j).gain_nats;          // recomputed only if the scan reached it

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/map/occupancy_map.hpp"
#include "auvsurvey/metrics/grid.hpp"
#include "auvsurvey/metrics/infogain.hpp"

namespace auvsurvey::metrics {

class GainCache {
 public:
  GainCache(const Lattice& lattice, const InfoGainOptions& options);

  const Lattice& lattice() const { return lattice_; }
  const InfoGainOptions& options() const { return options_; }

  // The gain of the view over cell (i, j) for the map as it is now; the same
  // numbers infogain_grid gives. Throws Error when the map has no occupied
  // voxel under the lattice (no seafloor to hold the altitude above).
  ViewGain gain(const map::OccupancyMap& map, std::size_t i, std::size_t j);
  // The camera position of cell (i, j)'s view (x, y at the cell centre).
  Eigen::Vector3d camera(const map::OccupancyMap& map, std::size_t i, std::size_t j);
  // Computes the given cells (indices j * nx + i) that are not cached, on
  // options.threads threads; the results do not depend on the thread count.
  void compute(const map::OccupancyMap& map, const std::vector<std::size_t>& cells, const ProgressFn& progress = {});
  // Every cell: infogain_grid's layers.
  Grid grid(const map::OccupancyMap& map, const ProgressFn& progress = {});
  // The z that holds the cameras of cells with no local top surface:
  // options.hold_z, else the lattice's highest local top surface (what
  // hold_surface_z returns). Throws Error as gain() does.
  double hold_z(const map::OccupancyMap& map);

  // Catches up with the map: drops the cells the changes since the last call
  // can reach. gain() and compute() call it; returns the cells dropped.
  std::size_t update(const map::OccupancyMap& map);

  struct Stats {
    std::size_t computed = 0;     // views cast
    std::size_t reused = 0;       // answers from the cache
    std::size_t invalidated = 0;  // cached views dropped because the map changed
    std::size_t changed_bricks = 0;
  };
  const Stats& stats() const { return stats_; }
  bool cached(std::size_t i, std::size_t j) const { return cells_[j * lattice_.nx + i].state == State::gain; }

  // The cache file: written atomically; read back by load(), which gives an
  // empty cache when the file is missing or was made for another lattice,
  // camera or options (never an error: a stale cache is only slower), and
  // throws Error (file:line) when it is damaged.
  void save(const std::string& path) const;
  static GainCache load(const std::string& path, const Lattice& lattice, const InfoGainOptions& options);

 private:
  enum class State : std::uint8_t { none, surface, gain };
  struct Cell {
    State state = State::none;
    bool fallback = false;  // no surface within surface_radius: the camera held above `highest_`
    double surface = 0.0;   // local top surface z (when !fallback)
    ViewGain gain;
    double camera_z = 0.0;
  };
  void ensure_surfaces(const map::OccupancyMap& map);
  // Drops the cells whose views can reach the brick's occupied voxels,
  // none lower than `lowest_z` (the brick's own bottom when NaN).
  void invalidate(const map::Brick& brick, double lowest_z);
  double camera_z(const Cell& c) const { return (c.fallback ? highest_ : c.surface) + options_.altitude; }

  Lattice lattice_;
  InfoGainOptions options_;
  std::vector<Eigen::Vector3d> rays_;
  // The views' footprint per metre of descent, in world x and y: a ray
  // moves between slope_lo_[i] and slope_hi_[i] along axis i for each metre
  // it goes down (every view has the same yaw).
  double slope_lo_[2] = {0.0, 0.0}, slope_hi_[2] = {0.0, 0.0};
  std::vector<Cell> cells_;
  bool surfaces_ = false;     // every cell's surface known
  double highest_ = 0.0;      // highest local surface of the lattice
  // What the cached cells were computed from.
  map::ChangeCursor changes_;  // the map's changes since the last update
  double resolution_ = 0.0;
  Eigen::Vector3d frame_origin_ = Eigen::Vector3d::Zero();
  struct KnownBrick {
    std::uint64_t id = 0, hash = 0;
    double lowest_z = std::numeric_limits<double>::quiet_NaN();  // NaN when read from a file
  };
  std::vector<KnownBrick> bricks_;  // id order
  bool bricks_known_ = false;
  Stats stats_;
};

// infogain_grid through a cache file: loads `cache_path` when it was made
// for the same views (else starts empty), recomputes only where the map
// changed since, and writes the cache back (atomically) for the next call.
Grid cached_infogain_grid(const map::OccupancyMap& map, const Area& area, double step, const InfoGainOptions& options,
                          const std::string& cache_path, const ProgressFn& progress = {});

}  // namespace auvsurvey::metrics
