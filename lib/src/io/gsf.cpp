// GSF 3.x reader, written from the public specification (Leidos doc 98-16,
// "Generic Sensor Format Specification"); see gsf.hpp for what is read.
#include "auvsurvey/io/gsf.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/file.hpp"

namespace auvsurvey::io {
namespace {

// Record types (the id's bits 0-21).
enum Record : std::uint32_t {
  kHeader = 1,
  kSwathPing = 2,
  kSoundVelocityProfile = 3,
  kProcessingParameters = 4,
  kSensorParameters = 5,
  kComment = 6,
  kHistory = 7,
  kNavigationError = 8,
  kSwathSummary = 9,
  kSingleBeamPing = 10,
  kHvNavigationError = 11,
  kAttitude = 12,
};

const char* record_name(std::uint32_t type) {
  switch (type) {
    case kHeader: return "header";
    case kSwathPing: return "swath bathymetry ping";
    case kSoundVelocityProfile: return "sound velocity profile";
    case kProcessingParameters: return "processing parameters";
    case kSensorParameters: return "sensor parameters";
    case kComment: return "comment";
    case kHistory: return "history";
    case kNavigationError: return "navigation error";
    case kSwathSummary: return "swath bathymetry summary";
    case kSingleBeamPing: return "single-beam ping";
    case kHvNavigationError: return "HV navigation error";
    case kAttitude: return "attitude";
    default: return "unknown";
  }
}

// Ping subrecords (the subrecord word's bits 24-31) this reader decodes.
constexpr unsigned kDepth = 1, kAcrossTrack = 2, kAlongTrack = 3, kTravelTime = 4, kBeamAngle = 5, kBeamFlags = 16,
                   kScaleFactors = 100;
// Array subrecords are numbered 1..kMaxArray; scale factors may name any of them.
constexpr unsigned kMaxArray = 99;

// The swath ping header of version 3.x: 56 bytes before the first subrecord
// (time, position, beams, flags, correctors, attitude, course, speed, height,
// separation, GPS tide corrector, 2 spare bytes).
constexpr std::size_t kPingHeaderBytes = 56;

struct Scale {
  double multiplier = 0.0;
  double offset = 0.0;
  unsigned field_bytes = 0;  // 0: the array's own size
  unsigned compression = 0;
  bool given = false;
};

// Big-endian reads within one record; every read is bounds-checked by the
// caller's size checks before it is made.
class Reader {
 public:
  Reader(std::string_view data, std::size_t pos) : data_(data), pos_(pos) {}
  std::size_t pos() const { return pos_; }
  std::size_t left(std::size_t end) const { return end > pos_ ? end - pos_ : 0; }
  void skip(std::size_t n) { pos_ += n; }
  std::uint32_t u32() {
    const auto* p = reinterpret_cast<const unsigned char*>(data_.data() + pos_);
    pos_ += 4;
    return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3];
  }
  std::int32_t i32() { return static_cast<std::int32_t>(u32()); }
  std::uint16_t u16() {
    const auto* p = reinterpret_cast<const unsigned char*>(data_.data() + pos_);
    pos_ += 2;
    return static_cast<std::uint16_t>((p[0] << 8) | p[1]);
  }
  std::int16_t i16() { return static_cast<std::int16_t>(u16()); }
  std::uint8_t u8() { return static_cast<unsigned char>(data_[pos_++]); }

 private:
  std::string_view data_;
  std::size_t pos_;
};

class Parser {
 public:
  Parser(std::string_view bytes, const std::string& name) : bytes_(bytes), name_(name) {}

