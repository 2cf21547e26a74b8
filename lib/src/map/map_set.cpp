#include "auvsurvey/map/map_set.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/core/parallel.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/io/pcd.hpp"
#include "auvsurvey/map/resolution.hpp"

namespace auvsurvey::map {
namespace fs = std::filesystem;
namespace {

constexpr std::int64_t kKeyOffset = 32768;  // OctoMap's key of local coordinate 0
constexpr std::int64_t kKeys = 65536;

std::int64_t floor_div(std::int64_t a, std::int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

std::string tile_name(TileKey key) { return "tile_" + std::to_string(key.x) + "_" + std::to_string(key.y) + ".ot"; }

// "tile_<int>_<int>.ot"; false for any other name.
bool parse_tile_name(const std::string& name, TileKey& key) {
  if (name.size() < 10 || name.compare(0, 5, "tile_") != 0 || name.compare(name.size() - 3, 3, ".ot") != 0) return false;
  const std::string body = name.substr(5, name.size() - 8);
  const std::size_t sep = body.find('_', 1);
  if (sep == std::string::npos) return false;
  const auto x = io::parse_integer(body.substr(0, sep)), y = io::parse_integer(body.substr(sep + 1));
  if (!x || !y || std::to_string(*x) != body.substr(0, sep) || std::to_string(*y) != body.substr(sep + 1)) return false;
  if (std::llabs(*x) > 1000000000LL || std::llabs(*y) > 1000000000LL) return false;  // then on_grid refuses it
  key = TileKey{static_cast<int>(*x), static_cast<int>(*y)};
  return true;
}

std::string index_text(const MapSetIndex& index) {
  std::ostringstream s;
  s << "# auvsurvey map set: tiles tile_<i>_<j>.ot on a grid of the map frame, see auvsurvey-formats(5)\n"
    << "auvsurvey_map_set 1\n"
    << "resolution " << io::format_double(index.resolution) << "\n"
    << "tile_edge " << io::format_double(index.tile_edge) << "\n"
    << "margin " << io::format_double(index.margin) << "\n"
    << "frame_origin " << io::format_double(index.frame.origin.x()) << ' ' << io::format_double(index.frame.origin.y())
    << ' ' << io::format_double(index.frame.origin.z()) << "\n";
  if (!index.frame.crs.empty()) {
    std::string crs = index.frame.crs;
    for (char& c : crs)
      if (c == '\n' || c == '\r') c = ' ';
    s << "crs " << crs << "\n";
  }
  return s.str();
}

MapSetIndex parse_index(const std::string& text, const std::string& name) {
  MapSetIndex index;
  std::istringstream in(text);
  std::set<std::string> seen;
  long line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream fields(line);
    fields.imbue(std::locale::classic());
    std::string key;
    fields >> key;
    if (key.empty() || key[0] == '#') continue;
    if (!seen.insert(key).second) throw Error(name, line_no, "the index repeats '" + key + "'");
    if (line_no > 1 && !seen.count("auvsurvey_map_set"))
      throw Error(name, line_no, "not a map set index (its first line must be 'auvsurvey_map_set 1')");
    auto number = [&](const std::string& what) {
      std::string v, extra;
      fields >> v >> extra;
      const auto d = io::parse_double(v);
      if (!d || !std::isfinite(*d) || !extra.empty()) throw Error(name, line_no, what + " needs one finite number");
      return *d;
    };
    if (key == "auvsurvey_map_set") {
      std::string v, extra;
      fields >> v >> extra;
      if (v != "1" || !extra.empty()) throw Error(name, line_no, "map set version '" + v + "' is not 1");
    } else if (key == "resolution") {
      index.resolution = number(key);
    } else if (key == "tile_edge") {
      index.tile_edge = number(key);
    } else if (key == "margin") {
      index.margin = number(key);
    } else if (key == "frame_origin") {
      std::string v[3], extra;
      fields >> v[0] >> v[1] >> v[2] >> extra;
      for (int i = 0; i < 3; ++i) {
        const auto d = io::parse_double(v[i]);
        if (!d || !std::isfinite(*d) || std::abs(*d) > kMaxFrameOrigin || !extra.empty())
          throw Error(name, line_no, "frame_origin needs three finite numbers of at most 1e9 m");
        index.frame.origin[i] = *d;
      }
    } else if (key == "crs") {
      std::string rest;
      std::getline(fields, rest);
      const std::size_t b = rest.find_first_not_of(' ');
      index.frame.crs = b == std::string::npos ? std::string() : rest.substr(b);
    } else {
      throw Error(name, line_no, "unknown keyword '" + key + "' in a map set index");
    }
  }
  if (!seen.count("auvsurvey_map_set")) throw Error(name, "not a map set index (no 'auvsurvey_map_set 1' line)");
  for (const char* required : {"resolution", "tile_edge", "margin", "frame_origin"})
    if (!seen.count(required)) throw Error(name, std::string("the index has no '") + required + "' line");
  try {
    index.validate();
  } catch (const UsageError& e) {
    throw Error(name, e.what());
  }
  return index;
}

std::string with_slash(std::string dir) {
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  return dir + "/";
}

}  // namespace

std::uint32_t MapSetIndex::tile_voxels() const {
  return static_cast<std::uint32_t>(std::llround(tile_edge / resolution));
}

void MapSetIndex::validate() const {
  if (!std::isfinite(resolution) || resolution < kMinResolution || resolution > kMaxResolution)
    throw UsageError("map set resolution must be between 0.0001 and 1000 m");
  const double n = tile_edge / resolution;
  const auto k = std::llround(n);
  if (!std::isfinite(n) || std::abs(n - static_cast<double>(k)) > 1e-6 * n || k < 16 || k > 32768 || (k & (k - 1)) != 0)
    throw UsageError("tile edge " + human_number(tile_edge) + " m is not the resolution " + human_number(resolution) +
                     " m times a power of two from 16 to 32768 (e.g. " + human_number(default_tile_edge(resolution)) +
                     " m)");
  if (!std::isfinite(margin) || margin < 0.0 || margin > tile_edge)
    throw UsageError("margin " + human_number(margin) + " m must lie between 0 and the tile edge " +
                     human_number(tile_edge) + " m");
  if (!frame.origin.allFinite() || frame.origin.cwiseAbs().maxCoeff() > kMaxFrameOrigin)
    throw UsageError("map set frame origin must be finite and within 1e9 m");
}

bool MapSet::names_map_set(const std::string& path) {
  if (path.empty() || path == "-") return false;
  if (path.back() == '/') return true;
  std::error_code ec;
  return fs::is_directory(path, ec) && fs::exists(fs::path(path) / kIndexName, ec);
}

MapSet::MapSet(std::string dir, MapSetIndex index) : dir_(with_slash(std::move(dir))), index_(std::move(index)) {
  keys_ = std::make_shared<const octomap::OcTree>(index_.resolution);
}

MapSet MapSet::create(const std::string& dir, const MapSetIndex& index) {
  index.validate();
  // Refused here rather than by the first tile written: a frame no map file could hold.
  OccupancyMap probe(index.resolution, index.frame);
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) throw Error(dir, "exists and is not a folder, so not a map set");
  if (fs::exists(fs::path(dir) / kIndexName, ec))
    throw Error(dir, "already holds a map set; update it with --map " + with_slash(dir));
  fs::create_directories(dir, ec);
  if (ec) throw Error(dir, "cannot make the map set's folder: " + ec.message());
  MapSet set(dir, index);
  if (!set.tiles().empty()) throw Error(dir, "holds tiles but no index; remove them or give their index");
  io::write_file_atomically(set.dir_ + kIndexName, index_text(index));
  return set;
}

