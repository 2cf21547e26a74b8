#include "auvsurvey/sim/tiled_raycaster.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <list>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/io/mesh.hpp"

namespace auvsurvey::sim {

namespace {

// As Raycaster: rays and meshes within 10,000 km of the mesh's centre.
constexpr double kMaxReach = 1e7;
constexpr std::size_t kMaxChunks = 65536;
// Face records a chunk buffers before they go to the spill file.
constexpr std::size_t kSpillBlock = 1024;
// A held chunk's bytes a triangle (Embree's tree, the double vertices and
// faces, the face numbers; measured: 153 MB of Embree for 16 chunks of 125 K
// triangles), and the fewest chunks held.
constexpr double kBytesPerFace = 110.0;
constexpr std::size_t kMinCached = 16;
// Vertex records a block of the vertex cache holds, and the cache's blocks.
constexpr std::size_t kVertexBlock = 4096;
constexpr std::size_t kVertexCacheBlocks = 256;

bool finite(const Eigen::Vector3d& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

std::string errno_text() { return std::strerror(errno); }

// One triangle of a chunk: its index in the mesh and its corners'.
struct FaceRecord {
  std::uint32_t face, a, b, c;
};

// The PLY layout the streaming reader accepts: binary little endian, the
// vertex element's x, y and z scalars (float or double) at fixed offsets,
// and a face element of one list (8-bit count, 32-bit indices) right after it.
struct PlyLayout {
  std::uint64_t data_start = 0;
  std::uint64_t vertices = 0, faces = 0;
  std::size_t vertex_size = 0;
  std::size_t offset[3] = {0, 0, 0};
  bool is_double[3] = {true, true, true};
  bool unsigned_count = true;
};

std::size_t scalar_size(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

// The layout, or nothing when the file is another kind the whole reader takes.
std::optional<PlyLayout> streamable_ply(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::string line;
  if (!std::getline(in, line) || line != "ply") return std::nullopt;
  const std::uint16_t probe = 1;
  unsigned char low = 0;
  std::memcpy(&low, &probe, 1);
  if (low != 1) return std::nullopt;  // a big-endian host: the whole reader swaps
  PlyLayout layout;
  bool format = false, in_vertex = false, in_face = false, face_list = false, seen_vertex = false, seen_face = false;
  bool xyz[3] = {false, false, false};
  int face_properties = 0;
  std::size_t lines = 0;
  while (std::getline(in, line)) {
    if (++lines > 10000) return std::nullopt;
    if (!line.empty() && line.back() == '\r') return std::nullopt;
    std::istringstream words(line);
    std::string w0;
    words >> w0;
    if (w0 == "end_header") {
      layout.data_start = static_cast<std::uint64_t>(in.tellg());
      if (!format || !seen_vertex || !seen_face || !face_list || face_properties != 1 || !xyz[0] || !xyz[1] || !xyz[2])
        return std::nullopt;
      return layout;
    }
    if (w0.empty() || w0 == "comment" || w0 == "obj_info") continue;
    if (w0 == "format") {
      std::string kind;
      words >> kind;
      if (kind != "binary_little_endian") return std::nullopt;
      format = true;
    } else if (w0 == "element") {
      std::string name;
      long long count = -1;
      words >> name >> count;
      if (count < 0) return std::nullopt;
      in_vertex = in_face = false;
      if (name == "vertex" && !seen_vertex) {
        in_vertex = seen_vertex = true;
        layout.vertices = static_cast<std::uint64_t>(count);
      } else if (name == "face" && seen_vertex && !seen_face) {
        in_face = seen_face = true;
        layout.faces = static_cast<std::uint64_t>(count);
      } else if (!seen_face) {
        return std::nullopt;  // another element before the faces: its records sit in between
      }
    } else if (w0 == "property") {
      std::string type, a, b, c;
      words >> type;
      if (in_vertex) {
        words >> a;
        const std::size_t size = scalar_size(type);
        if (type == "list" || size == 0) return std::nullopt;
        const int axis = a == "x" ? 0 : a == "y" ? 1 : a == "z" ? 2 : -1;
        if (axis >= 0) {
          if (size != 4 && size != 8) return std::nullopt;
          if (xyz[axis]) return std::nullopt;
          if (size == 4 && type != "float" && type != "float32") return std::nullopt;
          xyz[axis] = true;
          layout.offset[axis] = layout.vertex_size;
          layout.is_double[axis] = size == 8;
        }
        layout.vertex_size += size;
      } else if (in_face) {
        ++face_properties;
        words >> a >> b >> c;
        if (type != "list" || (c != "vertex_indices" && c != "vertex_index")) return std::nullopt;
        if (scalar_size(a) != 1 || scalar_size(b) != 4 || b == "float" || b == "float32") return std::nullopt;
        layout.unsigned_count = a == "uchar" || a == "uint8";
        face_list = true;
      }
    } else {
      return std::nullopt;
    }
  }
  return std::nullopt;
}

// A read-only file read at offsets (pread: safe from several threads).
class File {
 public:
  File() = default;
  File(const std::string& path, const std::string& name) : name_(name) {
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0) throw Error(name_, "cannot open: " + errno_text());
  }
  ~File() {
    if (fd_ >= 0) ::close(fd_);
  }
  File(const File&) = delete;
  File& operator=(const File&) = delete;
  void adopt(int fd, const std::string& name) {
    fd_ = fd;
    name_ = name;
  }
  int fd() const { return fd_; }
  // Exactly `size` bytes at `offset`, or Error (the file ends first).
  void read(void* out, std::size_t size, std::uint64_t offset, const char* what) const {
    auto* p = static_cast<char*>(out);
    while (size > 0) {
      const ssize_t got = ::pread(fd_, p, size, static_cast<off_t>(offset));
      if (got < 0 && errno == EINTR) continue;
      if (got < 0) throw Error(name_, std::string("cannot read ") + what + ": " + errno_text());
      if (got == 0) throw Error(name_, std::string("truncated binary PLY: the data end inside ") + what);
      p += got;
      size -= static_cast<std::size_t>(got);
      offset += static_cast<std::uint64_t>(got);
    }
  }

 private:
  int fd_ = -1;
  std::string name_;
};

}  // namespace

struct TiledRaycaster::Impl {
  std::string name;
  bool from_file = false;
  PlyLayout layout;
  std::unique_ptr<File> mesh_file;
  io::TriangleMesh memory;  // the whole mesh, when it was not streamed