  GsfFile run() {
    GsfFile file;
    std::size_t pos = 0;
    while (pos < bytes_.size()) {
      ++file.records;
      record_ = file.records;
      record_start_ = pos;
      type_ = 0;
      if (bytes_.size() - pos < 8) fail("truncated record header (" + std::to_string(bytes_.size() - pos) + " bytes)");
      Reader r(bytes_, pos);
      const std::uint32_t size = r.u32();
      const std::uint32_t id = r.u32();
      type_ = id & 0x003FFFFFu;
      // The checksum is skipped, not verified: the specification's sum is
      // over the data bytes, and a damaged record is caught by its sizes.
      if (id & 0x80000000u) {
        if (bytes_.size() - r.pos() < 4) fail("truncated checksum");
        r.skip(4);
      }
      if (size > bytes_.size() - r.pos())
        fail("record holds " + std::to_string(size) + " bytes but only " + std::to_string(bytes_.size() - r.pos()) +
             " remain (truncated file?)");
      const std::size_t begin = r.pos(), end = begin + size;
      if (file.records == 1) {
        if (type_ != kHeader) fail("the first record is not a GSF header");
        file.version = header(begin, end);
      } else if (type_ == kHeader) {
        fail("a second header record");
      } else if (type_ == kSwathPing) {
        file.pings.push_back(ping(begin, end));
      } else if (type_ == kAttitude) {
        attitude(begin, end, file.attitude);
      } else if (type_ < kHeader || type_ > kAttitude) {
        ++file.unknown_records;
      }
      pos = end;
    }
    if (file.records == 0) throw Error(name_, "empty file, not GSF");
    return file;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    std::string where = "record " + std::to_string(record_);
    if (type_ != 0) where += std::string(" (") + record_name(type_) + " at byte " + std::to_string(record_start_) + ")";
    throw Error(name_, where + ": " + what);
  }

  std::string header(std::size_t begin, std::size_t end) {
    std::string text(bytes_.substr(begin, end - begin));
    text = text.substr(0, text.find('\0'));
    // "GSF-vMM.mm": only major version 3 has the ping layout read here.
    if (text.rfind("GSF-v", 0) != 0) fail("the header does not start with 'GSF-v'");
    const std::string number = text.substr(5);
    if (number.size() < 4 || number.compare(0, 3, "03.") != 0)
      fail("GSF version '" + number.substr(0, 16) + "' is not supported (this reader reads version 03.xx)");
    return text.substr(0, 16);
  }

  GsfPing ping(std::size_t begin, std::size_t end) {
    if (end - begin < kPingHeaderBytes)
      fail("ping header needs " + std::to_string(kPingHeaderBytes) + " bytes, the record holds " +
           std::to_string(end - begin));
    Reader r(bytes_, begin);
    GsfPing p;
    p.record = record_;
    const std::int32_t sec = r.i32(), nsec = r.i32();
    if (nsec < 0 || nsec >= 1000000000) fail("nanoseconds " + std::to_string(nsec) + " out of range");
    p.time = static_cast<double>(sec) + static_cast<double>(nsec) * 1e-9;
    p.longitude_deg = r.i32() * 1e-7;
    p.latitude_deg = r.i32() * 1e-7;
    if (!(std::abs(p.longitude_deg) <= 180.0) || !(std::abs(p.latitude_deg) <= 90.0))
      fail("position " + std::to_string(p.latitude_deg) + ", " + std::to_string(p.longitude_deg) +
           " is not a latitude and longitude");
    p.beams = r.u16();
    p.center_beam = r.u16();
    p.ping_flags = r.u16();
    r.skip(2);  // reserved
    p.tide_corrector_m = r.i16() * 0.01;
    p.depth_corrector_m = r.i32() * 0.01;
    p.heading_deg = r.u16() * 0.01;
    p.pitch_deg = r.i16() * 0.01;
    p.roll_deg = r.i16() * 0.01;
    p.heave_m = r.i16() * 0.01;
    p.course_deg = r.u16() * 0.01;
    p.speed_knots = r.u16() * 0.01;
    p.height_m = r.i32() * 0.001;
    p.separation_m = r.i32() * 0.001;
    p.gps_tide_corrector_m = r.i32() * 0.001;
    r.skip(2);  // spare

    while (r.left(end) >= 4) {
      const std::size_t at = r.pos();
      const std::uint32_t word = r.u32();
      const unsigned sub = word >> 24;
      const std::size_t size = word & 0x00FFFFFFu;
      if (sub == 0 && size == 0 && std::all_of(bytes_.begin() + static_cast<long>(at), bytes_.begin() + static_cast<long>(end),
                                               [](char c) { return c == 0; }))
        break;  // padding at the record's end
      if (size > r.left(end))
        fail("subrecord " + std::to_string(sub) + " at byte " + std::to_string(at) + " holds " + std::to_string(size) +
             " bytes, past the record's end");
      const std::size_t data = r.pos();
      if (sub == kScaleFactors) scale_factors(data, data + size);
      else if (sub == kDepth) decode(p, sub, "depth", false, data, size, p.depth);
      else if (sub == kAcrossTrack) decode(p, sub, "across-track", true, data, size, p.across_track);
      else if (sub == kAlongTrack) decode(p, sub, "along-track", true, data, size, p.along_track);
      else if (sub == kTravelTime) decode(p, sub, "travel time", false, data, size, p.travel_time);
      else if (sub == kBeamAngle) decode(p, sub, "beam angle", true, data, size, p.beam_angle);
      else if (sub == kBeamFlags) {
        if (size != p.beams) fail("beam flags hold " + std::to_string(size) + " bytes for " + std::to_string(p.beams) + " beams");
        p.beam_flags.assign(bytes_.begin() + static_cast<long>(data), bytes_.begin() + static_cast<long>(data + size));
      }
      // Other arrays, the intensity series and sensor-specific subrecords
      // are not needed for soundings: skipped by their size.
      r.skip(size);
    }
    return p;
  }