MapSet MapSet::join(const std::string& dir, const MapSetIndex& index) {
  index.validate();
  OccupancyMap probe(index.resolution, index.frame);
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) throw Error(dir, "exists and is not a folder, so not a map set");
  fs::create_directories(dir, ec);
  if (ec) throw Error(dir, "cannot make the map set's folder: " + ec.message());
  MapSet set(dir, index);
  const std::string path = set.dir_ + kIndexName, text = index_text(index);
  if (fs::exists(path, ec)) {
    if (io::read_regular_file(path, 1 << 20) != text)
      throw Error(path, "holds another map set's index (another run's, or other options): a job of a run of tile "
                        "rows writes the same index as every other job");
    return set;
  }
  io::write_file_atomically(path, text);
  return set;
}

MapSet MapSet::open(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error(dir, "no such map set (not a folder)");
  const std::string path = with_slash(dir) + kIndexName;
  if (!fs::exists(path, ec)) throw Error(dir, std::string("not a map set: no ") + kIndexName + " in the folder");
  return MapSet(dir, parse_index(io::read_regular_file(path, 1 << 20), path));
}

std::string MapSet::tile_path(TileKey key) const { return dir_ + tile_name(key); }

bool MapSet::on_grid(TileKey key) const {
  const std::int64_t n = index_.tile_voxels();
  return std::int64_t{key.x} * n + kKeyOffset >= 0 && (std::int64_t{key.x} + 1) * n + kKeyOffset <= kKeys &&
         std::int64_t{key.y} * n + kKeyOffset >= 0 && (std::int64_t{key.y} + 1) * n + kKeyOffset <= kKeys;
}

