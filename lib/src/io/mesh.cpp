#include "auvsurvey/io/mesh.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <string_view>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/io/file.hpp"

namespace auvsurvey::io {
namespace {

// A polygon may not have more corners than this; real meshes have 3 or 4, and
// the cap keeps a corrupt count from producing a huge fan.
constexpr std::uint64_t kMaxPolygonCorners = 1024;
// No element may claim more records than this, whatever the file size says.
constexpr std::uint64_t kMaxElementCount = std::uint64_t{1} << 31;

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) words.push_back(line.substr(i, j - i));
    i = j;
  }
  return words;
}

// Line-by-line reading with line numbers, for the text formats and PLY headers.
class LineReader {
 public:
  LineReader(const std::string& bytes, std::size_t start = 0) : bytes_(bytes), pos_(start) {}
  bool next(std::string_view& line) {
    if (pos_ >= bytes_.size()) return false;
    std::size_t eol = bytes_.find('\n', pos_);
    if (eol == std::string::npos) eol = bytes_.size();
    line = std::string_view(bytes_).substr(pos_, eol - pos_);
    pos_ = eol + 1;
    ++line_;
    return true;
  }
  long line() const { return line_; }
  std::size_t position() const { return std::min(pos_, bytes_.size()); }

 private:
  const std::string& bytes_;
  std::size_t pos_;
  long line_ = 0;
};

double parse_coordinate(const std::string& name, long line, std::string_view text) {
  auto v = parse_double(text);
  if (!v) throw Error(name, line, "'" + std::string(text) + "' is not a number");
  if (!std::isfinite(*v)) throw Error(name, line, "non-finite vertex coordinate '" + std::string(text) + "'");
  return *v;
}

long long parse_index(const std::string& name, long line, std::string_view text) {
  auto v = parse_integer(text);
  if (!v) throw Error(name, line, "'" + std::string(text) + "' is not an integer");
  return *v;
}

void check_vertex(const std::string& name, long line, const Eigen::Vector3d& v) {
  if (!v.allFinite()) throw Error(name, line, "non-finite vertex coordinate");
}

void add_polygon(TriangleMesh& mesh, const std::vector<long long>& corners, const std::string& name, long line) {
  if (corners.size() < 3) throw Error(name, line, "a face needs at least 3 corners, this one has " + std::to_string(corners.size()));
  const long long n = static_cast<long long>(mesh.vertices.size());
  for (long long c : corners)
    if (c < 0 || c >= n)
      throw Error(name, line, "face index " + std::to_string(c) + " is outside the " + std::to_string(n) + " vertices");
  for (std::size_t k = 1; k + 1 < corners.size(); ++k)
    mesh.faces.emplace_back(static_cast<int>(corners[0]), static_cast<int>(corners[k]), static_cast<int>(corners[k + 1]));
}

// ---------------------------------------------------------------- PLY

enum class PlyFormat { ascii, binary_le, binary_be };
enum class Scalar { none, i8, u8, i16, u16, i32, u32, f32, f64 };
// What a vertex property means to us; everything else is read and skipped.
enum class Role { other, x, y, z, red, green, blue };