  void scale_factors(std::size_t begin, std::size_t end) {
    if (end - begin < 4) fail("scale factor subrecord shorter than its count");
    Reader r(bytes_, begin);
    const std::uint32_t count = r.u32();
    if (count > (end - begin - 4) / 12)
      fail("scale factor subrecord claims " + std::to_string(count) + " factors, room for " +
           std::to_string((end - begin - 4) / 12));
    for (std::uint32_t i = 0; i < count; ++i) {
      const std::uint32_t word = r.u32();
      const unsigned array = word >> 24;
      const unsigned flag = (word >> 16) & 0xFFu;
      Scale s;
      s.multiplier = r.i32();
      s.offset = r.i32();
      s.compression = flag & 0x0Fu;
      s.field_bytes = (flag & 0xF0u) >> 4;  // 0x10: 1 byte, 0x20: 2, 0x40: 4
      if (s.field_bytes == 3 || s.field_bytes > 4) fail("scale factor of array " + std::to_string(array) + " has field size flag " + std::to_string(flag));
      s.given = true;
      if (array >= 1 && array <= kMaxArray) scales_[array] = s;
    }
  }

  void decode(const GsfPing& p, unsigned sub, const char* what, bool is_signed, std::size_t begin, std::size_t size,
              std::vector<double>& out) {
    const Scale& s = scales_[sub];
    if (!s.given) fail(std::string(what) + " array before any scale factor for it");
    if (!(s.multiplier > 0.0)) fail(std::string(what) + " array has scale multiplier " + std::to_string(s.multiplier));
    if (s.compression != 0) fail(std::string(what) + " array is compressed (not supported)");
    if (p.beams == 0) {
      if (size != 0) fail(std::string(what) + " array in a ping of no beams");
      out.clear();
      return;
    }
    const std::size_t width = size / p.beams;
    if (width * p.beams != size || (width != 1 && width != 2 && width != 4) || (s.field_bytes && s.field_bytes != width))
      fail(std::string(what) + " array holds " + std::to_string(size) + " bytes for " + std::to_string(p.beams) +
           " beams" + (s.field_bytes ? " of " + std::to_string(s.field_bytes) + " bytes" : std::string()));
    out.resize(p.beams);
    Reader r(bytes_, begin);
    for (std::size_t k = 0; k < p.beams; ++k) {
      double raw;
      if (width == 1) raw = is_signed ? static_cast<double>(static_cast<std::int8_t>(r.u8())) : r.u8();
      else if (width == 2) raw = is_signed ? static_cast<double>(r.i16()) : r.u16();
      else raw = is_signed ? static_cast<double>(r.i32()) : r.u32();
      out[k] = raw / s.multiplier - s.offset;
    }
  }

