#include "auvsurvey/io/pcd.hpp"

#include <liblzf/lzf.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <set>
#include <sstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/io/file.hpp"

namespace auvsurvey::io {
namespace {

struct Field {
  std::string name;
  std::size_t size = 4;
  char type = 'F';
  std::size_t count = 1;
  std::size_t offset = 0;  // within one point record (binary, ascii column for ascii)
};

struct Header {
  std::vector<Field> fields;
  std::uint64_t width = 0;
  std::uint64_t height = 1;
  std::uint64_t points = 0;
  bool points_given = false;
  std::string data;
  std::size_t data_offset = 0;  // first byte after the DATA line
  std::size_t point_bytes = 0;
  std::size_t values_per_point = 0;
  double viewpoint[7] = {0, 0, 0, 1, 0, 0, 0};
  bool has_viewpoint = false;
  std::optional<StereoSource> stereo;
};

// "# auvsurvey-stereo focal_px F baseline_m B [disparity_sigma_px S]".
StereoSource parse_stereo_comment(const std::vector<std::string>& words, const std::string& name, long line) {
  StereoSource s;
  bool focal = false, baseline = false;
  if (words.size() % 2 != 0) throw Error(name, line, "auvsurvey-stereo takes name value pairs");
  for (std::size_t i = 2; i + 1 < words.size(); i += 2) {
    const auto v = parse_double(words[i + 1]);
    if (!v || !std::isfinite(*v)) throw Error(name, line, "auvsurvey-stereo " + words[i] + " '" + words[i + 1] + "' is not a number");
    if (words[i] == "focal_px" && *v > 0.0) s.focal_px = *v, focal = true;
    else if (words[i] == "baseline_m" && *v > 0.0) s.baseline_m = *v, baseline = true;
    else if (words[i] == "disparity_sigma_px" && *v >= 0.0) s.disparity_sigma_px = *v;
    else throw Error(name, line, "auvsurvey-stereo " + words[i] + " " + words[i + 1] + " is not a known positive parameter");
  }
  if (!focal || !baseline) throw Error(name, line, "auvsurvey-stereo needs focal_px and baseline_m");
  return s;
}

std::vector<std::string> split_words(const std::string& line) {
  std::vector<std::string> words;
  std::istringstream in(line);
  std::string w;
  while (in >> w) words.push_back(w);
  return words;
}

std::uint64_t parse_count(const std::string& name, long line, const std::string& key,
                          const std::string& text, std::uint64_t max) {
  auto v = parse_integer(text);
  if (!v || *v < 0 || static_cast<std::uint64_t>(*v) > max)
    throw Error(name, line, key + " '" + text + "' is not a count between 0 and " + std::to_string(max));
  return static_cast<std::uint64_t>(*v);
}

Header parse_header(const std::string& bytes, const std::string& name, const PcdLimits& limits) {
  if (bytes.empty()) throw Error(name, "empty file, not a PCD point cloud");
  Header h;
  std::size_t pos = 0;
  long line_no = 0;
  std::vector<std::string> sizes, types, counts;
  bool have_fields = false;
  std::set<std::string> seen;
  while (true) {
    if (pos >= bytes.size()) throw Error(name, line_no, "PCD header ends before its DATA line");
    if (pos > limits.max_header_bytes)
      throw Error(name, line_no, "PCD header longer than " + std::to_string(limits.max_header_bytes) + " bytes");
    std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) eol = bytes.size();
    std::string line = bytes.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (line.find('\0') != std::string::npos) throw Error(name, line_no, "not a PCD file (binary data in the header)");
    auto words = split_words(line);
    if (words.size() >= 2 && words[0] == "#" && words[1] == "auvsurvey-stereo") {
      if (h.stereo) throw Error(name, line_no, "PCD header repeats auvsurvey-stereo");
      h.stereo = parse_stereo_comment(words, name, line_no);
      continue;
    }
    if (words.empty() || words[0][0] == '#') continue;
    const std::string& key = words[0];
    std::vector<std::string> args(words.begin() + 1, words.end());
    // A second WIDTH or POINTS would silently win over the first.
    if (!seen.insert(key == "COLUMNS" ? "FIELDS" : key).second)
      throw Error(name, line_no, "PCD header repeats " + key);
    if (key == "VERSION") {
      continue;
    } else if (key == "FIELDS" || key == "COLUMNS") {
      if (args.empty()) throw Error(name, line_no, "FIELDS lists no fields");
      if (args.size() > limits.max_fields) throw Error(name, line_no, "too many fields");
      h.fields.clear();
      for (const auto& a : args) h.fields.push_back(Field{a});
      have_fields = true;
    } else if (key == "SIZE") {
      sizes = args;
    } else if (key == "TYPE") {
      types = args;
    } else if (key == "COUNT") {
      counts = args;
    } else if (key == "WIDTH") {
      if (args.size() != 1) throw Error(name, line_no, "WIDTH takes one value");
      h.width = parse_count(name, line_no, key, args[0], limits.max_points);
    } else if (key == "HEIGHT") {
      if (args.size() != 1) throw Error(name, line_no, "HEIGHT takes one value");
      h.height = parse_count(name, line_no, key, args[0], limits.max_points);
    } else if (key == "POINTS") {
      if (args.size() != 1) throw Error(name, line_no, "POINTS takes one value");
      h.points = parse_count(name, line_no, key, args[0], limits.max_points);
      h.points_given = true;
    } else if (key == "VIEWPOINT") {
      if (args.size() != 7) throw Error(name, line_no, "VIEWPOINT needs 7 values: tx ty tz qw qx qy qz");
      for (int i = 0; i < 7; ++i) {
        auto v = parse_double(args[i]);
        if (!v || !std::isfinite(*v)) throw Error(name, line_no, "VIEWPOINT value '" + args[i] + "' is not a finite number");
        h.viewpoint[i] = *v;
      }
      double qn = std::sqrt(h.viewpoint[3] * h.viewpoint[3] + h.viewpoint[4] * h.viewpoint[4] +
                            h.viewpoint[5] * h.viewpoint[5] + h.viewpoint[6] * h.viewpoint[6]);
      if (qn < 1e-9) throw Error(name, line_no, "VIEWPOINT quaternion is zero");
      h.has_viewpoint = true;
    } else if (key == "DATA") {
      if (args.size() != 1) throw Error(name, line_no, "DATA takes one value: ascii, binary or binary_compressed");
      h.data = args[0];
      h.data_offset = std::min(pos, bytes.size());
      break;
    } else {
      throw Error(name, line_no, "not a PCD header line: '" + line.substr(0, 40) + "'");
    }
  }
  if (!have_fields) throw Error(name, line_no, "PCD header has no FIELDS line");
  // PCD v0.7 names the size of the cloud three ways; all must be there and agree.
  for (const char* required : {"SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT", "POINTS"})
    if (!seen.count(required)) throw Error(name, line_no, std::string("PCD header has no ") + required + " line");
  if (h.data != "ascii" && h.data != "binary" && h.data != "binary_compressed")
    throw Error(name, line_no, "unknown DATA encoding '" + h.data + "'");
  const std::size_t n = h.fields.size();
  if (sizes.size() != n) throw Error(name, "SIZE has " + std::to_string(sizes.size()) + " entries for " + std::to_string(n) + " fields");
  if (types.size() != n) throw Error(name, "TYPE has " + std::to_string(types.size()) + " entries for " + std::to_string(n) + " fields");
  if (counts.size() != n)
    throw Error(name, "COUNT has " + std::to_string(counts.size()) + " entries for " + std::to_string(n) + " fields");
  std::size_t offset = 0, values = 0;
  for (std::size_t i = 0; i < n; ++i) {
    Field& f = h.fields[i];
    f.size = static_cast<std::size_t>(parse_count(name, 0, "SIZE", sizes[i], 8));
    if (types[i].size() != 1) throw Error(name, "TYPE '" + types[i] + "' is not one of I, U, F");
    f.type = types[i][0];
    bool ok = (f.type == 'F' && (f.size == 4 || f.size == 8)) ||
              ((f.type == 'I' || f.type == 'U') && (f.size == 1 || f.size == 2 || f.size == 4 || f.size == 8));
    if (!ok) throw Error(name, "field " + f.name + ": TYPE " + types[i] + " with SIZE " + sizes[i] + " is not a valid PCD type");
    f.count = counts.empty() ? 1 : static_cast<std::size_t>(parse_count(name, 0, "COUNT", counts[i], 1 << 20));
    if (f.count == 0) throw Error(name, "field " + f.name + " has COUNT 0");
    f.offset = offset;
    offset += f.size * f.count;
    values += f.count;
  }
  h.point_bytes = offset;
  h.values_per_point = values;
  std::uint64_t wh = h.width * h.height;
  if (h.height != 0 && wh / h.height != h.width) throw Error(name, "WIDTH x HEIGHT overflows");
  if (!h.points_given) h.points = wh;
  if (h.points != wh)
    throw Error(name, "POINTS " + std::to_string(h.points) + " is not WIDTH x HEIGHT = " + std::to_string(wh));
  if (h.points > limits.max_points) throw Error(name, "POINTS exceeds the limit of " + std::to_string(limits.max_points));
  return h;
}

double decode_value(const unsigned char* p, const Field& f) {
  switch (f.type) {
    case 'F':
      if (f.size == 4) { float v; std::memcpy(&v, p, 4); return v; }
      { double v; std::memcpy(&v, p, 8); return v; }
    case 'I':
      switch (f.size) {
        case 1: { std::int8_t v; std::memcpy(&v, p, 1); return v; }
        case 2: { std::int16_t v; std::memcpy(&v, p, 2); return v; }
        case 4: { std::int32_t v; std::memcpy(&v, p, 4); return v; }
        default: { std::int64_t v; std::memcpy(&v, p, 8); return static_cast<double>(v); }
      }
    default:
      switch (f.size) {
        case 1: return *p;
        case 2: { std::uint16_t v; std::memcpy(&v, p, 2); return v; }
        case 4: { std::uint32_t v; std::memcpy(&v, p, 4); return v; }
        default: { std::uint64_t v; std::memcpy(&v, p, 8); return static_cast<double>(v); }
      }
  }
}

std::uint32_t decode_rgb(const unsigned char* p, const Field& f) {
  // PCL packs 0x00RRGGBB into a float or an unsigned 32-bit field.
  std::uint32_t v = 0;
  if (f.size == 4) std::memcpy(&v, p, 4);
  return v & 0x00FFFFFFu;
}

int find_field(const Header& h, const std::string& name) {
  for (std::size_t i = 0; i < h.fields.size(); ++i)
    if (h.fields[i].name == name) return static_cast<int>(i);
  return -1;
}

}  // namespace