struct PlyProperty {
  std::string name;
  Scalar type = Scalar::none;        // scalar type, or the item type of a list
  Scalar count_type = Scalar::none;  // not none for a list
  Role role = Role::other;
  bool is_list() const { return count_type != Scalar::none; }
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

Scalar ply_scalar(std::string_view t) {
  if (t == "char" || t == "int8") return Scalar::i8;
  if (t == "uchar" || t == "uint8") return Scalar::u8;
  if (t == "short" || t == "int16") return Scalar::i16;
  if (t == "ushort" || t == "uint16") return Scalar::u16;
  if (t == "int" || t == "int32") return Scalar::i32;
  if (t == "uint" || t == "uint32") return Scalar::u32;
  if (t == "float" || t == "float32") return Scalar::f32;
  if (t == "double" || t == "float64") return Scalar::f64;
  return Scalar::none;
}

std::size_t scalar_size(Scalar s) {
  switch (s) {
    case Scalar::i8: case Scalar::u8: return 1;
    case Scalar::i16: case Scalar::u16: return 2;
    case Scalar::i32: case Scalar::u32: case Scalar::f32: return 4;
    case Scalar::f64: return 8;
    case Scalar::none: return 0;
  }
  return 0;
}

bool host_is_little_endian() {
  const std::uint16_t one = 1;
  unsigned char first;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

// Names the record being read, for messages; built only when one is needed.
struct Where {
  const std::string* element;
  std::uint64_t index;
  std::string text() const { return *element + " " + std::to_string(index); }
};

// Reads binary PLY values, bounds-checked against the end of the data.
class BinaryReader {
 public:
  BinaryReader(const std::string& bytes, std::size_t pos, bool big_endian, const std::string& name)
      : bytes_(bytes), pos_(pos), swap_(big_endian == host_is_little_endian()), name_(name) {}

  double read(Scalar type, const Where& where) {
    const std::size_t size = scalar_size(type);
    if (bytes_.size() - pos_ < size) throw Error(name_, "truncated binary PLY: the data end inside " + where.text());
    unsigned char raw[8];
    std::memcpy(raw, bytes_.data() + pos_, size);
    pos_ += size;
    if (swap_) std::reverse(raw, raw + size);
    switch (type) {
      case Scalar::i8: { std::int8_t v; std::memcpy(&v, raw, 1); return v; }
      case Scalar::u8: { std::uint8_t v; std::memcpy(&v, raw, 1); return v; }
      case Scalar::i16: { std::int16_t v; std::memcpy(&v, raw, 2); return v; }
      case Scalar::u16: { std::uint16_t v; std::memcpy(&v, raw, 2); return v; }
      case Scalar::i32: { std::int32_t v; std::memcpy(&v, raw, 4); return v; }
      case Scalar::u32: { std::uint32_t v; std::memcpy(&v, raw, 4); return v; }
      case Scalar::f32: { float v; std::memcpy(&v, raw, 4); return v; }
      case Scalar::f64: { double v; std::memcpy(&v, raw, 8); return v; }
      case Scalar::none: break;
    }
    return 0.0;
  }

 private:
  const std::string& bytes_;
  std::size_t pos_;
  bool swap_;
  const std::string& name_;
};

std::uint32_t pack_rgb(double r, double g, double b) {
  auto c = [](double v) { return static_cast<std::uint32_t>(std::clamp(v, 0.0, 255.0)); };
  return (c(r) << 16) | (c(g) << 8) | c(b);
}

TriangleMesh read_ply(const std::string& bytes, const std::string& name) {
  LineReader lines(bytes);
  std::string_view line;
  lines.next(line);  // "ply", checked by the caller
  PlyFormat format = PlyFormat::ascii;
  bool have_format = false;
  std::vector<PlyElement> elements;
  for (;;) {
    if (!lines.next(line)) throw Error(name, lines.line(), "PLY header has no end_header line");
    if (line.find('\0') != std::string_view::npos) throw Error(name, lines.line(), "binary data inside the PLY header");
    auto w = split_words(line);
    if (w.empty()) continue;
    if (w[0] == "end_header") break;
    if (w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "format") {
      if (w.size() != 3) throw Error(name, lines.line(), "malformed PLY format line");
      if (w[1] == "ascii") format = PlyFormat::ascii;
      else if (w[1] == "binary_little_endian") format = PlyFormat::binary_le;
      else if (w[1] == "binary_big_endian") format = PlyFormat::binary_be;
      else throw Error(name, lines.line(), "unknown PLY format '" + std::string(w[1]) + "'");
      have_format = true;
    } else if (w[0] == "element") {
      if (w.size() != 3) throw Error(name, lines.line(), "malformed PLY element line");
      auto count = parse_integer(w[2]);
      if (!count || *count < 0 || static_cast<std::uint64_t>(*count) > kMaxElementCount)
        throw Error(name, lines.line(), "element count '" + std::string(w[2]) + "' is not a count between 0 and " +
                                            std::to_string(kMaxElementCount));
      elements.push_back({std::string(w[1]), static_cast<std::uint64_t>(*count), {}});
    } else if (w[0] == "property") {
      if (elements.empty()) throw Error(name, lines.line(), "PLY property before any element");
      PlyProperty p;
      std::string_view type;
      if (w.size() == 5 && w[1] == "list") {
        p.count_type = ply_scalar(w[2]);
        type = w[3];
        p.name = std::string(w[4]);
        if (p.count_type == Scalar::none || p.count_type == Scalar::f32 || p.count_type == Scalar::f64)
          throw Error(name, lines.line(), "PLY list count type '" + std::string(w[2]) + "' is not an integer type");
      } else if (w.size() == 3) {
        type = w[1];
        p.name = std::string(w[2]);
      } else {
        throw Error(name, lines.line(), "malformed PLY property line");
      }
      p.type = ply_scalar(type);
      if (p.type == Scalar::none) throw Error(name, lines.line(), "unknown PLY type '" + std::string(type) + "'");
      if (!p.is_list()) {
        if (p.name == "x") p.role = Role::x;
        else if (p.name == "y") p.role = Role::y;
        else if (p.name == "z") p.role = Role::z;
        else if (p.name == "red" || p.name == "r") p.role = Role::red;
        else if (p.name == "green" || p.name == "g") p.role = Role::green;
        else if (p.name == "blue" || p.name == "b") p.role = Role::blue;
      }
      elements.back().properties.push_back(p);
    } else {
      throw Error(name, lines.line(), "unknown PLY header keyword '" + std::string(w[0]) + "'");
    }
  }
  if (!have_format) throw Error(name, "PLY header has no format line");
  const std::size_t data_start = lines.position();
  const std::size_t data_bytes = bytes.size() - data_start;

  // Every record takes at least this many bytes, so a count the file cannot
  // hold is refused before anything is allocated.
  for (const auto& e : elements) {
    std::uint64_t min_record = 0;
    for (const auto& p : e.properties)
      min_record += format == PlyFormat::ascii ? 2 : scalar_size(p.is_list() ? p.count_type : p.type);
    if (min_record > 0 && e.count > data_bytes / min_record)
      throw Error(name, "PLY element '" + e.name + "' claims " + std::to_string(e.count) +
                            " records, more than the file's " + std::to_string(data_bytes) + " data bytes can hold");
  }

  int vertex_elements = 0;
  for (const auto& e : elements) {
    if (e.name != "vertex") continue;
    ++vertex_elements;
    bool x = false, y = false, z = false;
    for (const auto& p : e.properties) {
      x |= p.role == Role::x;
      y |= p.role == Role::y;
      z |= p.role == Role::z;
    }
    if (!x || !y || !z) throw Error(name, "PLY vertex element lacks an x, y or z property");
  }
  if (vertex_elements == 0) throw Error(name, "PLY file has no vertex element");
  if (vertex_elements > 1) throw Error(name, "PLY file has two vertex elements");

  const bool binary = format != PlyFormat::ascii;
  BinaryReader bin(bytes, data_start, format == PlyFormat::binary_be, name);
  LineReader text(bytes, data_start);
  const long header_lines = lines.line();
  std::vector<std::string_view> words;
  std::size_t word = 0;
  // Text PLY: values are whitespace separated; a record normally sits on one
  // line, but only the value order is significant.
  auto next_text = [&](const Where& where) -> std::string_view {
    while (word >= words.size()) {
      std::string_view l;
      if (!text.next(l)) throw Error(name, header_lines + text.line(), "PLY data end inside " + where.text());
      words = split_words(l);
      word = 0;
    }
    return words[word++];
  };
  auto line_now = [&] { return binary ? 0L : header_lines + text.line(); };
  auto read_value = [&](Scalar type, const Where& where) -> double {
    if (binary) return bin.read(type, where);
    std::string_view t = next_text(where);
    auto v = parse_double(t);
    if (!v) throw Error(name, line_now(), "'" + std::string(t) + "' is not a number");
    return *v;
  };
  auto read_count = [&](Scalar type, const Where& where) -> std::uint64_t {
    double v = read_value(type, where);
    if (!(v >= 0) || v != std::floor(v) || v > static_cast<double>(kMaxPolygonCorners))
      throw Error(name, line_now(), where.text() + ": list length " + format_double(v) + " is not between 0 and " +
                                        std::to_string(kMaxPolygonCorners));
    return static_cast<std::uint64_t>(v);
  };
  auto skip_list = [&](const PlyProperty& p, const Where& where) {
    const std::uint64_t n = read_count(p.count_type, where);
    for (std::uint64_t k = 0; k < n; ++k) read_value(p.type, where);
  };

  TriangleMesh mesh;
  std::vector<long long> corners;
  for (const auto& e : elements) {
    if (e.name == "vertex") {
      mesh.vertices.reserve(e.count);
      bool colored = false;
      for (const auto& p : e.properties) colored |= p.role == Role::red;
      if (colored) mesh.colors.reserve(e.count);
      for (std::uint64_t i = 0; i < e.count; ++i) {
        const Where where{&e.name, i};
        Eigen::Vector3d v(NAN, NAN, NAN);
        double rgb[3] = {0, 0, 0};
        for (const auto& p : e.properties) {
          if (p.is_list()) {
            skip_list(p, where);
            continue;
          }
          const double value = read_value(p.type, where);
          switch (p.role) {
            case Role::x: v.x() = value; break;
            case Role::y: v.y() = value; break;
            case Role::z: v.z() = value; break;
            case Role::red: rgb[0] = value; break;
            case Role::green: rgb[1] = value; break;
            case Role::blue: rgb[2] = value; break;
            case Role::other: break;
          }
        }
        if (!v.allFinite()) throw Error(name, line_now(), where.text() + " has a non-finite coordinate");
        mesh.vertices.push_back(v);
        if (colored) mesh.colors.push_back(pack_rgb(rgb[0], rgb[1], rgb[2]));
      }
    } else if (e.name == "face") {
      int list_index = -1;
      for (std::size_t k = 0; k < e.properties.size(); ++k)
        if (e.properties[k].is_list() &&
            (e.properties[k].name == "vertex_indices" || e.properties[k].name == "vertex_index"))
          list_index = static_cast<int>(k);
      if (list_index < 0 && e.count > 0) throw Error(name, "PLY face element has no vertex_indices list");
      if (list_index >= 0 && (e.properties[list_index].type == Scalar::f32 || e.properties[list_index].type == Scalar::f64))
        throw Error(name, "PLY vertex_indices are of a floating-point type, not an integer type");
      mesh.faces.reserve(mesh.faces.size() + e.count);
      for (std::uint64_t i = 0; i < e.count; ++i) {
        const Where where{&e.name, i};
        for (std::size_t k = 0; k < e.properties.size(); ++k) {
          const auto& p = e.properties[k];
          if (!p.is_list()) {
            read_value(p.type, where);
            continue;
          }
          if (static_cast<int>(k) != list_index) {
            skip_list(p, where);
            continue;
          }
          const std::uint64_t n = read_count(p.count_type, where);
          corners.clear();
          for (std::uint64_t c = 0; c < n; ++c) {
            const double idx = read_value(p.type, where);
            if (idx != std::floor(idx) || !std::isfinite(idx))
              throw Error(name, line_now(), where.text() + ": index " + format_double(idx) + " is not an integer");
            corners.push_back(static_cast<long long>(std::clamp(idx, -1.0, 9.0e18)));
          }
          // A face element before the vertex element meets no vertices: its indices fail here.
          add_polygon(mesh, corners, name, line_now());
        }
      }
    } else {
      for (std::uint64_t i = 0; i < e.count; ++i) {
        const Where where{&e.name, i};
        for (const auto& p : e.properties) {
          if (p.is_list()) skip_list(p, where);
          else read_value(p.type, where);
        }
      }
    }
  }
  return mesh;
}

// ---------------------------------------------------------------- OFF

TriangleMesh read_off(const std::string& bytes, const std::string& name) {
  LineReader lines(bytes);
  std::vector<std::string_view> words;
  std::size_t word = 0;
  auto next_word = [&](const std::string& what) -> std::string_view {
    std::string_view l;
    while (word >= words.size()) {
      if (!lines.next(l)) throw Error(name, lines.line(), "OFF file ends inside " + what);
      std::size_t hash = l.find('#');
      if (hash != std::string_view::npos) l = l.substr(0, hash);
      words = split_words(l);
      word = 0;
    }
    return words[word++];
  };
  std::string_view magic = next_word("the header");
  const bool colored_header = magic == "COFF";
  if (magic != "OFF" && magic != "COFF")
    throw Error(name, lines.line(), "not an OFF file (" + std::string(magic) + ")");
  // Only the first line's words are the magic: a count may follow it on the same line.
  auto parse_count = [&](const std::string& what) -> std::uint64_t {
    std::string_view t = next_word(what);
    auto v = parse_integer(t);
    if (!v || *v < 0 || static_cast<std::uint64_t>(*v) > kMaxElementCount)
      throw Error(name, lines.line(), what + " '" + std::string(t) + "' is not a count");
    return static_cast<std::uint64_t>(*v);
  };
  const std::uint64_t nv = parse_count("the vertex count");
  const std::uint64_t nf = parse_count("the face count");
  parse_count("the edge count");
  // A vertex needs at least "0 0 0\n" and a face "3 0 0 0\n".
  if (nv > bytes.size() / 6 || nf > bytes.size() / 8)
    throw Error(name, lines.line(), "OFF counts (" + std::to_string(nv) + " vertices, " + std::to_string(nf) +
                                        " faces) are more than the file can hold");
  TriangleMesh mesh;
  mesh.vertices.reserve(nv);
  for (std::uint64_t i = 0; i < nv; ++i) {
    // A vertex line may carry a colour after x y z; read its own line.
    std::string_view x = next_word("vertex " + std::to_string(i));
    const long line = lines.line();
    Eigen::Vector3d v;
    v.x() = parse_coordinate(name, line, x);
    v.y() = parse_coordinate(name, line, next_word("vertex " + std::to_string(i)));
    v.z() = parse_coordinate(name, line, next_word("vertex " + std::to_string(i)));
    if (colored_header) {
      // COFF promises a colour on every vertex line: r g b (and maybe a), numbers.
      if (words.size() - word < 3)
        throw Error(name, line, "COFF vertex " + std::to_string(i) + " has no r g b colour");
      double rgb[3] = {0, 0, 0};
      for (int c = 0; c < 3; ++c) {
        auto value = parse_double(words[word++]);
        if (!value || !std::isfinite(*value))
          throw Error(name, line, "COFF vertex " + std::to_string(i) + ": colour is not a number");
        rgb[c] = *value;
      }
      if (mesh.colors.empty()) mesh.colors.reserve(nv);
      mesh.colors.push_back(pack_rgb(rgb[0], rgb[1], rgb[2]));
    }
    word = words.size();  // the rest of a vertex line (colour, alpha) is not geometry
    mesh.vertices.push_back(v);
  }
  if (!mesh.colors.empty() && mesh.colors.size() != mesh.vertices.size()) mesh.colors.clear();
  mesh.faces.reserve(nf);
  std::vector<long long> corners;
  for (std::uint64_t i = 0; i < nf; ++i) {
    std::string_view t = next_word("face " + std::to_string(i));
    const long line = lines.line();
    auto n = parse_integer(t);
    if (!n || *n < 3 || static_cast<std::uint64_t>(*n) > kMaxPolygonCorners)
      throw Error(name, line, "face " + std::to_string(i) + ": corner count '" + std::string(t) +
                                  "' is not between 3 and " + std::to_string(kMaxPolygonCorners));
    corners.clear();
    for (long long c = 0; c < *n; ++c) {
      if (word >= words.size()) throw Error(name, line, "face " + std::to_string(i) + " has fewer indices than its count");
      corners.push_back(parse_index(name, line, words[word++]));
    }
    word = words.size();  // a face colour may follow
    add_polygon(mesh, corners, name, line);
  }
  // Anything after the declared faces means the counts are wrong (one face
  // fewer than the file holds silently dropped the last face).
  std::string_view rest;
  while (lines.next(rest)) {
    std::size_t hash = rest.find('#');
    if (hash != std::string_view::npos) rest = rest.substr(0, hash);
    if (!split_words(rest).empty())
      throw Error(name, lines.line(), "data after the " + std::to_string(nf) + " faces the header declares");
  }
  return mesh;
}

// ---------------------------------------------------------------- OBJ

TriangleMesh read_obj(const std::string& bytes, const std::string& name) {
  TriangleMesh mesh;
  LineReader lines(bytes);
  std::string_view line;
  std::vector<long long> corners;
  bool any_color = false;
  while (lines.next(line)) {
    if (line.find('\0') != std::string_view::npos) throw Error(name, lines.line(), "binary data in an OBJ file");
    std::size_t hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    auto w = split_words(line);
    if (w.empty()) continue;
    if (w[0] == "v") {
      if (w.size() < 4) throw Error(name, lines.line(), "vertex line needs x y z");
      Eigen::Vector3d v(parse_coordinate(name, lines.line(), w[1]), parse_coordinate(name, lines.line(), w[2]),
                        parse_coordinate(name, lines.line(), w[3]));
      check_vertex(name, lines.line(), v);
      mesh.vertices.push_back(v);
      // The common "v x y z r g b" extension, colours in [0, 1].
      if (w.size() >= 7) {
        auto r = parse_double(w[4]), g = parse_double(w[5]), b = parse_double(w[6]);
        if (r && g && b) {
          if (!any_color) mesh.colors.assign(mesh.vertices.size() - 1, 0);
          any_color = true;
          mesh.colors.push_back(pack_rgb(*r * 255.0 + 0.5, *g * 255.0 + 0.5, *b * 255.0 + 0.5));
          continue;
        }
      }
      if (any_color) mesh.colors.push_back(0);
    } else if (w[0] == "f") {
      corners.clear();
      const long long n = static_cast<long long>(mesh.vertices.size());
      for (std::size_t k = 1; k < w.size(); ++k) {
        std::string_view ref = w[k].substr(0, w[k].find('/'));
        // The texture and normal references after the slashes must be
        // indices too ("1/abc" is not a face corner), though they are not kept.
        for (std::string_view more = w[k].substr(ref.size()); !more.empty();) {
          more.remove_prefix(1);
          std::string_view part = more.substr(0, more.find('/'));
          if (!part.empty()) parse_index(name, lines.line(), part);
          more.remove_prefix(part.size());
        }
        long long idx = parse_index(name, lines.line(), ref);
        // OBJ counts from 1; negative indices count back from the last vertex.
        if (idx > 0) corners.push_back(idx - 1);
        else if (idx < 0) corners.push_back(n + idx);
        else throw Error(name, lines.line(), "face index 0 (OBJ indices start at 1)");
      }
      if (corners.size() > kMaxPolygonCorners) throw Error(name, lines.line(), "face has too many corners");
      add_polygon(mesh, corners, name, lines.line());
    }
    // vt, vn, g, o, s, usemtl, mtllib, l, p: not geometry we keep.
  }
  if (mesh.vertices.empty()) throw Error(name, "OBJ file has no vertices");
  return mesh;
}

}  // namespace

TriangleMesh read_mesh(const std::string& path) {
  const std::string name = display_name(path);
  const std::string bytes = read_file(path);
  if (bytes.empty()) throw Error(name, "empty file, not a mesh");
  TriangleMesh mesh;
  const std::string ext = extension(path);
  if (bytes.compare(0, 4, "ply\n") == 0 || bytes.compare(0, 5, "ply\r\n") == 0) {
    mesh = read_ply(bytes, name);
  } else {
    std::size_t first = bytes.find_first_not_of(" \t\r\n");
    std::string_view head = std::string_view(bytes).substr(first == std::string::npos ? 0 : first, 4);
    if (head.substr(0, 3) == "OFF" || head == "COFF") {
      mesh = read_off(bytes, name);
    } else if (ext == "obj") {
      mesh = read_obj(bytes, name);
    } else {
      throw Error(name, "not a mesh: expected a PLY or OFF file (by content) or an .obj file");
    }
  }
  if (mesh.vertices.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw Error(name, "more vertices than a 32-bit face index can address");
  return mesh;
}

namespace {

void write_ply_header(std::ostream& os, bool ascii, bool colored, std::uint64_t vertices, std::uint64_t faces) {
  os << "ply\nformat " << (ascii ? "ascii" : "binary_little_endian") << " 1.0\n"
     << "comment auvsurvey\n"
     << "element vertex " << vertices << "\n"
     << "property double x\nproperty double y\nproperty double z\n";
  if (colored) os << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  os << "element face " << faces << "\n"
     << "property list uchar int vertex_indices\nend_header\n";
}

}  // namespace

void write_ply(const std::string& path, const TriangleMesh& mesh, bool ascii) {
  const bool colored = !mesh.colors.empty();
  if (colored && mesh.colors.size() != mesh.vertices.size())
    throw Error(path, "mesh has " + std::to_string(mesh.colors.size()) + " colours for " +
                          std::to_string(mesh.vertices.size()) + " vertices");
  const long long n = static_cast<long long>(mesh.vertices.size());
  for (const auto& f : mesh.faces)
    for (int k = 0; k < 3; ++k)
      if (f[k] < 0 || f[k] >= n) throw Error(path, "mesh face index " + std::to_string(f[k]) + " is out of range");
  for (const auto& v : mesh.vertices)
    if (!v.allFinite()) throw Error(path, "mesh has a non-finite vertex");

  AtomicOutput out(path);
  std::ostream& os = out.stream();
  write_ply_header(os, ascii, colored, mesh.vertices.size(), mesh.faces.size());
  if (ascii) {
    std::string row;
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
      const auto& v = mesh.vertices[i];
      row = format_double(v.x()) + " " + format_double(v.y()) + " " + format_double(v.z());
      if (colored) {
        std::uint32_t c = mesh.colors[i];
        row += " " + std::to_string((c >> 16) & 0xff) + " " + std::to_string((c >> 8) & 0xff) + " " +
               std::to_string(c & 0xff);
      }
      os << row << "\n";
    }
    for (const auto& f : mesh.faces) os << "3 " << f[0] << " " << f[1] << " " << f[2] << "\n";
  } else {
    const bool swap = !host_is_little_endian();
    std::string buffer;
    auto put = [&](const void* p, std::size_t size) {
      char raw[8];
      std::memcpy(raw, p, size);
      if (swap) std::reverse(raw, raw + size);
      buffer.append(raw, size);
    };
    buffer.reserve(std::size_t{1} << 20);
    auto flush = [&] {
      os.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
      buffer.clear();
    };
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
      const auto& v = mesh.vertices[i];
      for (int k = 0; k < 3; ++k) {
        double d = v[k];
        put(&d, 8);
      }
      if (colored) {
        std::uint32_t c = mesh.colors[i];
        char rgb[3] = {static_cast<char>((c >> 16) & 0xff), static_cast<char>((c >> 8) & 0xff),
                       static_cast<char>(c & 0xff)};
        buffer.append(rgb, 3);
      }
      if (buffer.size() > (std::size_t{1} << 20)) flush();
    }
    for (const auto& f : mesh.faces) {
      buffer.push_back(3);
      for (int k = 0; k < 3; ++k) {
        std::int32_t idx = f[k];
        put(&idx, 4);
      }
      if (buffer.size() > (std::size_t{1} << 20)) flush();
    }
    flush();
  }
  out.commit();
}