std::vector<TileKey> MapSet::tiles() const {
  std::vector<TileKey> keys;
  std::error_code ec;
  for (fs::directory_iterator it(dir_, ec), end; !ec && it != end; it.increment(ec)) {
    TileKey key;
    if (!parse_tile_name(it->path().filename().string(), key)) continue;
    if (!on_grid(key))
      throw Error(it->path().string(), "tile (" + std::to_string(key.x) + ", " + std::to_string(key.y) +
                                           ") lies outside the map set's grid (past the addressable cube of +-" +
                                           human_number(index_.resolution * 32768.0) + " m)");
    keys.push_back(key);
  }
  if (ec) throw Error(dir_, "cannot list the map set: " + ec.message());
  std::sort(keys.begin(), keys.end());
  return keys;
}

bool MapSet::has_tile(TileKey key) const {
  std::error_code ec;
  return fs::exists(tile_path(key), ec);
}

TileKey MapSet::tile_of(const Eigen::Vector3d& world) const {
  const Eigen::Vector3d local = world - index_.frame.origin;
  octomap::OcTreeKey k;
  if (!local.allFinite() || local.cwiseAbs().maxCoeff() > index_.resolution * 32768.0 ||
      !keys_->coordToKeyChecked(octomap::point3d(static_cast<float>(local.x()), static_cast<float>(local.y()),
                                                 static_cast<float>(local.z())),
                                k))
    throw Error("point (" + human_number(world.x()) + ", " + human_number(world.y()) + ", " + human_number(world.z()) +
                ") lies outside the map set's grid");
  const std::int64_t n = index_.tile_voxels();
  return TileKey{static_cast<int>(floor_div(std::int64_t{k[0]} - kKeyOffset, n)),
                 static_cast<int>(floor_div(std::int64_t{k[1]} - kKeyOffset, n))};
}

ColumnBox MapSet::columns_of(TileKey key) const {
  const std::int64_t n = index_.tile_voxels();
  ColumnBox b;
  b.x0 = static_cast<std::uint32_t>(std::clamp<std::int64_t>(key.x * n + kKeyOffset, 0, kKeys));
  b.x1 = static_cast<std::uint32_t>(std::clamp<std::int64_t>((key.x + 1) * n + kKeyOffset, 0, kKeys));
  b.y0 = static_cast<std::uint32_t>(std::clamp<std::int64_t>(key.y * n + kKeyOffset, 0, kKeys));
  b.y1 = static_cast<std::uint32_t>(std::clamp<std::int64_t>((key.y + 1) * n + kKeyOffset, 0, kKeys));
  return b;
}