  std::size_t vertices = 0, faces = 0;
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero(), centre = Eigen::Vector3d::Zero();
  double edge = 1.0, slack = 1e-3;
  int nx = 1, ny = 1;

  // The face lists: blocks of records in the spill file.
  std::unique_ptr<File> spill;
  std::uint64_t spill_end = 0;
  struct Block {
    std::uint64_t offset;
    std::uint32_t count;
  };
  std::vector<std::vector<Block>> blocks;  // per chunk
  std::vector<std::size_t> chunk_faces;    // per chunk

  struct Chunk {
    std::unique_ptr<Raycaster> caster;
    std::vector<std::uint32_t> faces;  // the mesh's index of each local face
  };
  struct Slot {
    std::mutex mutex;
    std::shared_ptr<const Chunk> chunk;
  };
  std::size_t cached = 16;
  mutable std::mutex mutex;
  mutable std::list<int> lru;  // most recent first
  mutable std::unordered_map<int, std::pair<std::shared_ptr<Slot>, std::list<int>::iterator>> slots;
  mutable std::atomic<std::size_t> built{0};

  // The vertex of index i, from the file's vertex records or the mesh in memory.
  Eigen::Vector3d decode(const char* record) const {
    Eigen::Vector3d v;
    for (int k = 0; k < 3; ++k) {
      if (layout.is_double[k]) {
        double d;
        std::memcpy(&d, record + layout.offset[k], 8);
        v[k] = d;
      } else {
        float f;
        std::memcpy(&f, record + layout.offset[k], 4);
        v[k] = f;
      }
    }
    return v;
  }

