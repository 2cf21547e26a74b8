#pragma once
// The informed planner's 2D maps on a map set, kept across replanning steps
// (issue 28 item 4). planning_maps(MapSet) makes them block by block, each
// block from the set's tiles its planning tiles reach; between two steps of a
// survey only the tiles around the vehicle change, so a block whose tiles are
// the same files as last time has the same 2D maps. SetMapsCache keeps each
// block's cells (column state, fast rugosity, top height) in memory and,
// where it is given a folder, one file a block there
// (auvsurvey-formats(5), "Planning-maps cache"), so that the next step, in
// this process or the next plan-path run, reads again only the blocks whose
// tiles changed.
//
// The key of a block is the set (its folder, index and grid), the options
// the 2D maps depend on, the block's place on the planning lattice, and, for
// every tile the block reads (present or not) and the index, what stat(2)
// says of the file: device, inode, size, modification and status-change
// times. A tile is written by renaming a new file over it, so any rewrite
// gives a new inode or status-change time, which no user tool can set back.
// Hashing the tiles' bytes would tell the same but read every tile of the
// site every step (gigabytes at a square kilometre), which is the cost the
// cache exists to avoid. Two versions of a tile can share the times only
// when written within one tick of the file system's clock; a block is
// therefore stored only when every file it read was older than settle_s
// when stamped, and unchanged after reading (git's racy-index rule).
//
// A cached block is used only when its whole key text equals the key now;
// a file of another version, a damaged one (checksum, sizes, values out of
// range) or one of another key is a miss: the block is read from the tiles
// and its file written anew. So a stale or corrupt cache never changes the
// 2D maps, only the time they take.

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "auvsurvey/map/map_set.hpp"
#include "auvsurvey/planning/adaptive.hpp"

namespace auvsurvey::planning {

// What the cache's key holds of a file.
struct FileStamp {
  bool present = false;
  std::uint32_t mode = 0;  // st_mode: a folder or a FIFO in a tile's place is no tile
  std::uint64_t device = 0, inode = 0, size = 0;
  std::int64_t mtime_ns = 0, ctime_ns = 0;
  bool operator==(const FileStamp& o) const {
    return present == o.present && mode == o.mode && device == o.device && inode == o.inode && size == o.size &&
           mtime_ns == o.mtime_ns && ctime_ns == o.ctime_ns;
  }
  bool operator!=(const FileStamp& o) const { return !(*this == o); }
  bool regular() const;
};
// stat(2) of the path, following links as MapSet::has_tile does (not
// present where it does not exist).
FileStamp stamp_of(const std::string& path);

// One block of the 2D maps: planning tiles [i0, i1) x [j0, j1) of the
// lattice over options.area.
struct MapsBlock {
  std::size_t i0 = 0, j0 = 0, i1 = 0, j1 = 0;
};

// The key of a block's 2D maps.
struct BlockKey {
  std::string name;                // the block's file in the cache folder (set, options, block; no stamps)
  std::string text;                // the whole key, stamps included
  std::vector<std::string> files;  // the files stamped, in the key's order
  std::vector<FileStamp> stamps;   // their stamps
  std::int64_t stamped_ns = 0;     // the clock (ns since the epoch) just before they were taken
};
// The key of a block that reads the set's tiles within `box` (world metres).
BlockKey block_key(const map::MapSet& set, const AdaptiveOptions& options, const MapsBlock& block, const Area& box);

class SetMapsCache {
 public:
  // `dir` empty: in memory only (the steps of one process); otherwise also a
  // file a block in `dir`, made if missing. A block is stored only where
  // every file it read was older than settle_s seconds.
  explicit SetMapsCache(std::string dir = {}, double settle_s = 2.0);

  struct Stats {
    std::size_t blocks = 0;         // blocks asked for
    std::size_t reused = 0;         // of which from the cache (memory or file)
    std::size_t stored = 0;         // blocks put in the cache
    std::size_t unsettled = 0;      // blocks read but not stored: a file too recent, or changed while read
    std::size_t files_ignored = 0;  // cache files of another key or version, damaged, or unreadable
    std::size_t unwritable = 0;     // blocks stored in memory whose file could not be written
  };
  const Stats& stats() const { return stats_; }
  const std::string& dir() const { return dir_; }

  // The block's cells (state, rugosity, top_z, row-major over the block's
  // cells), if the cache holds them under this key.
  bool lookup(const BlockKey& key, std::size_t cells, std::vector<std::uint8_t>& state, std::vector<double>& rugosity,
              std::vector<double>& top_z);
  // Stores the block's cells under the key, unless one of the key's files is
  // younger than settle_s or differs from its stamp now.
  void store(const BlockKey& key, const std::vector<std::uint8_t>& state, const std::vector<double>& rugosity,
             const std::vector<double>& top_z);
  // Counts a block asked for (planning_maps does).
  void count_block() { ++stats_.blocks; }

 private:
  struct Entry {
    std::string text;
    std::vector<std::uint8_t> state;
    std::vector<double> rugosity, top_z;
  };
  std::string dir_;
  double settle_s_;
  std::map<std::string, Entry> memory_;
  Stats stats_;
};

}  // namespace auvsurvey::planning