void MapSet::box_of(TileKey key, Eigen::Vector2d& min, Eigen::Vector2d& max) const {
  min = index_.frame.origin.head<2>() + Eigen::Vector2d(key.x, key.y) * index_.tile_edge;
  max = min + Eigen::Vector2d::Constant(index_.tile_edge);
}

OccupancyMap MapSet::empty_map() const { return OccupancyMap(index_.resolution, index_.frame); }

OccupancyMap MapSet::read_tile(TileKey key) const {
  const std::string path = tile_path(key);
  if (!on_grid(key)) throw Error(path, "tile lies outside the map set's grid");
  OccupancyMap tile = OccupancyMap::read(path);
  if (tile.resolution() != index_.resolution)
    throw Error(path, "resolution " + io::format_double(tile.resolution()) + " m, not the map set's " +
                          io::format_double(index_.resolution) + " m");
  if (tile.frame().origin != index_.frame.origin || tile.frame().crs != index_.frame.crs)
    throw Error(path, "its frame (origin or CRS) is not the map set's");
  if (!tile.empty()) {
    Eigen::Vector3d lo, hi;
    tile.bounds(lo, hi);
    Eigen::Vector2d bmin, bmax;
    box_of(key, bmin, bmax);
    const double slack = 0.25 * index_.resolution;
    if ((lo.head<2>().array() < bmin.array() - slack).any() || (hi.head<2>().array() > bmax.array() + slack).any())
      throw Error(path, "holds voxels outside its tile's columns");
  }
  return tile;
}

void MapSet::write_tile(TileKey key, const OccupancyMap& map) const {
  if (!on_grid(key)) throw Error(tile_path(key), "tile lies outside the map set's grid");
  OccupancyMap::assemble({&map}, columns_of(key)).write(tile_path(key));
}

OccupancyMap MapSet::read_with_margin(TileKey key, double margin) const {
  if (!(margin >= 0.0) || margin > index_.margin + 1e-9)
    throw UsageError("a margin of " + human_number(margin) + " m is past the map set's " + human_number(index_.margin) +
                     " m (" + dir_ + kIndexName + ")");
  const ColumnBox box = margin_box(key, margin);
  // One neighbour in memory at a time: each is cut to the margin at once.
  std::vector<OccupancyMap> pieces;
  pieces.reserve(9);
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const TileKey k{key.x + dx, key.y + dy};
      if (!on_grid(k) || !has_tile(k)) continue;
      const OccupancyMap tile = read_tile(k);
      pieces.push_back(OccupancyMap::assemble({&tile}, box));
    }
  std::vector<const OccupancyMap*> parts;
  for (const auto& p : pieces) parts.push_back(&p);
  if (parts.empty()) return empty_map();
  return OccupancyMap::assemble(parts, box);
}

ColumnBox MapSet::margin_box(TileKey key, double margin) const {
  const auto m = static_cast<std::int64_t>(std::ceil(margin / index_.resolution - 1e-9));
  const ColumnBox own = columns_of(key);
  ColumnBox box;
  box.x0 = static_cast<std::uint32_t>(std::max<std::int64_t>(0, std::int64_t{own.x0} - m));
  box.y0 = static_cast<std::uint32_t>(std::max<std::int64_t>(0, std::int64_t{own.y0} - m));
  box.x1 = static_cast<std::uint32_t>(std::min<std::int64_t>(kKeys, std::int64_t{own.x1} + m));
  box.y1 = static_cast<std::uint32_t>(std::min<std::int64_t>(kKeys, std::int64_t{own.y1} + m));
  return box;
}

OccupancyMap MapSet::merged() const {
  std::vector<OccupancyMap> tiles;
  for (TileKey k : this->tiles()) tiles.push_back(read_tile(k));
  std::vector<const OccupancyMap*> parts;
  for (const auto& t : tiles) parts.push_back(&t);
  if (parts.empty()) return empty_map();
  return OccupancyMap::assemble(parts, ColumnBox{});
}

