// Reading and writing OctoMap .bt and .ot files.
//
// OctoMap 1.9.7 trusts its input: it reads a truncated .bt as uninitialised
// memory, accepts any resolution, recurses as deep as the data say and never
// compares an .ot's node count with its header. So the header is parsed here
// and the whole tree structure is walked (depth at most 16, every byte
// present, node count equal to the header's, log-odds finite) before OctoMap
// is given the bytes.
//
// The camera-coverage record (map/coverage.hpp) follows the tree data, where
// stock readers stop.
//
// The map frame travels in header comments, which OctoMap's own reader and
// tools (octovis, compare_octrees, bt2vrml) skip:
//   # auvsurvey frame_origin <x> <y> <z>
//   # auvsurvey crs <one line>
//   # auvsurvey version <version>, # auvsurvey command <the run's command line>
// Stock tools that write maps (convert_octree) drop them, so the frame is also
// kept in a sidecar beside the map, <stem>.frame, as GDAL keeps what a format
// cannot hold in .aux.xml. A map without the comments takes its frame from the
// sidecar; with neither, reading warns that the map is in local metres.

#include <cmath>
#include <cstring>
#include <filesystem>
#include <set>
#include <sstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/provenance.hpp"
#include "auvsurvey/core/warning.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/map/occupancy_map.hpp"
#include "auvsurvey/map/resolution.hpp"

namespace auvsurvey::map {
namespace {

const std::string kBinaryMagic = "# Octomap OcTree binary file";
const std::string kFullMagic = "# Octomap OcTree file";
constexpr unsigned kMaxDepth = 16;

struct MapHeader {
  MapFormat format = MapFormat::ot;
  std::string id;
  std::uint64_t size = 0;
  double resolution = 0.0;
  bool has_size = false, has_res = false, has_frame = false;
  MapFrame frame;
  std::size_t data_offset = 0;
};

MapHeader parse_header(const std::string& bytes, const std::string& name) {
  if (bytes.empty()) throw Error(name, "empty file, not an OctoMap map");
  MapHeader h;
  if (bytes.compare(0, kBinaryMagic.size(), kBinaryMagic) == 0)
    h.format = MapFormat::bt;
  else if (bytes.compare(0, kFullMagic.size(), kFullMagic) == 0)
    h.format = MapFormat::ot;
  else
    throw Error(name, 1, "not an OctoMap .bt or .ot file (no '# Octomap OcTree' first line)");

  std::size_t pos = 0;
  long line_no = 0;
  std::set<std::string> seen;
  while (true) {
    if (pos >= bytes.size()) throw Error(name, line_no, "map header ends before its 'data' line");
    if (line_no > 1000) throw Error(name, line_no, "map header is longer than 1000 lines");
    std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) eol = bytes.size();
    std::string line = bytes.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream in(line);
    in.imbue(std::locale::classic());
    std::string key;
    in >> key;
    if (key.empty()) continue;
    // A repeated keyword would silently override the first one.
    auto once = [&](const std::string& what) {
      if (!seen.insert(what).second) throw Error(name, line_no, "map header repeats '" + what + "'");
    };
    auto nothing_after = [&](const std::string& what) {
      std::string extra;
      if (in >> extra) throw Error(name, line_no, "unexpected '" + extra + "' after " + what);
    };
    if (key[0] == '#') {
      std::string tag, field;
      in >> tag >> field;
      if (tag != "auvsurvey") continue;
      if (field == "frame_origin") h.has_frame = true;
      if (field == "frame_origin") {
        once(field);
        std::string v[3];
        in >> v[0] >> v[1] >> v[2];
        for (int i = 0; i < 3; ++i) {
          auto d = io::parse_double(v[i]);
          // Beyond 1e9 m (past any planet) no double keeps the map's resolution.
          if (!d || !std::isfinite(*d) || std::abs(*d) > kMaxFrameOrigin)
            throw Error(name, line_no, "frame_origin needs three finite numbers of at most 1e9 m");
          h.frame.origin[i] = *d;
        }
        nothing_after("the three frame_origin numbers");
      } else if (field == "crs") {
        once(field);
        std::string rest;
        std::getline(in, rest);
        std::size_t b = rest.find_first_not_of(' ');
        h.frame.crs = b == std::string::npos ? std::string() : rest.substr(b);
      }
      continue;
    }
    std::string value;
    in >> value;
    if (key == "id" || key == "size" || key == "res" || key == "data") {
      once(key);
      nothing_after(key + " " + value);
    }
    if (key == "data") {
      h.data_offset = std::min(pos, bytes.size());
      break;
    } else if (key == "id") {
      h.id = value;
    } else if (key == "size") {
      auto v = io::parse_integer(value);
      if (!v || *v < 0) throw Error(name, line_no, "size '" + value + "' is not a node count");
      h.size = static_cast<std::uint64_t>(*v);
      h.has_size = true;
    } else if (key == "res") {
      auto v = io::parse_double(value);
      if (!v || !std::isfinite(*v) || *v < kMinResolution || *v > kMaxResolution)
        throw Error(name, line_no, "resolution '" + value + "' is not between 0.0001 and 1000 m");
      h.resolution = *v;
      h.has_res = true;
    } else {
      throw Error(name, line_no, "unknown keyword '" + key + "' in the map header");
    }
  }
  if (h.id.empty()) throw Error(name, "map header has no 'id' line");
  if (h.id != "OcTree")
    throw Error(name, "map holds an " + h.id + "; auvsurvey reads occupancy maps of type OcTree");
  if (!h.has_res) throw Error(name, "map header has no 'res' line");
  if (!h.has_size) throw Error(name, "map header has no 'size' line");
  return h;
}

// Walks the tree encoded in data[pos..) and returns its node count, throwing on
// any structural fault. Recursion is bounded by the tree depth of 16.
class TreeWalker {
 public:
  TreeWalker(const std::string& bytes, std::size_t start, const std::string& name, MapFormat format)
      : bytes_(bytes), pos_(start), name_(name), format_(format) {}

