// The GSF reader against files the test writes value by value
// (tests/unit/gsf_writer.hpp), against the real EX1604 pings cut into
// tests/data/ex1604-2pings.gsf, and, where ../shared/data is present,
// against every beam of the EX1604 file as decoded beside it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "../gsf_writer.hpp"
#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/io/gsf.hpp"

using namespace auvsurvey;
using namespace auvsurvey::test_support;

namespace {

// Three beams with every decoded array, of 1-, 2- and 4-byte fields,
// signed where the array is signed.
GsfTestPing three_beams() {
  GsfTestPing p;
  p.beams = 3;
  p.center_beam = 1;
  p.scales = {{1, 0x20, 100, -3890}, {2, 0x40, 100, 0}, {3, 0x20, 20, 0}, {4, 0x20, 5000, 0}, {5, 0x10, 2, 0}};
  p.arrays = {{1, 2, {10351, 0, 65535}},
              {2, 4, {-396000, 0, 396000}},
              {3, 2, {static_cast<std::uint16_t>(-15108), 0, 32767}},
              {4, 2, {37838, 1, 65535}},
              {5, 1, {static_cast<std::uint8_t>(-87), 0, 127}}};
  p.beam_flags = {0, 1, 5};
  return p;
}

std::string two_ping_file() {
  GsfTestPing second = three_beams();
  second.scales.clear();  // the first ping's scale factors hold
  second.sec += 1;
  second.arrays[0].raw = {100, 200, 300};
  return gsf_header() + gsf_record(6, "a comment") + gsf_ping(three_beams(), true) +
         gsf_attitude(1458759353, 0, {{0, -40, -180, 40, 35990}, {500, -50, -190, 50, 10}}) +
         gsf_record(99, "unknown") + gsf_ping(second);
}

std::string error_of(const std::string& bytes) {
  try {
    io::parse_gsf(bytes, "t.gsf");
  } catch (const Error& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("not an Error: ") + e.what();
  }
  return "";
}

// `value` printed as `text` is printed, with as many decimals: a decoded
// value that prints as the reference table's digits reproduces them all
// (the table gives depths to 0.01 m, and they come at 0.005 m steps).
std::string as_printed(double value, const std::string& text) {
  const auto dot = text.find('.');
  const int decimals = dot == std::string::npos ? 0 : static_cast<int>(text.size() - dot - 1);
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  return buffer;
}

}  // namespace

TEST(Gsf, DecodesEveryFieldAsWritten) {
  const io::GsfFile f = io::parse_gsf(two_ping_file(), "t.gsf");
  EXPECT_EQ(f.version, "GSF-v03.06");
  EXPECT_EQ(f.records, 6u);
  EXPECT_EQ(f.unknown_records, 1u);
  ASSERT_EQ(f.pings.size(), 2u);
  const io::GsfPing& p = f.pings[0];
  EXPECT_EQ(p.record, 3u);
  EXPECT_NEAR(p.time, 1458759353.856, 1e-6);
  EXPECT_DOUBLE_EQ(p.longitude_deg, 167.475991);
  EXPECT_DOUBLE_EQ(p.latitude_deg, 8.7115166);
  EXPECT_DOUBLE_EQ(p.heading_deg, 349.95);
  EXPECT_DOUBLE_EQ(p.pitch_deg, -0.46);
  EXPECT_DOUBLE_EQ(p.roll_deg, -1.86);
  EXPECT_DOUBLE_EQ(p.heave_m, 0.44);
  EXPECT_EQ(p.beams, 3u);
  EXPECT_EQ(p.center_beam, 1);
  // value = raw / multiplier - offset
  EXPECT_EQ(p.depth, (std::vector<double>{3993.51, 3890.0, 655.35 + 3890.0}));
  EXPECT_EQ(p.across_track, (std::vector<double>{-3960.0, 0.0, 3960.0}));
  EXPECT_EQ(p.along_track, (std::vector<double>{-755.4, 0.0, 1638.35}));
  EXPECT_EQ(p.travel_time, (std::vector<double>{7.5676, 0.0002, 13.107}));
  EXPECT_EQ(p.beam_angle, (std::vector<double>{-43.5, 0.0, 63.5}));
  EXPECT_EQ(p.beam_flags, (std::vector<std::uint8_t>{0, 1, 5}));
  EXPECT_TRUE(p.beam_valid(0));
  EXPECT_FALSE(p.beam_valid(1));
  EXPECT_FALSE(p.beam_valid(2));
  EXPECT_FALSE(p.beam_valid(3));
  // Scale factors carry over to a ping that gives none.
  EXPECT_EQ(f.pings[1].depth, (std::vector<double>{3891.0, 3892.0, 3893.0}));
  ASSERT_EQ(f.attitude.size(), 2u);
  EXPECT_DOUBLE_EQ(f.attitude[1].time, 1458759353.5);
  EXPECT_DOUBLE_EQ(f.attitude[1].heading_deg, 0.1);
  EXPECT_DOUBLE_EQ(f.attitude[0].roll_deg, -1.8);
}