// ---------------------------------------------------------------------------
// Spill files: one a tile, records in input order, native byte order (they
// live only as long as the run that writes them). A record is a kind byte,
// the scan's origin, model and point count, then its points: as 3 doubles
// (kWorld), or as the 3 floats of their map-frame coordinates (kLocal, half
// the bytes). A scan travels as kLocal only where the floats give it back
// exactly as apply_scan sees it (see local_exact).

namespace {

enum RecordKind : std::uint8_t { kWorld = 0, kLocal = 1 };

template <typename T>
void put(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof v);
}

class Reader {
 public:
  Reader(const std::string& bytes, std::string name) : bytes_(bytes), name_(std::move(name)) {}
  bool done() const { return at_ >= bytes_.size(); }
  template <typename T>
  T get() {
    if (bytes_.size() - at_ < sizeof(T)) throw Error(name_, "spill file is truncated");
    T v;
    std::memcpy(&v, bytes_.data() + at_, sizeof v);
    at_ += sizeof v;
    return v;
  }

 private:
  const std::string& bytes_;
  std::string name_;
  std::size_t at_ = 0;
};

// The world point a kLocal record gives back for the floats `f`.
Eigen::Vector3d from_local(const Eigen::Vector3f& f, const Eigen::Vector3d& frame_origin) {
  return frame_origin + f.cast<double>();
}

// The map-frame floats of `p`, computed as OccupancyMap hands a point to
// OctoMap (double difference, then float).
Eigen::Vector3f to_local_float(const Eigen::Vector3d& p, const Eigen::Vector3d& frame_origin) {
  const Eigen::Vector3d local = p - frame_origin;
  return Eigen::Vector3f(static_cast<float>(local.x()), static_cast<float>(local.y()), static_cast<float>(local.z()));
}

// Whether apply_scan gives the same map for the point rebuilt from its floats
// as for `p` itself: insert_scan reads a point only through its floats, its
// addressability and (for the surface heights) whether its double range from
// the sensor passes the model's max range. A scan with per-point evidence or
// camera supersession reads more of its points and is never local.
bool local_exact(const Eigen::Vector3d& p, const Eigen::Vector3f& f, const Eigen::Vector3d& frame_origin,
                 const Eigen::Vector3d& sensor, double max_range, const OccupancyMap& frame_map) {
  const Eigen::Vector3d r = from_local(f, frame_origin);
  if (to_local_float(r, frame_origin) != f || !frame_map.addressable(r)) return false;
  return max_range <= 0.0 || (((p - sensor).norm() > max_range) == ((r - sensor).norm() > max_range));
}

void put_header(std::string& out, RecordKind kind, const Scan& scan, std::size_t points) {
  put(out, static_cast<std::uint8_t>(kind));
  for (int i = 0; i < 3; ++i) put(out, scan.origin[i]);
  put(out, scan.model.p_hit);
  put(out, scan.model.p_miss);
  put(out, scan.model.max_range);
  put(out, scan.model.clamp_min);
  put(out, scan.model.clamp_max);
  put(out, static_cast<std::uint8_t>(scan.model.camera_evidence));
  put(out, scan.supersede_m);
  put(out, static_cast<std::uint64_t>(points));
  put(out, static_cast<std::uint8_t>(!scan.evidence.empty()));
}

void put_scan(std::string& out, const Scan& scan, const std::vector<std::uint32_t>& which) {
  put_header(out, kWorld, scan, which.size());
  for (std::uint32_t k : which)
    for (int i = 0; i < 3; ++i) put(out, scan.points[k][i]);
  if (!scan.evidence.empty())
    for (std::uint32_t k : which) {
      put(out, scan.evidence[k].p_hit);
      put(out, scan.evidence[k].p_miss);
    }
}

void put_local_scan(std::string& out, const Scan& scan, const std::vector<Eigen::Vector3f>& local,
                    const std::vector<std::uint32_t>& which) {
  put_header(out, kLocal, scan, which.size());
  for (std::uint32_t k : which)
    for (int i = 0; i < 3; ++i) put(out, local[k][i]);
}