  int cell_x(double x) const {
    return static_cast<int>(std::clamp(std::floor((x - lo.x()) / edge), 0.0, static_cast<double>(nx - 1)));
  }
  int cell_y(double y) const {
    return static_cast<int>(std::clamp(std::floor((y - lo.y()) / edge), 0.0, static_cast<double>(ny - 1)));
  }

  void set_grid(const TiledRaycasterOptions& options) {
    const double wx = hi.x() - lo.x(), wy = hi.y() - lo.y();
    if (options.chunk_edge > 0.0) {
      edge = options.chunk_edge;
    } else {
      const double area = std::max(wx, 1e-9) * std::max(wy, 1e-9);
      const double per = static_cast<double>(std::max<std::size_t>(options.chunk_faces, 1));
      edge = std::sqrt(area * per / static_cast<double>(std::max<std::size_t>(faces, 1)));
    }
    edge = std::max({edge, std::sqrt(std::max(wx, 1e-9) * std::max(wy, 1e-9) / static_cast<double>(kMaxChunks)),
                     1e-6 * (1.0 + std::max(wx, wy))});
    nx = std::max(1, static_cast<int>(std::ceil(wx / edge)));
    ny = std::max(1, static_cast<int>(std::ceil(wy / edge)));
    while (static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) > kMaxChunks) {
      edge *= 1.25;
      nx = std::max(1, static_cast<int>(std::ceil(wx / edge)));
      ny = std::max(1, static_cast<int>(std::ceil(wy / edge)));
    }
    // Triangles within this of a chunk go to it too: the float ray Embree
    // traces lies within a fraction of a millimetre of the double one.
    slack = 1e-3 + 1e-7 * std::max({std::abs(lo.x()), std::abs(lo.y()), std::abs(hi.x()), std::abs(hi.y())});
    blocks.assign(static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny), {});
    chunk_faces.assign(blocks.size(), 0);
  }

  void open_spill(const std::string& dir_option) {
    std::string dir = dir_option;
    if (dir.empty()) {
      const char* tmp = std::getenv("TMPDIR");
      dir = tmp && *tmp ? tmp : "/tmp";
    }
    std::string pattern = dir + "/auvsurvey-chunks-XXXXXX";
    std::vector<char> buffer(pattern.begin(), pattern.end());
    buffer.push_back('\0');
    const int fd = ::mkstemp(buffer.data());
    if (fd < 0) throw Error(dir, "cannot make a temporary file for the terrain's chunks: " + errno_text());
    ::unlink(buffer.data());  // gone with the descriptor
    spill = std::make_unique<File>();
    spill->adopt(fd, buffer.data());
  }

  void write_block(std::size_t chunk, const std::vector<FaceRecord>& records) {
    const std::size_t bytes = records.size() * sizeof(FaceRecord);
    const char* p = reinterpret_cast<const char*>(records.data());
    std::size_t left = bytes;
    std::uint64_t at = spill_end;
    while (left > 0) {
      const ssize_t put = ::pwrite(spill->fd(), p, left, static_cast<off_t>(at));
      if (put < 0 && errno == EINTR) continue;
      if (put <= 0) throw Error("the terrain's chunk file", "write failed: " + errno_text());
      p += put;
      left -= static_cast<std::size_t>(put);
      at += static_cast<std::uint64_t>(put);
    }
    blocks[chunk].push_back({spill_end, static_cast<std::uint32_t>(records.size())});
    spill_end += bytes;
  }