  std::uint64_t walk() {
    nodes_ = 0;
    if (format_ == MapFormat::bt)
      binary_node(0);
    else
      full_node(0);
    return nodes_;
  }
  std::size_t end() const { return pos_; }

 private:
  void need(std::size_t n) {
    if (bytes_.size() - pos_ < n)
      throw Error(name_, "truncated: the tree data end after " + std::to_string(nodes_) + " nodes");
  }

  // .bt: two bytes of 2-bit child codes (00 unknown, 01 occupied, 10 free, 11 inner).
  void binary_node(unsigned depth) {
    ++nodes_;
    need(2);
    const auto lo = static_cast<unsigned char>(bytes_[pos_]), hi = static_cast<unsigned char>(bytes_[pos_ + 1]);
    pos_ += 2;
    if (depth > 0 && lo == 0 && hi == 0)
      throw Error(name_, "inner node " + std::to_string(nodes_) + " has no children");
    for (unsigned i = 0; i < 8; ++i) {
      const unsigned byte = i < 4 ? lo : hi;
      const unsigned bit = (i % 4) * 2;
      const bool b0 = (byte >> bit) & 1u, b1 = (byte >> (bit + 1)) & 1u;
      if (!b0 && !b1) continue;
      if (depth + 1 > kMaxDepth) throw Error(name_, "tree is deeper than OctoMap's 16 levels");
      if (b0 && b1)
        binary_node(depth + 1);
      else
        ++nodes_;
    }
  }

  // .ot: a float log-odds, then one byte whose bits say which children follow.
  void full_node(unsigned depth) {
    ++nodes_;
    need(5);
    float value;
    std::memcpy(&value, bytes_.data() + pos_, 4);
    if (!std::isfinite(value)) throw Error(name_, "node " + std::to_string(nodes_) + " has a non-finite log-odds value");
    const auto children = static_cast<unsigned char>(bytes_[pos_ + 4]);
    pos_ += 5;
    if (children != 0 && depth + 1 > kMaxDepth) throw Error(name_, "tree is deeper than OctoMap's 16 levels");
    for (unsigned i = 0; i < 8; ++i)
      if ((children >> i) & 1u) full_node(depth + 1);
  }

