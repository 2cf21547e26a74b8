#pragma once
// A test-only GSF writer: just enough of the format (header, swath ping with
// scale factors and beam arrays, attitude, any other record as raw bytes)
// to make files whose every value the test chooses, written from the
// specification independently of the reader (lib/src/io/gsf.cpp) so that a
// shared misreading would have to be made twice.
#include <cstdint>
#include <string>
#include <vector>

namespace auvsurvey::test_support {

class GsfBytes {
 public:
  GsfBytes& u32(std::uint32_t v) {
    for (int s = 24; s >= 0; s -= 8) out_.push_back(static_cast<char>((v >> s) & 0xFF));
    return *this;
  }
  GsfBytes& i32(std::int32_t v) { return u32(static_cast<std::uint32_t>(v)); }
  GsfBytes& u16(std::uint16_t v) {
    out_.push_back(static_cast<char>(v >> 8));
    out_.push_back(static_cast<char>(v & 0xFF));
    return *this;
  }
  GsfBytes& i16(std::int16_t v) { return u16(static_cast<std::uint16_t>(v)); }
  GsfBytes& u8(std::uint8_t v) {
    out_.push_back(static_cast<char>(v));
    return *this;
  }
  GsfBytes& raw(const std::string& bytes) {
    out_ += bytes;
    return *this;
  }
  const std::string& str() const { return out_; }

 private:
  std::string out_;
};

// A record: data padded with zeros to a multiple of 4 bytes, its size the
// padded size; with `checksum` the id has bit 31 set and a checksum word
// (the byte sum of the data) follows the id.
inline std::string gsf_record(std::uint32_t type, const std::string& data, bool checksum = false) {
  std::string padded = data;
  while (padded.size() % 4) padded.push_back('\0');
  GsfBytes b;
  b.u32(static_cast<std::uint32_t>(padded.size())).u32(type | (checksum ? 0x80000000u : 0u));
  if (checksum) {
    std::uint32_t sum = 0;
    for (unsigned char c : padded) sum += c;
    b.u32(sum);
  }
  return b.raw(padded).str();
}

inline std::string gsf_header(const std::string& version = "GSF-v03.06") {
  std::string text = version;
  text.resize(12, '\0');
  return gsf_record(1, text);
}

struct GsfArray {
  unsigned id = 1;           // subrecord id (1 depth, 2 across, 3 along, 4 travel time, 5 angle)
  unsigned width = 2;        // bytes a value
  std::vector<std::int64_t> raw;
};

struct GsfTestPing {
  std::int32_t sec = 1458759353, nsec = 856000000;
  std::int32_t lon_e7 = 1674759910, lat_e7 = 87115166;
  std::uint16_t beams = 0, center_beam = 0, ping_flags = 0;
  std::uint16_t heading_c = 34995;  // hundredths of a degree
  std::int16_t pitch_c = -46, roll_c = -186, heave_c = 44;
  // Scale factors written with this ping: {array id, field size flag, multiplier, offset}.
  struct Scale {
    unsigned id, flag;
    std::int32_t multiplier, offset;
  };
  std::vector<Scale> scales;
  std::vector<GsfArray> arrays;
  std::vector<std::uint8_t> beam_flags;
  std::string extra_subrecords;  // appended raw (already framed)
};

inline std::string gsf_subrecord(unsigned id, const std::string& data) {
  GsfBytes b;
  b.u32((static_cast<std::uint32_t>(id) << 24) | static_cast<std::uint32_t>(data.size()));
  return b.raw(data).str();
}

inline std::string gsf_ping_data(const GsfTestPing& p) {
  GsfBytes b;
  b.i32(p.sec).i32(p.nsec).i32(p.lon_e7).i32(p.lat_e7);
  b.u16(p.beams).u16(p.center_beam).u16(p.ping_flags).u16(0);
  b.i16(0).i32(0);  // tide corrector, depth corrector
  b.u16(p.heading_c).i16(p.pitch_c).i16(p.roll_c).i16(p.heave_c);
  b.u16(0).u16(0);        // course, speed
  b.i32(0).i32(0).i32(0);  // height, separation, GPS tide corrector
  b.u16(0);               // spare
  if (!p.scales.empty()) {
    GsfBytes s;
    s.u32(static_cast<std::uint32_t>(p.scales.size()));
    for (const auto& f : p.scales) s.u32((f.id << 24) | (f.flag << 16)).i32(f.multiplier).i32(f.offset);
    b.raw(gsf_subrecord(100, s.str()));
  }
  for (const GsfArray& a : p.arrays) {
    GsfBytes v;
    for (std::int64_t x : a.raw) {
      if (a.width == 1) v.u8(static_cast<std::uint8_t>(x));
      else if (a.width == 2) v.u16(static_cast<std::uint16_t>(x));
      else v.u32(static_cast<std::uint32_t>(x));
    }
    b.raw(gsf_subrecord(a.id, v.str()));
  }
  if (!p.beam_flags.empty())
    b.raw(gsf_subrecord(16, std::string(p.beam_flags.begin(), p.beam_flags.end())));
  b.raw(p.extra_subrecords);
  return b.str();
}

inline std::string gsf_ping(const GsfTestPing& p, bool checksum = false) {
  return gsf_record(2, gsf_ping_data(p), checksum);
}

struct GsfTestAttitude {
  std::uint16_t offset_ms;
  std::int16_t pitch_c, roll_c, heave_c;
  std::uint16_t heading_c;
};

inline std::string gsf_attitude(std::int32_t sec, std::int32_t nsec, const std::vector<GsfTestAttitude>& rows) {
  GsfBytes b;
  b.i32(sec).i32(nsec).u16(static_cast<std::uint16_t>(rows.size()));
  for (const auto& r : rows) b.u16(r.offset_ms).i16(r.pitch_c).i16(r.roll_c).i16(r.heave_c).u16(r.heading_c);
  return gsf_record(12, b.str());
}

}  // namespace auvsurvey::test_support