  // Sorts every face into the chunks its box meets; vertex(i) gives corners.
  template <class VertexFn, class FaceFn>
  void bucket(const VertexFn& vertex, const FaceFn& next_face) {
    std::vector<std::vector<FaceRecord>> buffers(blocks.size());
    for (std::size_t f = 0; f < faces; ++f) {
      const Eigen::Vector3i corners = next_face(f);
      for (int k = 0; k < 3; ++k)
        if (corners[k] < 0 || static_cast<std::size_t>(corners[k]) >= vertices) throw Error("mesh face index out of range");
      const Eigen::Vector3d a = vertex(corners[0]), b = vertex(corners[1]), c = vertex(corners[2]);
      const double x0 = std::min({a.x(), b.x(), c.x()}) - slack, x1 = std::max({a.x(), b.x(), c.x()}) + slack;
      const double y0 = std::min({a.y(), b.y(), c.y()}) - slack, y1 = std::max({a.y(), b.y(), c.y()}) + slack;
      const int cx0 = cell_x(x0), cx1 = cell_x(x1), cy0 = cell_y(y0), cy1 = cell_y(y1);
      const FaceRecord record{static_cast<std::uint32_t>(f), static_cast<std::uint32_t>(corners[0]),
                              static_cast<std::uint32_t>(corners[1]), static_cast<std::uint32_t>(corners[2])};
      for (int cy = cy0; cy <= cy1; ++cy)
        for (int cx = cx0; cx <= cx1; ++cx) {
          const std::size_t chunk = static_cast<std::size_t>(cy) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(cx);
          buffers[chunk].push_back(record);
          ++chunk_faces[chunk];
          if (buffers[chunk].size() == kSpillBlock) {
            write_block(chunk, buffers[chunk]);
            buffers[chunk].clear();
          }
        }
    }
    for (std::size_t chunk = 0; chunk < buffers.size(); ++chunk)
      if (!buffers[chunk].empty()) write_block(chunk, buffers[chunk]);
  }

  void check_extent() {
    if (vertices > static_cast<std::size_t>(std::numeric_limits<int>::max()) ||
        faces > static_cast<std::size_t>(std::numeric_limits<unsigned>::max() / 2))
      throw Error("mesh too large for the ray caster");
    if (vertices > 0) centre = 0.5 * (lo + hi);
    if (vertices > 0 && !((hi - lo).maxCoeff() <= 2.0 * kMaxReach)) throw Error("mesh spans more than 20,000 km");
  }

  // The scenes held: as asked, or as many as the byte budget holds.
  void size_cache(const TiledRaycasterOptions& options) {
    if (options.cached_chunks > 0) {
      cached = options.cached_chunks;
      return;
    }
    std::size_t used = 0, records = 0;
    for (std::size_t n : chunk_faces)
      if (n > 0) {
        ++used;
        records += n;
      }
    const double per_chunk = used > 0 ? static_cast<double>(records) / static_cast<double>(used) * kBytesPerFace : 1.0;
    cached = std::max<std::size_t>(
        kMinCached, static_cast<std::size_t>(std::min(1e9, static_cast<double>(options.cache_bytes) / per_chunk)));
  }

  // Once the box is known: its checks, the chunk grid over it, the spill file.
  void lay_out_chunks(const TiledRaycasterOptions& options) {
    check_extent();
    if (vertices == 0) lo = hi = Eigen::Vector3d::Zero();
    set_grid(options);
    open_spill(options.spill_dir);
  }