  const std::string& bytes_;
  std::size_t pos_;
  const std::string& name_;
  MapFormat format_;
  std::uint64_t nodes_ = 0;
};

std::string header_text(MapFormat format, const MapFrame& frame, std::size_t size, double resolution) {
  std::ostringstream s;
  s << (format == MapFormat::bt ? kBinaryMagic : kFullMagic) << "\n";
  s << "# (feel free to add / change comments, but leave the first line as it is!)\n";
  s << "# auvsurvey frame_origin " << io::format_double(frame.origin.x()) << ' '
    << io::format_double(frame.origin.y()) << ' ' << io::format_double(frame.origin.z()) << "\n";
  if (!frame.crs.empty()) {
    std::string crs = frame.crs;
    for (char& c : crs)
      if (c == '\n' || c == '\r') c = ' ';
    s << "# auvsurvey crs " << crs << "\n";
  }
  // What made the map, as GeoTIFFs record it (core/provenance.hpp): the
  // version, and the command line of a tool's run (its newlines, inside
  // quoted words, as spaces: a comment is one line).
  const Provenance made_by = provenance();
  s << "# auvsurvey version " << made_by.version << "\n";
  if (!made_by.command.empty()) {
    std::string command = made_by.command;
    for (char& c : command)
      if (c == '\n' || c == '\r') c = ' ';
    s << "# auvsurvey command " << command << "\n";
  }
  s << "id OcTree\nsize " << size << "\nres " << io::format_double(resolution) << "\ndata\n";
  return s.str();
}

// What OcTree::writeBinary writes for a tree, without changing the tree or
// copying it (a copy would double the peak memory of every map written):
// writeBinary converts the tree to maximum likelihood, prunes it and writes
// two bits a child. The pruning is reproduced exactly, including prune()'s
// habit of stopping at the first depth (from the leaves up) at which no node
// collapsed.
class MaxLikelihoodBinary {
 public:
  explicit MaxLikelihoodBinary(const octomap::OcTree& tree) : tree_(tree) {
    const float threshold = tree.getOccupancyThresLog();
    occupied_bits_ = tree.getClampingThresMaxLog() >= threshold ? 0b10 : 0b01;
    free_bits_ = tree.getClampingThresMinLog() >= threshold ? 0b10 : 0b01;
    if (!tree.getRoot()) return;
    children_.reserve(tree.size() / 4);
    std::size_t pruned[17] = {};
    classify(tree.getRoot(), 0, pruned);
    for (unsigned d = tree.getTreeDepth() - 1; d > 0; --d)
      if (pruned[d] == 0) {
        stop_depth_ = d;
        break;
      }
    std::size_t next = 0;
    size_ = walk(nullptr, tree.getRoot(), 0, next);
  }

  std::size_t size() const { return size_; }

  void write(std::ostream& out) const {
    if (!tree_.getRoot()) return;
    std::size_t next = 0;
    walk(&out, tree_.getRoot(), 0, next);
  }

 private:
  enum : unsigned { kKeeps = 0, kFree = 1, kOccupied = 2 };

  unsigned leaf_class(const octomap::OcTreeNode* node) const {
    return tree_.isNodeOccupied(node) ? kOccupied : kFree;
  }

  // Post-order: the class each child of an inner node would have as a
  // maximum-likelihood leaf were every deeper prune pass run (kKeeps: it
  // stays inner), two bits a child, kept per inner node in pre-order.
  unsigned classify(const octomap::OcTreeNode* node, unsigned depth, std::size_t* pruned) {
    if (!tree_.nodeHasChildren(node)) return leaf_class(node);
    const std::size_t slot = children_.size();
    children_.push_back(0);
    unsigned codes = 0, common = kKeeps;
    bool same = true;
    for (unsigned i = 0; i < 8; ++i) {
      if (!tree_.nodeChildExists(node, i)) {
        same = false;
        continue;
      }
      const unsigned c = classify(tree_.getNodeChild(node, i), depth + 1, pruned);
      codes |= c << (2 * i);
      if (i == 0) common = c;
      else if (c != common) same = false;
    }
    children_[slot] = static_cast<std::uint16_t>(codes);
    if (!same || common == kKeeps || depth == 0) return kKeeps;
    ++pruned[depth];
    return common;
  }

  // Skips the pre-order slots of a subtree that the pruned tree lacks.
  void skip(const octomap::OcTreeNode* node, std::size_t& next) const {
    if (!tree_.nodeHasChildren(node)) return;
    ++next;
    for (unsigned i = 0; i < 8; ++i)
      if (tree_.nodeChildExists(node, i)) skip(tree_.getNodeChild(node, i), next);
  }

  // Walks the pruned tree from an inner node (or the root): writes
  // writeBinaryNode's two bytes a node when `out` is given, and returns the
  // nodes it holds.
  std::size_t walk(std::ostream* out, const octomap::OcTreeNode* node, unsigned depth, std::size_t& next) const {
    const unsigned codes = tree_.nodeHasChildren(node) ? children_[next++] : 0;
    // Bits a child: 00 unknown, 01 free, 10 occupied, 11 inner.
    unsigned bits = 0;
    for (unsigned i = 0; i < 8; ++i) {
      if (!tree_.nodeChildExists(node, i)) continue;
      const octomap::OcTreeNode* child = tree_.getNodeChild(node, i);
      unsigned c = (codes >> (2 * i)) & 3u;
      if (tree_.nodeHasChildren(child) && depth + 1 <= stop_depth_) c = kKeeps;
      bits |= (c == kKeeps ? 0b11u : (c == kOccupied ? occupied_bits_ : free_bits_)) << (2 * i);
    }
    if (out) {
      const char bytes[2] = {static_cast<char>(bits & 0xffu), static_cast<char>(bits >> 8)};
      out->write(bytes, 2);
    }
    std::size_t n = 1;
    for (unsigned i = 0; i < 8; ++i) {
      if (!tree_.nodeChildExists(node, i)) continue;
      const octomap::OcTreeNode* child = tree_.getNodeChild(node, i);
      if (((bits >> (2 * i)) & 3u) == 0b11u) {
        n += walk(out, child, depth + 1, next);
      } else {
        ++n;
        skip(child, next);
      }
    }
    return n;
  }