TEST(Gsf, AnIgnoredPingHasNoValidBeam) {
  GsfTestPing p = three_beams();
  p.ping_flags = io::kGsfIgnorePing;
  const io::GsfFile f = io::parse_gsf(gsf_header() + gsf_ping(p), "t.gsf");
  EXPECT_TRUE(f.pings[0].ignored());
  EXPECT_FALSE(f.pings[0].beam_valid(0));
}

TEST(Gsf, RecognisedByContent) {
  EXPECT_TRUE(io::looks_like_gsf(gsf_header()));
  EXPECT_TRUE(io::looks_like_gsf(gsf_record(1, "GSF-v03.09", true)));
  EXPECT_FALSE(io::looks_like_gsf("ping_id,time_s,sensor_x_m\n0,0,0\n"));
  EXPECT_FALSE(io::looks_like_gsf(gsf_record(2, "GSF-v03.06")));
  EXPECT_FALSE(io::looks_like_gsf(gsf_header().substr(0, 12)));
}

TEST(Gsf, RefusesWhatItCannotRead) {
  const std::string header = gsf_header();
  EXPECT_NE(error_of(gsf_header("GSF-v02.09") + gsf_ping(three_beams())).find("version '02.09' is not supported"),
            std::string::npos);
  EXPECT_NE(error_of(gsf_ping(three_beams())).find("record 1 (swath bathymetry ping at byte 0): the first record is not"),
            std::string::npos);
  EXPECT_NE(error_of(header + header).find("record 2 (header at byte 20): a second header"), std::string::npos);

  GsfTestPing no_scale = three_beams();
  no_scale.scales.clear();
  EXPECT_NE(error_of(header + gsf_ping(no_scale)).find("record 2 (swath bathymetry ping at byte 20): depth array before any scale factor"),
            std::string::npos);
  GsfTestPing zero = three_beams();
  zero.scales[0].multiplier = 0;
  EXPECT_NE(error_of(header + gsf_ping(zero)).find("depth array has scale multiplier 0"), std::string::npos);
  GsfTestPing compressed = three_beams();
  compressed.scales[0].flag = 0x21;
  EXPECT_NE(error_of(header + gsf_ping(compressed)).find("compressed"), std::string::npos);
  GsfTestPing ragged = three_beams();
  ragged.arrays[0].raw.pop_back();
  EXPECT_NE(error_of(header + gsf_ping(ragged)).find("depth array holds 4 bytes for 3 beams"), std::string::npos);
  GsfTestPing wrong_width = three_beams();
  wrong_width.scales[1].flag = 0x20;  // says 2 bytes, the array has 4
  EXPECT_NE(error_of(header + gsf_ping(wrong_width)).find("across-track array holds 12 bytes for 3 beams of 2 bytes"),
            std::string::npos);
  GsfTestPing flags = three_beams();
  flags.beam_flags.push_back(0);
  EXPECT_NE(error_of(header + gsf_ping(flags)).find("beam flags hold 4 bytes for 3 beams"), std::string::npos);
  GsfTestPing far = three_beams();
  far.lat_e7 = 910000000;
  EXPECT_NE(error_of(header + gsf_ping(far)).find("is not a latitude and longitude"), std::string::npos);
  GsfTestPing many = three_beams();
  many.scales = {{1, 0x20, 100, 0}};
  many.scales.resize(1);
  std::string ping = gsf_ping_data(many);
  // A scale factor subrecord claiming more factors than it holds.
  ping[56 + 4] = 0x7F;
  EXPECT_NE(error_of(header + gsf_record(2, ping)).find("scale factor subrecord claims"), std::string::npos);
  // A subrecord running past its record.
  ping = gsf_ping_data(three_beams());
  ping[56] = 100, ping[57] = 0x7F;
  EXPECT_NE(error_of(header + gsf_record(2, ping)).find("past the record's end"), std::string::npos);
  EXPECT_NE(error_of(header + gsf_record(2, std::string(40, '\0'))).find("ping header needs 56 bytes, the record holds 40"),
            std::string::npos);
  EXPECT_NE(error_of(header + gsf_attitude(0, 0, {{0, 0, 0, 0, 0}}).substr(0, 20)).find("holds"), std::string::npos);
}