  void from_memory(const TiledRaycasterOptions& options) {
    vertices = memory.vertices.size();
    faces = memory.faces.size();
    lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    hi = -lo;
    for (const auto& v : memory.vertices) {
      if (!finite(v)) throw Error("mesh vertex is not finite");
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    lay_out_chunks(options);
    bucket([&](int i) { return memory.vertices[static_cast<std::size_t>(i)]; },
           [&](std::size_t f) { return memory.faces[f]; });
  }

  // One pass over the vertex records (the box and its centre), one over the
  // faces (into chunks), the vertices read through a small block cache.
  void from_ply(const TiledRaycasterOptions& options) {
    vertices = layout.vertices;
    faces = layout.faces;
    const std::uint64_t vertex_bytes = layout.vertices * layout.vertex_size;
    lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    hi = -lo;
    {
      std::vector<char> buffer(layout.vertex_size * kVertexBlock);
      for (std::uint64_t i = 0; i < layout.vertices; i += kVertexBlock) {
        const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(kVertexBlock, layout.vertices - i));
        mesh_file->read(buffer.data(), n * layout.vertex_size, layout.data_start + i * layout.vertex_size,
                       "the vertex records");
        for (std::size_t k = 0; k < n; ++k) {
          const Eigen::Vector3d v = decode(buffer.data() + k * layout.vertex_size);
          if (!finite(v)) throw Error(name, "vertex " + std::to_string(i + k) + " has a non-finite coordinate");
          lo = lo.cwiseMin(v);
          hi = hi.cwiseMax(v);
        }
      }
    }
    lay_out_chunks(options);

    // Vertex blocks, direct mapped: a grid mesh's faces reach two rows of vertices.
    struct CacheBlock {
      std::uint64_t index = std::numeric_limits<std::uint64_t>::max();
      std::vector<char> bytes;
    };
    std::vector<CacheBlock> cache(kVertexCacheBlocks);
    auto vertex = [&](int i) {
      const std::uint64_t block = static_cast<std::uint64_t>(i) / kVertexBlock;
      CacheBlock& slot = cache[block % kVertexCacheBlocks];
      if (slot.index != block) {
        const std::uint64_t first = block * kVertexBlock;
        const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(kVertexBlock, layout.vertices - first));
        slot.bytes.resize(n * layout.vertex_size);
        mesh_file->read(slot.bytes.data(), slot.bytes.size(), layout.data_start + first * layout.vertex_size,
                       "the vertex records");
        slot.index = block;
      }
      return decode(slot.bytes.data() + (static_cast<std::uint64_t>(i) - block * kVertexBlock) * layout.vertex_size);
    };
    // Faces in order: 13 bytes each, read in large pieces.
    std::vector<char> faces_buffer(std::size_t{13} << 16);
    std::size_t in_buffer = 0, at = 0;
    std::uint64_t next_offset = layout.data_start + vertex_bytes;
    auto next_face = [&](std::size_t f) {
      if (at == in_buffer) {
        const std::uint64_t left = (layout.faces - f) * 13;
        in_buffer = static_cast<std::size_t>(std::min<std::uint64_t>(faces_buffer.size(), left));
        mesh_file->read(faces_buffer.data(), in_buffer, next_offset, "the face records");
        next_offset += in_buffer;
        at = 0;
      }
      const char* p = faces_buffer.data() + at;
      if (static_cast<unsigned char>(p[0]) != 3) throw std::range_error("not a triangle");
      std::int32_t idx[3];
      std::memcpy(idx, p + 1, 12);
      at += 13;
      return Eigen::Vector3i(idx[0], idx[1], idx[2]);
    };
    bucket(vertex, next_face);
  }

  std::shared_ptr<const Chunk> build(int chunk) const {
    std::vector<FaceRecord> records(chunk_faces[static_cast<std::size_t>(chunk)]);
    std::size_t at = 0;
    for (const Block& b : blocks[static_cast<std::size_t>(chunk)]) {
      spill->read(records.data() + at, b.count * sizeof(FaceRecord), b.offset, "the chunk file");
      at += b.count;
    }
    std::vector<std::uint32_t> ids;
    ids.reserve(records.size() * 3);
    for (const auto& r : records) ids.insert(ids.end(), {r.a, r.b, r.c});
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    io::TriangleMesh local;
    local.vertices.resize(ids.size());
    if (from_file) {
      // Runs of consecutive indices are read at once (a grid mesh's rows).
      std::vector<char> bytes;
      for (std::size_t i = 0; i < ids.size();) {
        std::size_t j = i + 1;
        while (j < ids.size() && ids[j] == ids[j - 1] + 1) ++j;
        bytes.resize((j - i) * layout.vertex_size);
        mesh_file->read(bytes.data(), bytes.size(), layout.data_start + std::uint64_t{ids[i]} * layout.vertex_size,
                       "the vertex records");
        for (std::size_t k = i; k < j; ++k) local.vertices[k] = decode(bytes.data() + (k - i) * layout.vertex_size);
        i = j;
      }
    } else {
      for (std::size_t k = 0; k < ids.size(); ++k) local.vertices[k] = memory.vertices[ids[k]];
    }
    auto local_index = [&](std::uint32_t id) {
      return static_cast<int>(std::lower_bound(ids.begin(), ids.end(), id) - ids.begin());
    };
    // The records are in the mesh's face order (bucket visits faces in order
    // and a chunk's blocks are read in the order written): the tie rule needs
    // a chunk's local order to be the mesh's.
    auto out = std::make_shared<Chunk>();
    local.faces.reserve(records.size());
    out->faces.reserve(records.size());
    for (const auto& r : records) {
      local.faces.emplace_back(local_index(r.a), local_index(r.b), local_index(r.c));
      out->faces.push_back(r.face);
    }
    out->caster = std::make_unique<Raycaster>(local, centre);
    ++built;
    return out;
  }

  std::shared_ptr<const Chunk> get(int chunk) const {
    std::shared_ptr<Slot> slot;
    {
      std::lock_guard<std::mutex> lock(mutex);
      auto found = slots.find(chunk);
      if (found != slots.end()) {
        lru.splice(lru.begin(), lru, found->second.second);
        slot = found->second.first;
      } else {
        lru.push_front(chunk);
        slot = std::make_shared<Slot>();
        slots.emplace(chunk, std::make_pair(slot, lru.begin()));
        while (slots.size() > cached) {
          slots.erase(lru.back());
          lru.pop_back();
        }
      }
    }
    std::lock_guard<std::mutex> lock(slot->mutex);
    if (!slot->chunk) slot->chunk = build(chunk);
    return slot->chunk;
  }

  // The chunks a call has used, so that one ping's rays take the lock once a chunk.
  using Local = std::vector<std::pair<int, std::shared_ptr<const Chunk>>>;

  std::optional<Hit> cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double max_range,
                          Local& local) const {
    if (!finite(origin) || !finite(direction)) throw Error("ray origin or direction is not finite");
    const double length = direction.norm();
    if (!(length > 0.0)) throw Error("ray direction has zero length");
    const Eigen::Vector3d dir = direction / length;
    if (!((origin - centre).cwiseAbs().maxCoeff() <= kMaxReach))
      throw Error("ray origin (" + human_number(origin.x()) + ", " + human_number(origin.y()) + ", " +
                  human_number(origin.z()) + ") is more than 10,000 km from the terrain");
    if (faces == 0) return std::nullopt;
    // The ray's stretch over the mesh's box (grown by the slack), in XY.
    // (Past max_range by Embree's float rounding of it, and a little more.)
    double t0 = 0.0, t1 = max_range > 0.0 ? max_range * (1.0 + 1e-6) + slack : std::numeric_limits<double>::infinity();
    for (int k = 0; k < 2; ++k) {
      const double a = lo[k] - slack, b = hi[k] + slack;
      if (dir[k] == 0.0) {
        if (origin[k] < a || origin[k] > b) return std::nullopt;
        continue;
      }
      double ta = (a - origin[k]) / dir[k], tb = (b - origin[k]) / dir[k];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    if (t0 > t1) return std::nullopt;
    const Eigen::Vector3d start = origin + t0 * dir;
    int cx = cell_x(start.x()), cy = cell_y(start.y());
    const int sx = dir.x() > 0.0 ? 1 : dir.x() < 0.0 ? -1 : 0;
    const int sy = dir.y() > 0.0 ? 1 : dir.y() < 0.0 ? -1 : 0;
    const double inf = std::numeric_limits<double>::infinity();
    auto boundary = [&](int c, int s, int k) {
      return s == 0 ? inf : (lo[k] + static_cast<double>(c + (s > 0 ? 1 : 0)) * edge - origin[k]) / dir[k];
    };
    double tx = boundary(cx, sx, 0), ty = boundary(cy, sy, 1);
    const double dx = sx == 0 ? inf : edge / std::abs(dir.x()), dy = sy == 0 ? inf : edge / std::abs(dir.y());
    std::optional<Hit> best;
    double enter = t0;
    for (;;) {
      // A hit in a later chunk lies past its entry: the nearest found is final
      // once it lies well before it (the float distance's error and more).
      if (best && static_cast<double>(best->traced_distance) < enter - 1e-3 * (1.0 + enter)) break;
      const int chunk = cy * nx + cx;
      if (chunk_faces[static_cast<std::size_t>(chunk)] > 0) {
        const Chunk* c = nullptr;
        for (const auto& [id, held] : local)
          if (id == chunk) c = held.get();
        if (!c) {
          local.emplace_back(chunk, get(chunk));
          c = local.back().second.get();
        }
        if (auto hit = c->caster->cast(origin, direction, max_range)) {  // normalised as one scene does
          // Raycaster's tie rule across chunks: the nearest float distance,
          // then the lowest face of the whole mesh. A chunk's faces keep the
          // mesh's order (build), so its own choice is the lowest there too.
          hit->face = static_cast<int>(c->faces[static_cast<std::size_t>(hit->face)]);
          if (!best || hit->traced_distance < best->traced_distance ||
              (hit->traced_distance == best->traced_distance && hit->face < best->face))
            best = hit;
        }
      }
      const double exit = std::min(tx, ty);
      if (!(exit <= t1) || !std::isfinite(exit)) break;
      if (tx <= ty) {
        cx += sx;
        enter = tx;
        tx += dx;
      } else {
        cy += sy;
        enter = ty;
        ty += dy;
      }
      if (cx < 0 || cx >= nx || cy < 0 || cy >= ny) break;
    }
    return best;
  }
};