  void attitude(std::size_t begin, std::size_t end, std::vector<GsfAttitude>& out) {
    if (end - begin < 10) fail("attitude record shorter than its header");
    Reader r(bytes_, begin);
    const std::int32_t sec = r.i32(), nsec = r.i32();
    if (nsec < 0 || nsec >= 1000000000) fail("nanoseconds " + std::to_string(nsec) + " out of range");
    const double base = static_cast<double>(sec) + static_cast<double>(nsec) * 1e-9;
    const std::size_t count = r.u16();
    if (count * 10 > end - r.pos())
      fail("attitude record claims " + std::to_string(count) + " measurements, room for " +
           std::to_string((end - r.pos()) / 10));
    for (std::size_t i = 0; i < count; ++i) {
      GsfAttitude a;
      a.time = base + r.u16() * 0.001;  // milliseconds after the record's time
      a.pitch_deg = r.i16() * 0.01;
      a.roll_deg = r.i16() * 0.01;
      a.heave_m = r.i16() * 0.01;
      a.heading_deg = r.u16() * 0.01;
      out.push_back(a);
    }
  }

  std::string_view bytes_;
  std::string name_;
  std::size_t record_ = 0, record_start_ = 0;
  std::uint32_t type_ = 0;
  std::array<Scale, kMaxArray + 1> scales_{};  // by array subrecord id, kept from ping to ping
};

}  // namespace

bool GsfPing::beam_valid(std::size_t beam) const {
  if (ignored() || beam >= depth.size() || !std::isfinite(depth[beam])) return false;
  return beam >= beam_flags.size() || (beam_flags[beam] & kGsfIgnoreBeam) == 0;
}

bool looks_like_gsf(std::string_view bytes) {
  if (bytes.size() < 13) return false;
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  const std::uint32_t id = (std::uint32_t{p[4]} << 24) | (std::uint32_t{p[5]} << 16) | (std::uint32_t{p[6]} << 8) | p[7];
  if ((id & 0x003FFFFFu) != kHeader) return false;
  const std::size_t text = (id & 0x80000000u) ? 12 : 8;
  return bytes.size() >= text + 5 && bytes.substr(text, 5) == "GSF-v";
}

GsfFile parse_gsf(std::string_view bytes, const std::string& name) { return Parser(bytes, name).run(); }

GsfFile read_gsf(const std::string& path) {
  const std::string bytes = read_file(path);
  return parse_gsf(bytes, path);
}

bool gsf_attitude_at(const std::vector<GsfAttitude>& attitude, double time, GsfAttitude& out, double max_gap_s) {
  if (attitude.empty() || !std::isfinite(time)) return false;
  // Records come in time order; a measurement out of order is not trusted
  // for interpolation, so the search is over the whole sequence.
  const GsfAttitude* before = nullptr;
  const GsfAttitude* after = nullptr;
  for (const GsfAttitude& a : attitude) {
    if (a.time <= time && (!before || a.time > before->time)) before = &a;
    if (a.time >= time && (!after || a.time < after->time)) after = &a;
  }
  if (!before || !after) return false;
  if (time - before->time > max_gap_s && after->time - time > max_gap_s) return false;
  const double span = after->time - before->time;
  const double t = span > 0.0 ? (time - before->time) / span : 0.0;
  auto lerp = [t](double a, double b) { return a + t * (b - a); };
  out.time = time;
  out.pitch_deg = lerp(before->pitch_deg, after->pitch_deg);
  out.roll_deg = lerp(before->roll_deg, after->roll_deg);
  out.heave_m = lerp(before->heave_m, after->heave_m);
  double turn = std::fmod(after->heading_deg - before->heading_deg + 540.0, 360.0) - 180.0;
  out.heading_deg = std::fmod(before->heading_deg + t * turn + 360.0, 360.0);
  return true;
}

}  // namespace auvsurvey::io