Scan get_scan(Reader& in, const Eigen::Vector3d& frame_origin, const std::string& name) {
  const auto kind = in.get<std::uint8_t>();
  if (kind != kWorld && kind != kLocal) throw Error(name, "spill file holds a record of unknown kind");
  Scan scan;
  for (int i = 0; i < 3; ++i) scan.origin[i] = in.get<double>();
  scan.model.p_hit = in.get<double>();
  scan.model.p_miss = in.get<double>();
  scan.model.max_range = in.get<double>();
  scan.model.clamp_min = in.get<double>();
  scan.model.clamp_max = in.get<double>();
  scan.model.camera_evidence = in.get<std::uint8_t>() != 0;
  scan.supersede_m = in.get<double>();
  const auto n = in.get<std::uint64_t>();
  const bool evidence = in.get<std::uint8_t>() != 0;
  scan.points.resize(n);
  if (kind == kLocal) {
    for (auto& p : scan.points) {
      Eigen::Vector3f f;
      for (int i = 0; i < 3; ++i) f[i] = in.get<float>();
      p = from_local(f, frame_origin);
    }
  } else {
    for (auto& p : scan.points)
      for (int i = 0; i < 3; ++i) p[i] = in.get<double>();
  }
  if (evidence) {
    scan.evidence.resize(n);
    for (auto& e : scan.evidence) {
      e.p_hit = in.get<double>();
      e.p_miss = in.get<double>();
    }
  }
  return scan;
}

}  // namespace

struct TiledInserter::Impl {
  const MapSet& set;
  bool update;
  std::optional<int> row;  // one job's row of tiles
  OccupancyMap frame_map;  // empty: the set's addressable cube and keys
  std::optional<io::ScratchFolder> spill;
  std::map<TileKey, std::string> spill_files;  // a tile's, once it has one
  std::map<TileKey, std::string> buffers;  // every tile with scans has an entry
  std::size_t buffered = 0;
  TiledInsertReport report;
  std::vector<Eigen::Vector3f> local;  // the scan's points in map-frame floats (add's scratch)
  static constexpr std::size_t kMaxBuffered = std::size_t{64} << 20;

  Impl(const MapSet& s, bool u, std::optional<int> r) : set(s), update(u), row(r), frame_map(s.empty_map()) {}

  const std::string& spill_path(TileKey key) {
    auto [at, added] = spill_files.try_emplace(key);
    if (added) at->second = spill->file("tile_" + std::to_string(key.x) + "_" + std::to_string(key.y) + ".spill");
    return at->second;
  }

  void flush() {
    for (auto& [key, bytes] : buffers) {
      if (bytes.empty()) continue;
      std::ofstream out(spill_path(key), std::ios::binary | std::ios::app);
      out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
      if (!out) throw Error(spill_path(key), "cannot write the spill file (disk full?)");
      report.spill_bytes += bytes.size();
      bytes.clear();
      bytes.shrink_to_fit();
    }
    buffered = 0;
  }

  // The tile of `key` from its spill (and the tile there when updating): its
  // own columns, or nothing when the rays left it nothing and no tile was there.
  std::optional<OccupancyMap> make_tile(TileKey key) const {
    OccupancyMap tile = update && set.has_tile(key) ? set.read_tile(key) : set.empty_map();
    const std::string& path = spill_files.at(key);
    {
      const std::string bytes = io::read_file(path, std::uint64_t{1} << 40);
      Reader in(bytes, path);
      while (!in.done()) apply_scan(tile, get_scan(in, set.index().frame.origin, path));
    }
    std::error_code ec;
    fs::remove(path, ec);
    OccupancyMap own = OccupancyMap::assemble({&tile}, set.columns_of(key));
    // Rays that only passed by the tile's corner may leave it nothing.
    if (own.empty() && own.camera_coverage().empty() && own.surface_heights().empty() && !set.has_tile(key))
      return std::nullopt;
    return own;
  }
};