PointCloud parse_pcd(const std::string& bytes, const std::string& name, const PcdLimits& limits) {
  Header h = parse_header(bytes, name, limits);
  int fx = find_field(h, "x"), fy = find_field(h, "y"), fz = find_field(h, "z");
  if (fx < 0 || fy < 0 || fz < 0) throw Error(name, "PCD has no x, y and z fields");
  int frgb = find_field(h, "rgb");
  if (frgb < 0) frgb = find_field(h, "rgba");
  if (frgb >= 0 && h.fields[frgb].size != 4) frgb = -1;

  PointCloud cloud;
  cloud.has_viewpoint = h.has_viewpoint;
  cloud.stereo = h.stereo;
  cloud.viewpoint_position = Eigen::Vector3d(h.viewpoint[0], h.viewpoint[1], h.viewpoint[2]);
  cloud.viewpoint_orientation =
      Eigen::Quaterniond(h.viewpoint[3], h.viewpoint[4], h.viewpoint[5], h.viewpoint[6]).normalized();

  const std::uint64_t n = h.points;
  const std::size_t available = bytes.size() - h.data_offset;
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data()) + h.data_offset;

  // Only now, with the sizes checked against the file, is anything allocated.
  auto accept = [&](std::uint64_t i, double x, double y, double z, std::uint32_t rgb) {
    if (std::isnan(x) || std::isnan(y) || std::isnan(z)) {
      ++cloud.dropped_nan;
      return;
    }
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
      throw Error(name, "point " + std::to_string(i) + " has an infinite coordinate");
    cloud.points.emplace_back(x, y, z);
    if (frgb >= 0) cloud.rgb.push_back(rgb);
  };

  if (h.data == "binary") {
    if (h.point_bytes == 0 || n > available / h.point_bytes)
      throw Error(name, "truncated: POINTS " + std::to_string(n) + " needs " +
                            std::to_string(n * h.point_bytes) + " bytes of data, the file has " +
                            std::to_string(available));
    // More bytes than the points need: not the file the header describes (an
    // ascii body declared binary reads as garbage floats).
    if (available != n * h.point_bytes)
      throw Error(name, "binary data of " + std::to_string(available) + " bytes, POINTS x point size is " +
                            std::to_string(n * h.point_bytes));
    cloud.points.reserve(n);
    for (std::uint64_t i = 0; i < n; ++i) {
      const unsigned char* rec = data + i * h.point_bytes;
      accept(i, decode_value(rec + h.fields[fx].offset, h.fields[fx]),
             decode_value(rec + h.fields[fy].offset, h.fields[fy]),
             decode_value(rec + h.fields[fz].offset, h.fields[fz]),
             frgb >= 0 ? decode_rgb(rec + h.fields[frgb].offset, h.fields[frgb]) : 0);
    }
  } else if (h.data == "binary_compressed") {
    if (n == 0) return cloud;
    if (available < 8) throw Error(name, "truncated: binary_compressed data has no size header");
    std::uint32_t compressed = 0, uncompressed = 0;
    std::memcpy(&compressed, data, 4);
    std::memcpy(&uncompressed, data + 4, 4);
    if (static_cast<std::uint64_t>(uncompressed) != n * h.point_bytes)
      throw Error(name, "binary_compressed data unpacks to " + std::to_string(uncompressed) +
                            " bytes, POINTS x point size is " + std::to_string(n * h.point_bytes));
    if (compressed > available - 8)
      throw Error(name, "truncated: compressed data of " + std::to_string(compressed) +
                            " bytes, the file has " + std::to_string(available - 8));
    std::vector<unsigned char> raw(uncompressed);
    unsigned int got = lzf_decompress(data + 8, compressed, raw.data(), uncompressed);
    if (got != uncompressed) throw Error(name, "binary_compressed data is corrupt (LZF decompression failed)");
    // Compressed PCD stores each field for all points in turn.
    std::vector<std::size_t> field_start(h.fields.size());
    std::size_t acc = 0;
    for (std::size_t k = 0; k < h.fields.size(); ++k) {
      field_start[k] = acc;
      acc += h.fields[k].size * h.fields[k].count * n;
    }
    auto at = [&](int k, std::uint64_t i) {
      return raw.data() + field_start[k] + i * h.fields[k].size * h.fields[k].count;
    };
    cloud.points.reserve(n);
    for (std::uint64_t i = 0; i < n; ++i)
      accept(i, decode_value(at(fx, i), h.fields[fx]), decode_value(at(fy, i), h.fields[fy]),
             decode_value(at(fz, i), h.fields[fz]), frgb >= 0 ? decode_rgb(at(frgb, i), h.fields[frgb]) : 0);
  } else {
    // ascii: one point a line, every value of every field in order.
    std::vector<std::size_t> column(h.fields.size());
    std::size_t acc = 0;
    for (std::size_t k = 0; k < h.fields.size(); ++k) {
      column[k] = acc;
      acc += h.fields[k].count;
    }
    std::size_t pos = h.data_offset;
    std::uint64_t i = 0;
    std::vector<std::string_view> values;
    while (pos < bytes.size()) {
      std::size_t eol = bytes.find('\n', pos);
      if (eol == std::string::npos) {
        // A cut last row still parses, as a different point.
        if (bytes.find_first_not_of(" \t\r", pos) != std::string::npos)
          throw Error(name, "truncated: the last ascii row has no line end");
        eol = bytes.size();
      }
      std::string_view line(bytes.data() + pos, eol - pos);
      pos = eol + 1;
      values.clear();
      std::size_t b = 0;
      while (b < line.size()) {
        while (b < line.size() && std::isspace(static_cast<unsigned char>(line[b]))) ++b;
        std::size_t e = b;
        while (e < line.size() && !std::isspace(static_cast<unsigned char>(line[e]))) ++e;
        if (e > b) values.push_back(line.substr(b, e - b));
        b = e;
      }
      if (values.empty()) continue;
      if (i >= n) throw Error(name, "more ascii data rows than POINTS " + std::to_string(n));
      if (values.size() != h.values_per_point)
        throw Error(name, "ascii point " + std::to_string(i) + " has " + std::to_string(values.size()) +
                              " values, the fields need " + std::to_string(h.values_per_point));
      auto value = [&](int k) {
        std::string_view text = values[column[k]];
        if (text == "nan" || text == "NaN" || text == "-nan") return std::numeric_limits<double>::quiet_NaN();
        auto v = parse_double(text);
        if (!v) throw Error(name, "ascii point " + std::to_string(i) + ": '" + std::string(text) + "' is not a number");
        return *v;
      };
      std::uint32_t rgb = 0;
      if (frgb >= 0) {
        // PCL writes rgb packed in a float as the float's decimal value, or as an integer.
        auto v = parse_double(values[column[frgb]]);
        if (v) {
          if (h.fields[frgb].type == 'F') {
            float f = static_cast<float>(*v);
            std::memcpy(&rgb, &f, 4);
          } else {
            rgb = static_cast<std::uint32_t>(*v);
          }
          rgb &= 0x00FFFFFFu;
        }
      }
      accept(i, value(fx), value(fy), value(fz), rgb);
      ++i;
    }
    if (i < n) throw Error(name, "truncated: " + std::to_string(i) + " ascii data rows for POINTS " + std::to_string(n));
  }
  return cloud;
}