  const octomap::OcTree& tree_;
  std::vector<std::uint16_t> children_;  // per inner node, in pre-order
  unsigned stop_depth_ = 0;              // prune() collapses nothing at this depth or above
  std::size_t size_ = 0;
  unsigned occupied_bits_ = 0b10, free_bits_ = 0b01;
};

bool default_frame(const MapFrame& frame) { return frame.origin.isZero(0.0) && frame.crs.empty(); }

std::string one_line(std::string text) {
  for (char& c : text)
    if (c == '\n' || c == '\r') c = ' ';
  return text;
}

// The sidecar's lines: "frame_origin x y z", "crs text", "res metres"; '#' comments.
MapFrame read_sidecar(const std::string& path, double resolution) {
  // A regular file only: a FIFO in its place would block every reader of the map.
  std::istringstream in(io::read_regular_file(path, 1 << 20));
  MapFrame frame;
  bool has_origin = false;
  long line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream fields(line);
    fields.imbue(std::locale::classic());
    std::string key;
    fields >> key;
    if (key.empty() || key[0] == '#') continue;
    if (key == "frame_origin") {
      std::string v[3], extra;
      fields >> v[0] >> v[1] >> v[2] >> extra;
      for (int i = 0; i < 3; ++i) {
        auto d = io::parse_double(v[i]);
        // As in the header: beyond 1e9 m no double keeps the map's resolution.
        if (!d || !std::isfinite(*d) || std::abs(*d) > kMaxFrameOrigin || !extra.empty())
          throw Error(path, line_no, "frame_origin needs three finite numbers of at most 1e9 m");
        frame.origin[i] = *d;
      }
      has_origin = true;
    } else if (key == "crs") {
      std::string rest;
      std::getline(fields, rest);
      const std::size_t b = rest.find_first_not_of(' ');
      frame.crs = b == std::string::npos ? std::string() : rest.substr(b);
    } else if (key == "res") {
      std::string value;
      fields >> value;
      auto r = io::parse_double(value);
      if (!r || !std::isfinite(*r) || *r <= 0.0) throw Error(path, line_no, "res needs a positive number of metres");
      // The sidecar of another map of the same name (a different resolution) must not be applied.
      if (std::abs(*r - resolution) > 1e-9 * resolution)
        throw Error(path, line_no,
                    "sidecar is for a map of resolution " + value + " m, not " + io::format_double(resolution) + " m");
    } else {
      throw Error(path, line_no, "unknown keyword '" + key + "' in a map frame sidecar");
    }
  }
  if (!has_origin) throw Error(path, "map frame sidecar has no frame_origin line");
  return frame;
}

void write_sidecar(const std::string& map_path, const MapFrame& frame, double resolution) {
  const std::string path = frame_sidecar_path(map_path);
  std::error_code ec;
  if (default_frame(frame)) {
    // A stale sidecar would georeference a stock copy of this map wrongly.
    std::filesystem::remove(path, ec);
    return;
  }
  std::ostringstream s;
  s << "# auvsurvey map frame of " << io::display_name(map_path)
    << ": world = local + frame_origin, for copies written by tools that drop\n"
    << "# the map's header comments (see auvsurvey-formats(5), \"Map frame\")\n";
  s << "frame_origin " << io::format_double(frame.origin.x()) << ' ' << io::format_double(frame.origin.y()) << ' '
    << io::format_double(frame.origin.z()) << "\n";
  if (!frame.crs.empty()) s << "crs " << one_line(frame.crs) << "\n";
  s << "res " << io::format_double(resolution) << "\n";
  io::write_file_atomically(path, s.str());
}

}  // namespace

namespace {

// A read-only stream buffer over bytes that someone else owns.
class ByteStream : public std::streambuf {
 public:
  ByteStream(const char* data, std::size_t size) {
    char* p = const_cast<char*>(data);  // never written: no put area, no putback
    setg(p, p, p + size);
  }