TiledRaycaster::TiledRaycaster(const std::string& mesh_path, const TiledRaycasterOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.name = display_name(mesh_path);
  if (const auto layout = streamable_ply(mesh_path)) {
    m.layout = *layout;
    m.from_file = true;
    m.mesh_file = std::make_unique<File>(mesh_path, m.name);
    try {
      m.from_ply(options);
      m.size_cache(options);
      return;
    } catch (const std::range_error&) {
      // A polygon that is not a triangle: read_mesh fans it; read the file whole.
      m.from_file = false;
      m.blocks.clear();
      m.chunk_faces.clear();
      m.spill_end = 0;
      m.spill.reset();
      m.mesh_file.reset();
    }
  }
  m.memory = io::read_mesh(mesh_path);
  m.from_memory(options);
  m.size_cache(options);
}

TiledRaycaster::TiledRaycaster(const io::TriangleMesh& mesh, const TiledRaycasterOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->name = "mesh";
  impl_->memory = mesh;
  impl_->from_memory(options);
  impl_->size_cache(options);
}

TiledRaycaster::~TiledRaycaster() = default;

std::optional<Hit> TiledRaycaster::cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                        double max_range) const {
  Impl::Local local;
  return impl_->cast(origin, direction, max_range, local);
}

std::vector<std::optional<Hit>> TiledRaycaster::cast_many(const std::vector<Eigen::Vector3d>& origins,
                                                          const std::vector<Eigen::Vector3d>& directions,
                                                          double max_range) const {
  if (origins.size() != directions.size() && origins.size() != 1)
    throw Error("cast_many: " + std::to_string(origins.size()) + " origins for " +
                std::to_string(directions.size()) + " directions");
  Impl::Local local;
  std::vector<std::optional<Hit>> hits;
  hits.reserve(directions.size());
  for (std::size_t i = 0; i < directions.size(); ++i)
    hits.push_back(impl_->cast(origins.size() == 1 ? origins[0] : origins[i], directions[i], max_range, local));
  return hits;
}

double TiledRaycaster::chunk_edge() const { return impl_->edge; }
void TiledRaycaster::bounds(Eigen::Vector3d& lo, Eigen::Vector3d& hi) const {
  lo = impl_->lo;
  hi = impl_->hi;
}
std::size_t TiledRaycaster::chunk_count() const {
  return static_cast<std::size_t>(
      std::count_if(impl_->chunk_faces.begin(), impl_->chunk_faces.end(), [](std::size_t n) { return n > 0; }));
}
std::size_t TiledRaycaster::chunks_built() const { return impl_->built.load(); }
std::size_t TiledRaycaster::face_count() const { return impl_->faces; }
bool TiledRaycaster::streamed() const { return impl_->from_file; }

}  // namespace auvsurvey::sim