// Every truncation and every flipped byte of a small file ends in the file's
// records or an Error naming a record, never a crash or another exception.
TEST(Gsf, DamagedFilesGiveAnErrorNamingTheRecord) {
  const std::string file = two_ping_file();
  for (std::size_t n = 0; n < file.size(); ++n) {
    const std::string e = error_of(file.substr(0, n));
    if (e.empty()) continue;  // cut at a record boundary
    EXPECT_EQ(e.find("not an Error"), std::string::npos) << e;
    EXPECT_TRUE(e.find("record ") != std::string::npos || n == 0) << n << ": " << e;
  }
  EXPECT_NE(error_of(file.substr(0, file.size() - 3)).find("record 6 (swath bathymetry ping at byte"), std::string::npos);
  for (std::size_t i = 0; i < file.size(); ++i)
    for (const unsigned char x : {0x01, 0x80, 0xFF}) {
      std::string damaged = file;
      damaged[i] = static_cast<char>(damaged[i] ^ x);
      const std::string e = error_of(damaged);
      EXPECT_EQ(e.find("not an Error"), std::string::npos) << e;
    }
}

TEST(Gsf, AttitudeIsInterpolatedAcrossNorth) {
  const std::vector<io::GsfAttitude> a = {{10.0, 1.0, -2.0, 0.5, 359.0}, {11.0, 3.0, 2.0, 1.5, 1.0}};
  io::GsfAttitude at;
  ASSERT_TRUE(io::gsf_attitude_at(a, 10.25, at));
  EXPECT_DOUBLE_EQ(at.pitch_deg, 1.5);
  EXPECT_DOUBLE_EQ(at.roll_deg, -1.0);
  EXPECT_DOUBLE_EQ(at.heave_m, 0.75);
  EXPECT_NEAR(at.heading_deg, 359.5, 1e-9);
  EXPECT_FALSE(io::gsf_attitude_at(a, 9.0, at));
  EXPECT_FALSE(io::gsf_attitude_at(a, 11.5, at));
  EXPECT_FALSE(io::gsf_attitude_at({{0.0, 0, 0, 0, 0}, {5.0, 0, 0, 0, 0}}, 2.5, at));
}