TiledInserter::TiledInserter(const MapSet& set, bool update, std::optional<int> tile_row)
    : impl_(std::make_unique<Impl>(set, update, tile_row)) {
  if (!update) {
    const std::vector<TileKey> tiles = set.tiles();
    if (!tile_row && !tiles.empty()) throw Error(set.dir(), "already holds tiles; update them with --map " + set.dir());
    if (tile_row && std::any_of(tiles.begin(), tiles.end(), [&](TileKey k) { return k.y == *tile_row; }))
      throw Error(set.dir(), "already holds tiles of row " + std::to_string(*tile_row) +
                                 " (tile_*_" + std::to_string(*tile_row) + ".ot); update them with --map " + set.dir() +
                                 ", or remove them to run the row again");
  }
  // A row's job names its row: jobs on other hosts may have the same process id.
  impl_->spill.emplace(set.dir() + ".spill-" + (tile_row ? "row" + std::to_string(*tile_row) + "-" : std::string()) +
                       std::to_string(::getpid()));
}

TiledInserter::~TiledInserter() = default;

void TiledInserter::add(const Scan& scan, const std::string& source) {
  Impl& m = *impl_;
  auto outside = [&](const Eigen::Vector3d& p, const char* what) {
    return Error(source, std::string(what) + " (" + human_number(p.x()) + ", " + human_number(p.y()) + ", " +
                             human_number(p.z()) + ") lies outside the map set's addressable cube of +-" +
                             human_number(m.frame_map.addressable_half_extent()) + " m around its frame origin");
  };
  if (!m.frame_map.addressable(scan.origin)) throw outside(scan.origin, "sensor origin");
  const double res = m.set.index().resolution;
  const double n = m.set.index().tile_voxels();
  const Eigen::Vector2d o = m.set.index().frame.origin.head<2>();
  const double max_range = scan.model.max_range > 0.0 ? scan.model.max_range : -1.0;
  // The tiles of each ray: those of its voxels' key box (the walk from the
  // origin's voxel to the end's stays inside it), widened by a voxel for the
  // float coordinates OctoMap walks in.
  std::map<TileKey, std::vector<std::uint32_t>> share;
  const Eigen::Vector2d so = (scan.origin.head<2>() - o) / res;
  for (std::size_t k = 0; k < scan.points.size(); ++k) {
    const Eigen::Vector3d& p = scan.points[k];
    if (!m.frame_map.addressable(p)) throw outside(p, "point");
    Eigen::Vector3d end = p;
    const double range = (p - scan.origin).norm();
    if (max_range >= 0.0 && range > max_range) end = scan.origin + (p - scan.origin) / range * max_range;
    const Eigen::Vector2d se = (end.head<2>() - o) / res;
    const double kx0 = std::floor(std::min(so.x(), se.x())) - 1, kx1 = std::floor(std::max(so.x(), se.x())) + 1;
    const double ky0 = std::floor(std::min(so.y(), se.y())) - 1, ky1 = std::floor(std::max(so.y(), se.y())) + 1;
    const int tx0 = static_cast<int>(std::floor(kx0 / n)), tx1 = static_cast<int>(std::floor(kx1 / n));
    const int ty0 = static_cast<int>(std::floor(ky0 / n)), ty1 = static_cast<int>(std::floor(ky1 / n));
    for (int ty = ty0; ty <= ty1; ++ty) {
      if (m.row && ty != *m.row) continue;
      for (int tx = tx0; tx <= tx1; ++tx)
        if (m.set.on_grid(TileKey{tx, ty})) share[TileKey{tx, ty}].push_back(static_cast<std::uint32_t>(k));
    }
  }
  // Half the bytes where the floats give the points back exactly.
  const Eigen::Vector3d& fo = m.set.index().frame.origin;
  const double hit_range = scan.model.max_range > 0.0 ? scan.model.max_range : -1.0;
  bool local = scan.evidence.empty() && !(scan.supersede_m > 0.0 && scan.model.camera_evidence);
  m.local.resize(local ? scan.points.size() : 0);
  for (std::size_t k = 0; local && k < scan.points.size(); ++k) {
    m.local[k] = to_local_float(scan.points[k], fo);
    local = local_exact(scan.points[k], m.local[k], fo, scan.origin, hit_range, m.frame_map);
  }
  // A scan without points still sets nothing; it need not travel.
  for (const auto& [key, which] : share) {
    std::string& buffer = m.buffers[key];
    const std::size_t before = buffer.size();
    if (local)
      put_local_scan(buffer, scan, m.local, which);
    else
      put_scan(buffer, scan, which);
    m.buffered += buffer.size() - before;
  }
  ++m.report.scans;
  m.report.points += scan.points.size();
  if (m.buffered > Impl::kMaxBuffered) m.flush();
}