 protected:
  int_type pbackfail(int_type) override { return traits_type::eof(); }
};

}  // namespace

std::string frame_sidecar_path(const std::string& map_path) {
  return std::filesystem::path(map_path).replace_extension(".frame").string();
}

OccupancyMap read_map_bytes(const std::string& bytes, const std::string& name) {
  MapHeader h = parse_header(bytes, name);
  OccupancyMap map(h.resolution, h.frame);
  // Bytes after the tree and the coverage record (garbage, a second tree)
  // are not what the header describes.
  // The records beside the tree, in their order: camera coverage, surface heights.
  auto read_records = [&](std::size_t at, const char* what) {
    if (map.coverage_.read(bytes, at, name)) at = map.coverage_.end();
    if (!map.heights_.read(bytes, at, name) && at != bytes.size())
      throw Error(name, std::to_string(bytes.size() - at) + " bytes after " +
                            (at == map.coverage_.end() && map.coverage_.has_record() ? "the camera-coverage record" : what));
  };
  if (h.size == 0) {
    read_records(h.data_offset, "the data line of an empty map");
    return map;
  }
  TreeWalker walker(bytes, h.data_offset, name, h.format);
  const std::uint64_t nodes = walker.walk();
  if (nodes != h.size)
    throw Error(name, "header says " + std::to_string(h.size) + " nodes, the tree data hold " + std::to_string(nodes));
  // OctoMap reads from a stream: one over the bytes already in memory, not a
  // copy of them (a map is the largest thing most tools hold).
  ByteStream view(bytes.data() + h.data_offset, walker.end() - h.data_offset);
  std::istream data(&view);
  if (h.format == MapFormat::bt)
    map.tree_->readBinaryData(data);
  else
    map.tree_->readData(data);
  if (!data || map.tree_->size() != h.size) throw Error(name, "OctoMap could not read the tree data");
  read_records(walker.end(), "the end of the tree");
  return map;
}

OccupancyMap OccupancyMap::read(const std::string& path) {
  const std::string bytes = io::read_file(path);
  OccupancyMap map = read_map_bytes(bytes, path);
  if (parse_header(bytes, path).has_frame) return map;
  const std::string sidecar = path == "-" ? std::string() : frame_sidecar_path(path);
  std::error_code ec;
  if (!sidecar.empty() && std::filesystem::exists(sidecar, ec)) {
    map.frame_ = read_sidecar(sidecar, map.resolution());
  } else {
    warn(path + ": no auvsurvey frame (no header comment" + (sidecar.empty() ? "" : ", no " + sidecar) +
         "): coordinates are local metres with no CRS; a stock tool may have dropped the georeferencing");
  }
  return map;
}

MapFormat map_format_for(const std::string& path, MapFormat fallback) {
  // Standard output and a device or FIFO (/dev/null, written through) have
  // no extension to go by.
  if (path == "-" || io::is_special_file(path)) return fallback;
  const std::string ext = io::extension(path);
  if (ext == "bt") return MapFormat::bt;
  if (ext == "ot") return MapFormat::ot;
  throw UsageError("map output " + path + " must end in .bt or .ot");
}

void OccupancyMap::write(const std::string& path, std::optional<MapFormat> format) const {
  sync();
  const MapFormat f = format ? *format : map_format_for(path);
  io::AtomicOutput out(path);
  if (f == MapFormat::bt) {
    // .bt holds the maximum-likelihood tree, as OcTree::writeBinary makes it
    // of itself; this map keeps its probabilities.
    const MaxLikelihoodBinary ml(*tree_);
    out.stream() << header_text(f, frame_, ml.size(), tree_->getResolution());
    if (ml.size() > 0) ml.write(out.stream());
  } else {
    out.stream() << header_text(f, frame_, tree_->size(), tree_->getResolution());
    if (tree_->size() > 0) tree_->writeData(out.stream());
  }
  // Written even when empty: a map without it is one a stock tool rewrote.
  coverage_.write(out.stream());
  heights_.write(out.stream());
  out.commit();
  // Only beside regular files: not for stdout, /dev/null or a pipe. Within a
  // tool's run the map is renamed into place at the end (io::CommitGroup), so
  // a map not there yet is a new regular file.
  std::error_code ec;
  const bool regular = !std::filesystem::exists(path, ec) || std::filesystem::is_regular_file(path, ec);
  if (path != "-" && regular) write_sidecar(path, frame_, resolution());
}

}  // namespace auvsurvey::map