PointCloud read_pcd(const std::string& path, const PcdLimits& limits) {
  return parse_pcd(read_file(path), path, limits);
}

PcdEncoding parse_pcd_encoding(const std::string& text) {
  if (text == "ascii") return PcdEncoding::ascii;
  if (text == "binary") return PcdEncoding::binary;
  if (text == "binary_compressed") return PcdEncoding::binary_compressed;
  throw UsageError("unknown PCD encoding '" + text + "' (ascii, binary or binary_compressed)");
}

void write_pcd(std::ostream& out, const PointCloud& cloud, PcdEncoding encoding) {
  const std::size_t n = cloud.points.size();
  const bool with_rgb = !cloud.rgb.empty();
  if (with_rgb && cloud.rgb.size() != n) throw Error("point cloud has " + std::to_string(cloud.rgb.size()) + " colours for " + std::to_string(n) + " points");
  bool wide = false;
  for (const auto& p : cloud.points)
    if (p.cwiseAbs().maxCoeff() >= 8192.0) { wide = true; break; }
  const std::size_t cs = wide ? 8 : 4;
  out << "# .PCD v0.7 - Point Cloud Data file format (written by auvsurvey)\n";
  if (cloud.stereo) {
    out << "# auvsurvey-stereo focal_px " << format_double(cloud.stereo->focal_px) << " baseline_m "
        << format_double(cloud.stereo->baseline_m);
    if (cloud.stereo->disparity_sigma_px >= 0.0)
      out << " disparity_sigma_px " << format_double(cloud.stereo->disparity_sigma_px);
    out << "\n";
  }
  out << "VERSION 0.7\n"
      << (with_rgb ? "FIELDS x y z rgba\n" : "FIELDS x y z\n")
      << "SIZE " << cs << ' ' << cs << ' ' << cs << (with_rgb ? " 4\n" : "\n")
      << (with_rgb ? "TYPE F F F U\n" : "TYPE F F F\n")
      << (with_rgb ? "COUNT 1 1 1 1\n" : "COUNT 1 1 1\n")
      << "WIDTH " << n << "\nHEIGHT 1\nVIEWPOINT";
  const Eigen::Quaterniond q = cloud.viewpoint_orientation.normalized();
  for (double v : {cloud.viewpoint_position.x(), cloud.viewpoint_position.y(), cloud.viewpoint_position.z(),
                   q.w(), q.x(), q.y(), q.z()})
    out << ' ' << format_double(v);
  out << "\nPOINTS " << n << "\n";
  const char* names[] = {"ascii", "binary", "binary_compressed"};
  out << "DATA " << names[static_cast<int>(encoding)] << "\n";

  auto put = [](std::string& buf, std::size_t at, double v, std::size_t size) {
    if (size == 4) {
      float f = static_cast<float>(v);
      std::memcpy(&buf[at], &f, 4);
    } else {
      std::memcpy(&buf[at], &v, 8);
    }
  };
  const std::size_t point_bytes = 3 * cs + (with_rgb ? 4 : 0);
  if (encoding == PcdEncoding::ascii) {
    for (std::size_t i = 0; i < n; ++i) {
      const auto& p = cloud.points[i];
      if (cs == 4)
        out << format_double(static_cast<float>(p.x())) << ' ' << format_double(static_cast<float>(p.y())) << ' '
            << format_double(static_cast<float>(p.z()));
      else
        out << format_double(p.x()) << ' ' << format_double(p.y()) << ' ' << format_double(p.z());
      if (with_rgb) out << ' ' << (cloud.rgb[i] | 0xFF000000u);
      out << '\n';
    }
  } else if (encoding == PcdEncoding::binary) {
    std::string buf(n * point_bytes, '\0');
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) put(buf, i * point_bytes + k * cs, cloud.points[i][k], cs);
      if (with_rgb) {
        std::uint32_t c = cloud.rgb[i] | 0xFF000000u;
        std::memcpy(&buf[i * point_bytes + 3 * cs], &c, 4);
      }
    }
    out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
  } else {
    std::string raw(n * point_bytes, '\0');
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) put(raw, k * cs * n + i * cs, cloud.points[i][k], cs);
      if (with_rgb) {
        std::uint32_t c = cloud.rgb[i] | 0xFF000000u;
        std::memcpy(&raw[3 * cs * n + i * 4], &c, 4);
      }
    }
    if (raw.size() > std::numeric_limits<std::uint32_t>::max() / 2)
      throw Error("point cloud too large for binary_compressed PCD; use binary");
    // LZF can expand incompressible data slightly; leave room for it.
    std::vector<char> packed(raw.size() + raw.size() / 16 + 64);
    unsigned int size = raw.empty() ? 0
                                    : lzf_compress(raw.data(), static_cast<unsigned int>(raw.size()), packed.data(),
                                                 static_cast<unsigned int>(packed.size()));
    if (!raw.empty() && size == 0) throw Error("LZF compression of the point cloud failed");
    std::uint32_t sizes[2] = {size, static_cast<std::uint32_t>(raw.size())};
    out.write(reinterpret_cast<const char*>(sizes), 8);
    out.write(packed.data(), size);
  }
}

void write_pcd_file(const std::string& path, const PointCloud& cloud, PcdEncoding encoding) {
  AtomicOutput out(path);
  write_pcd(out.stream(), cloud, encoding);
  out.commit();
}

}  // namespace auvsurvey::io