TiledInsertReport TiledInserter::finish(const ProgressFn& progress) {
  Impl& m = *impl_;
  m.flush();
  std::vector<TileKey> keys;
  for (const auto& [key, unused] : m.buffers) {
    keys.push_back(key);
    m.spill_path(key);
  }
  // Tiles are independent: a window of them is made on the threads, then
  // written in key order on this one (its commit group renames them at the
  // end). Memory: the window's tiles, two a thread.
  const std::size_t window = 2 * std::max<std::size_t>(default_threads(), 1);
  std::vector<std::optional<OccupancyMap>> made;
  for (std::size_t begin = 0; begin < keys.size(); begin += window) {
    report_progress(progress, "writing tiles", begin, keys.size());
    const std::size_t end = std::min(keys.size(), begin + window);
    made.clear();
    made.resize(end - begin);
    parallel_for(end - begin, [&](std::size_t i) { made[i] = m.make_tile(keys[begin + i]); });
    for (std::size_t i = 0; i < made.size(); ++i) {
      if (!made[i]) continue;
      made[i]->write(m.set.tile_path(keys[begin + i]));
      made[i].reset();
      ++m.report.tiles_written;
    }
  }
  report_progress(progress, "writing tiles", keys.size(), keys.size());
  return m.report;
}

TiledInsertReport insert_cloud_files_tiled(std::optional<MapSet>& set, const std::string& dir,
                                           const std::vector<std::string>& paths, const InsertOptions& options,
                                           const NewMapOptions& new_map, double tile_edge, double margin,
                                           InsertReport& report, const ProgressFn& progress,
                                           std::optional<int> tile_row) {
  options.validate();
  const bool update = set.has_value();
  std::unique_ptr<TiledInserter> inserter;
  if (set) inserter = std::make_unique<TiledInserter>(*set, true, tile_row);
  for (std::size_t i = 0; i < paths.size(); ++i) {
    report_progress(progress, "routing clouds", i, paths.size());
    const io::PointCloud cloud = io::read_pcd(paths[i]);
    if (!set) {
      // The frame insert_cloud_files would give the one map, so that the tiles' keys are its keys.
      MapSetIndex index;
      index.resolution = new_map.resolution;
      index.tile_edge = tile_edge;
      index.margin = margin;
      index.frame.crs = new_map.crs;
      index.frame.origin = new_map.frame_origin
                               ? *new_map.frame_origin
                               : choose_frame_origin(cloud.points, sensor_origin_of(cloud, paths[i], options),
                                                     new_map.resolution);
      try {
        set = tile_row ? MapSet::join(dir, index) : MapSet::create(dir, index);
      } catch (const Error& e) {
        if (!e.file().empty()) throw;
        throw Error(paths[i], e.message());
      }
      inserter = std::make_unique<TiledInserter>(*set, false, tile_row);
    }
    inserter->add(scan_of_cloud(cloud, paths[i], options, set->index().resolution), paths[i]);
    ++report.clouds;
    report.points += cloud.points.size();
    report.dropped_nan += cloud.dropped_nan;
  }
  report_progress(progress, "routing clouds", paths.size(), paths.size());
  if (!inserter) return {};
  (void)update;
  return inserter->finish(progress);
}

}  // namespace auvsurvey::map
