// The 2D maps of a map set's blocks kept across steps (maps_cache.hpp).
#include "auvsurvey/planning/maps_cache.hpp"

#include <sys/stat.h>

#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <type_traits>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/hash.hpp"
#include "auvsurvey/io/cache_file.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/map/occupancy_map.hpp"
#include "auvsurvey/planning/map_set_step.hpp"
#include "auvsurvey/version.hpp"

namespace auvsurvey::planning {

namespace {

constexpr const char* kCacheName = "planning-maps";
constexpr int kCacheVersion = 1;
// A block file is a few bytes a cell; far past this is not one.
constexpr std::uint64_t kMaxCacheBytes = std::uint64_t{1} << 31;

std::int64_t ns_of(const struct timespec& t) {
  return static_cast<std::int64_t>(t.tv_sec) * 1000000000 + static_cast<std::int64_t>(t.tv_nsec);
}

void put_text(std::string& out, const char* label, double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, " %s=%a", label, v);
  out += buffer;
}

void put_stamp(std::string& out, const FileStamp& s) {
  char buffer[160];
  if (!s.present) {
    out += " absent";
    return;
  }
  std::snprintf(buffer, sizeof buffer, " mode=%o dev=%" PRIu64 " ino=%" PRIu64 " size=%" PRIu64 " mtime=%" PRId64
                                       " ctime=%" PRId64,
                static_cast<unsigned>(s.mode), s.device, s.inode, s.size, s.mtime_ns, s.ctime_ns);
  out += buffer;
}

template <class T>
void put(std::string& out, const T& v) {
  static_assert(std::is_trivially_copyable_v<T>);
  out.append(reinterpret_cast<const char*>(&v), sizeof v);
}

// Reads the body's fields, every count checked against the bytes left.
class Reader {
 public:
  explicit Reader(const std::string& bytes) : bytes_(bytes) {}
  template <class T>
  bool get(T& v) {
    if (bytes_.size() - at_ < sizeof(T)) return false;
    std::memcpy(&v, bytes_.data() + at_, sizeof v);
    at_ += sizeof v;
    return true;
  }
  bool get_bytes(std::size_t n, std::string& s) {
    if (bytes_.size() - at_ < n) return false;
    s.assign(bytes_, at_, n);
    at_ += n;
    return true;
  }
  template <class T>
  bool get_array(std::size_t n, std::vector<T>& v) {
    if ((bytes_.size() - at_) / sizeof(T) < n) return false;
    v.resize(n);
    if (n) std::memcpy(v.data(), bytes_.data() + at_, n * sizeof(T));
    at_ += n * sizeof(T);
    return true;
  }
  bool done() const { return at_ == bytes_.size(); }

 private:
  const std::string& bytes_;
  std::size_t at_ = 0;
};

std::int64_t now_ns() {
  return static_cast<std::int64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count());
}

std::string hex64(std::uint64_t v) {
  char buffer[24];
  std::snprintf(buffer, sizeof buffer, "%016" PRIx64, v);
  return buffer;
}

}  // namespace

bool FileStamp::regular() const { return present && S_ISREG(static_cast<mode_t>(mode)); }

FileStamp stamp_of(const std::string& path) {
  struct stat st {};
  FileStamp s;
  if (::stat(path.c_str(), &st) != 0) return s;
  s.present = true;
  s.mode = static_cast<std::uint32_t>(st.st_mode);
  s.device = static_cast<std::uint64_t>(st.st_dev);
  s.inode = static_cast<std::uint64_t>(st.st_ino);
  s.size = static_cast<std::uint64_t>(st.st_size);
  s.mtime_ns = ns_of(st.st_mtim);
  s.ctime_ns = ns_of(st.st_ctim);
  return s;
}

BlockKey block_key(const map::MapSet& set, const AdaptiveOptions& options, const MapsBlock& block, const Area& box) {
  const map::MapSetIndex& ix = set.index();
  std::error_code ec;
  std::filesystem::path dir = std::filesystem::weakly_canonical(std::filesystem::absolute(set.dir(), ec), ec);
  if (ec) dir = set.dir();
  // What names the block: the set, its grid, the options the 2D maps depend
  // on (init_maps' lattice and read_tile's rugosity options) and the block.
  // The toolkit's version too: a later build may make other 2D maps from
  // the same tiles.
  std::string name = std::string(kCacheName) + " " + std::to_string(kCacheVersion) + "\nauvsurvey " + kVersion +
                     "\nset " + dir.string() + "\n";
  name += "index";
  put_text(name, "resolution", ix.resolution);
  put_text(name, "tile_edge", ix.tile_edge);
  put_text(name, "margin", ix.margin);
  put_text(name, "x0", ix.frame.origin.x());
  put_text(name, "y0", ix.frame.origin.y());
  put_text(name, "z0", ix.frame.origin.z());
  name += " crs=" + std::to_string(ix.frame.crs.size()) + ":" + ix.frame.crs + "\noptions";
  put_text(name, "x_min", options.area.min.x());
  put_text(name, "y_min", options.area.min.y());
  put_text(name, "x_max", options.area.max.x());
  put_text(name, "y_max", options.area.max.y());
  put_text(name, "cell", options.cell);
  put_text(name, "window", options.rugosity_window_m);
  put_text(name, "observed_p", options.observed.observed_p);
  put_text(name, "free_p", options.observed.free_p);
  put_text(name, "clearance", options.observed.clearance_m);
  name += " top=" + std::to_string(static_cast<int>(options.rugosity_top));
  name += "\nblock " + std::to_string(block.i0) + " " + std::to_string(block.j0) + " " + std::to_string(block.i1) +
          " " + std::to_string(block.j1);
  put_text(name, "box_x0", box.min.x());
  put_text(name, "box_y0", box.min.y());
  put_text(name, "box_x1", box.max.x());
  put_text(name, "box_y1", box.max.y());
  name += "\n";
  BlockKey key;
  key.name = "maps-" + hex64(fnv1a(name)) + ".cache";
  // What the block's cells are made from: the index and every tile the box
  // reaches (present or not), each tile with its frame sidecar.
  key.files.push_back(set.dir() + "/" + map::MapSet::kIndexName);
  for (const map::TileKey k : tiles_within(set, box)) {
    const std::string tile = set.tile_path(k);
    key.files.push_back(tile);
    key.files.push_back(map::frame_sidecar_path(tile));
  }
  key.text = name;
  key.stamped_ns = now_ns();
  for (const std::string& f : key.files) {
    key.stamps.push_back(stamp_of(f));
    key.text += std::filesystem::path(f).filename().string();
    put_stamp(key.text, key.stamps.back());
    key.text += "\n";
  }
  return key;
}