PlyStreamWriter::PlyStreamWriter(const std::string& path, std::uint64_t vertices, std::uint64_t faces)
    : out_(std::make_unique<AtomicOutput>(path)), vertices_(vertices), faces_(faces) {
  if (vertices > static_cast<std::uint64_t>(std::numeric_limits<int>::max()))
    throw Error(path, std::to_string(vertices) + " vertices are more than a PLY face's 32-bit index can address");
  write_ply_header(out_->stream(), false, false, vertices, faces);
  buffer_.reserve((std::size_t{1} << 20) + 64);
}

PlyStreamWriter::~PlyStreamWriter() = default;

void PlyStreamWriter::put(const void* p, std::size_t size) {
  char raw[8];
  std::memcpy(raw, p, size);
  if (!host_is_little_endian()) std::reverse(raw, raw + size);
  buffer_.append(raw, size);
}

void PlyStreamWriter::flush() {
  out_->stream().write(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
  buffer_.clear();
}

void PlyStreamWriter::add_vertex(double x, double y, double z) {
  if (vertices_written_ == vertices_) throw Error(out_->target(), "more vertices written than the header counts");
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
    throw Error(out_->target(), "mesh has a non-finite vertex");
  put(&x, 8);
  put(&y, 8);
  put(&z, 8);
  ++vertices_written_;
  if (buffer_.size() > (std::size_t{1} << 20)) flush();
}

void PlyStreamWriter::add_face(std::int64_t a, std::int64_t b, std::int64_t c) {
  if (vertices_written_ != vertices_) throw Error(out_->target(), "a face written before every vertex");
  if (faces_written_ == faces_) throw Error(out_->target(), "more faces written than the header counts");
  const std::int64_t n = static_cast<std::int64_t>(vertices_);
  for (std::int64_t v : {a, b, c})
    if (v < 0 || v >= n) throw Error(out_->target(), "mesh face index " + std::to_string(v) + " is out of range");
  buffer_.push_back(3);
  for (std::int64_t v : {a, b, c}) {
    const std::int32_t idx = static_cast<std::int32_t>(v);
    put(&idx, 4);
  }
  ++faces_written_;
  if (buffer_.size() > (std::size_t{1} << 20)) flush();
}

void PlyStreamWriter::commit() {
  if (vertices_written_ != vertices_ || faces_written_ != faces_)
    throw Error(out_->target(), "PLY of " + std::to_string(vertices_) + " vertices and " + std::to_string(faces_) +
                                    " faces committed after " + std::to_string(vertices_written_) + " and " +
                                    std::to_string(faces_written_));
  flush();
  out_->commit();
}

double surface_area(const TriangleMesh& mesh) {
  // Kahan-compensated, so that millions of small triangles sum accurately.
  double sum = 0.0, carry = 0.0;
  const long long n = static_cast<long long>(mesh.vertices.size());
  for (const auto& f : mesh.faces) {
    if (f.minCoeff() < 0 || f.maxCoeff() >= n) continue;
    const Eigen::Vector3d& a = mesh.vertices[f[0]];
    const double area = 0.5 * (mesh.vertices[f[1]] - a).cross(mesh.vertices[f[2]] - a).norm();
    const double y = area - carry;
    const double t = sum + y;
    carry = (t - sum) - y;
    sum = t;
  }
  return sum;
}

void bounding_box(const TriangleMesh& mesh, Eigen::Vector3d& min, Eigen::Vector3d& max) {
  if (mesh.vertices.empty()) {
    min = max = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    return;
  }
  min = max = mesh.vertices.front();
  for (const auto& v : mesh.vertices) {
    min = min.cwiseMin(v);
    max = max.cwiseMax(v);
  }
}

}  // namespace auvsurvey::io