// Two real EX1604 pings (tests/data/README.md): the depths of their valid
// beams are those of the mblist-form listing of the same pings, and the
// ship's position is the listing's to 1e-7 degrees.
TEST(Gsf, RealPingsMatchTheirListing) {
  const io::GsfFile f = io::read_gsf(AUVSURVEY_TEST_DATA "/ex1604-2pings.gsf");
  EXPECT_EQ(f.version, "GSF-v03.06");
  ASSERT_EQ(f.pings.size(), 2u);
  std::ifstream listing(AUVSURVEY_TEST_DATA "/ex1604-mblist.txt");
  std::string line;
  std::size_t row = 0;
  for (const io::GsfPing& p : f.pings) {
    EXPECT_EQ(p.beams, 432u);
    for (std::size_t k = 0; k < p.beams; ++k) {
      if (!p.beam_valid(k)) continue;
      ASSERT_TRUE(std::getline(listing, line)) << "more valid beams than the listing has";
      std::istringstream in(line);
      std::vector<double> v;
      std::vector<std::string> text;
      for (std::string field; std::getline(in, field, ',');) v.push_back(std::stod(field)), text.push_back(field);
      ASSERT_EQ(v.size(), 8u);
      EXPECT_NEAR(p.time, v[1], 5e-4);
      EXPECT_NEAR(p.longitude_deg, v[2], 1e-7);
      EXPECT_NEAR(p.latitude_deg, v[3], 1e-7);
      EXPECT_EQ(as_printed(p.depth[k], text[7]), text[7]) << "row " << row;
      ++row;
    }
  }
  EXPECT_EQ(row, 444u);
  EXPECT_FALSE(std::getline(listing, line));
  // The attitude record cut with the first ping is read whole.
  EXPECT_EQ(f.attitude.size(), 100u);
}

// Every beam of the real file against the table decoded beside it: every
// field prints as the table prints it (time to 1 ms, position to 1e-7
// degrees, attitude, depth and distances to 0.01, travel time to 1e-6 s),
// and the flag.
TEST(Gsf, EveryBeamOfEx1604MatchesTheDecodedTable) {
  const std::string dir = AUVSURVEY_SHARED_DATA "/multibeam-ex1604/";
  std::ifstream table(dir + "EX1604_beams_decoded.txt");
  if (!table) GTEST_SKIP() << "../shared/data is absent";
  const io::GsfFile f = io::read_gsf(dir + "0029_20160323_185603_EX1604_MB.gsf.mb121");
  ASSERT_EQ(f.pings.size(), 8u);
  std::size_t rows = 0, valid = 0;
  for (std::string line; std::getline(table, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    std::string t[15];
    for (std::string& x : t) in >> x;
    ASSERT_TRUE(in) << line;
    const auto ping = std::stoul(t[0]), beam = std::stoul(t[8]);
    ASSERT_LT(ping, f.pings.size());
    const io::GsfPing& p = f.pings[ping];
    ASSERT_LT(beam, p.beams);
    const double fields[15] = {0.0, p.time, p.latitude_deg, p.longitude_deg, p.heading_deg, p.pitch_deg, p.roll_deg,
                               p.heave_m, 0.0, p.depth[beam], p.across_track[beam], p.along_track[beam],
                               p.travel_time[beam], p.beam_angle[beam], 0.0};
    for (int c = 1; c < 14; ++c)
      if (c != 8) EXPECT_EQ(as_printed(fields[c], t[c]), t[c]) << "column " << c + 1 << ": " << line;
    EXPECT_EQ(std::to_string(p.beam_flags[beam]), t[14]) << line;
    // Two-way travel time x 1500 m/s / 2 is the slant range (the table's note).
    EXPECT_NEAR(p.travel_time[beam] * 750.0, std::hypot(p.depth[beam], p.across_track[beam], p.along_track[beam]),
                0.01 * p.travel_time[beam] * 750.0);
    ++rows;
    valid += p.beam_valid(beam);
  }
  EXPECT_EQ(rows, 8u * 432u);
  EXPECT_EQ(valid, 2369u);
  // The attitude records agree with each ping header's attitude.
  for (const io::GsfPing& p : f.pings) {
    io::GsfAttitude a;
    ASSERT_TRUE(io::gsf_attitude_at(f.attitude, p.time, a)) << p.time;
    EXPECT_NEAR(std::remainder(a.heading_deg - p.heading_deg, 360.0), 0.0, 0.05);
    EXPECT_NEAR(a.roll_deg, p.roll_deg, 0.05);
    EXPECT_NEAR(a.pitch_deg, p.pitch_deg, 0.05);
  }
}