SetMapsCache::SetMapsCache(std::string dir, double settle_s) : dir_(std::move(dir)), settle_s_(settle_s) {
  if (dir_.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec || !std::filesystem::is_directory(dir_))
    throw Error(dir_, "cannot make the planning-maps cache folder" + (ec ? ": " + ec.message() : std::string()));
}

bool SetMapsCache::lookup(const BlockKey& key, std::size_t cells, std::vector<std::uint8_t>& state,
                          std::vector<double>& rugosity, std::vector<double>& top_z) {
  const auto use = [&](const Entry& e) {
    if (e.text != key.text || e.state.size() != cells) return false;
    state = e.state;
    rugosity = e.rugosity;
    top_z = e.top_z;
    ++stats_.reused;
    return true;
  };
  if (const auto it = memory_.find(key.name); it != memory_.end()) {
    if (use(it->second)) return true;
    memory_.erase(it);
  }
  if (dir_.empty()) return false;
  const std::string path = dir_ + "/" + key.name;
  const FileStamp own = stamp_of(path);
  if (!own.regular()) return false;  // none yet (a FIFO or a device is never read)
  Entry e;
  bool ok = false;
  try {
    if (own.size > kMaxCacheBytes) throw Error(path, "too large for a planning-maps cache");
    const std::string bytes = io::read_regular_file(path, kMaxCacheBytes);
    const std::optional<std::string> body = io::cache_body(bytes, kCacheName, kCacheVersion, path);
    if (body) {
      Reader in(*body);
      std::uint64_t text_size = 0, n = 0;
      ok = in.get(text_size) && text_size <= body->size() && in.get_bytes(static_cast<std::size_t>(text_size), e.text) &&
           in.get(n) && n == cells && in.get_array(cells, e.state) && in.get_array(cells, e.rugosity) &&
           in.get_array(cells, e.top_z) && in.done();
      for (std::size_t k = 0; ok && k < cells; ++k)
        ok = e.state[k] <= static_cast<std::uint8_t>(metrics::ColumnState::observed);
    }
  } catch (const Error&) {
    ok = false;  // damaged or unreadable: read from the tiles, and written anew
  }
  if (!ok || !use(e)) {
    ++stats_.files_ignored;
    return false;
  }
  memory_[key.name] = std::move(e);
  return true;
}

void SetMapsCache::store(const BlockKey& key, const std::vector<std::uint8_t>& state,
                         const std::vector<double>& rugosity, const std::vector<double>& top_z) {
  // Only files that are the same as when stamped, and were older than the
  // clock's tick then, can be told apart from a later version by their
  // stamps: a later version is written after the stamps were taken.
  const std::int64_t now = key.stamped_ns;
  const auto settle = static_cast<std::int64_t>(std::ceil(settle_s_ * 1e9));
  for (std::size_t f = 0; f < key.files.size(); ++f) {
    const FileStamp& s = key.stamps[f];
    if (stamp_of(key.files[f]) != s ||
        (s.present && (now - s.mtime_ns <= settle || now - s.ctime_ns <= settle))) {
      ++stats_.unsettled;
      return;
    }
  }
  Entry& e = memory_[key.name];
  e.text = key.text;
  e.state = state;
  e.rugosity = rugosity;
  e.top_z = top_z;
  ++stats_.stored;
  if (dir_.empty()) return;
  std::string body;
  put(body, static_cast<std::uint64_t>(e.text.size()));
  body += e.text;
  put(body, static_cast<std::uint64_t>(state.size()));
  body.append(reinterpret_cast<const char*>(state.data()), state.size());
  body.append(reinterpret_cast<const char*>(rugosity.data()), rugosity.size() * sizeof(double));
  body.append(reinterpret_cast<const char*>(top_z.data()), top_z.size() * sizeof(double));
  // A cache must never cost the result: a file that cannot be written (a
  // full disk, a read-only folder) is counted, and the plan goes on.
  try {
    io::write_file_atomically(dir_ + "/" + key.name, io::frame_cache(kCacheName, kCacheVersion, body));
  } catch (const Error&) {
    ++stats_.unwritable;
  }
}

}  // namespace auvsurvey::planning
