// GSF pings into soundings in a projected CRS: the beams' level offsets
// land on the geodesic and then in the grid, so that grid convergence
// (0.37 degrees at EX1604, 26 m across its 4 km swath) is not lost.
#include <gtest/gtest.h>

#include <cmath>

#include "../gsf_writer.hpp"
#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/warning.hpp"
#include "auvsurvey/io/geodetic.hpp"
#include "auvsurvey/io/gsf.hpp"
#include "auvsurvey/sim/gsf_soundings.hpp"

using namespace auvsurvey;
using namespace auvsurvey::test_support;

namespace {

constexpr double kDeg = M_PI / 180.0;

// One ping at (lon, lat) with heading `heading_deg` and beams at the given
// (along, across) offsets in metres and depth 100 m; beam flags as given.
io::GsfFile one_ping(double lon, double lat, double heading_deg, const std::vector<std::pair<double, double>>& offsets,
                     std::vector<std::uint8_t> flags = {}) {
  GsfTestPing p;
  p.lon_e7 = static_cast<std::int32_t>(std::lround(lon * 1e7));
  p.lat_e7 = static_cast<std::int32_t>(std::lround(lat * 1e7));
  p.heading_c = static_cast<std::uint16_t>(std::lround(heading_deg * 100));
  p.beams = static_cast<std::uint16_t>(offsets.size());
  p.scales = {{1, 0x40, 100, 0}, {2, 0x40, 100, 0}, {3, 0x40, 100, 0}};
  GsfArray depth{1, 4, {}}, across{2, 4, {}}, along{3, 4, {}};
  for (const auto& [a, c] : offsets) {
    depth.raw.push_back(10000);
    along.raw.push_back(std::llround(a * 100));
    across.raw.push_back(std::llround(c * 100));
  }
  p.arrays = {depth, across, along};
  p.beam_flags = std::move(flags);
  return io::parse_gsf(gsf_header() + gsf_ping(p), "t.gsf");
}

}  // namespace

// On the central meridian of UTM zone 58 (165 E) at the equator grid north
// is true north and the scale is k0 = 0.9996: a beam 1000 m ahead of a
// north-going ship lies 999.6 m up the grid, one 500 m to starboard of an
// east-going ship 499.8 m down it.
TEST(GsfSoundings, OffsetsFollowTheHeadingOnTheCentralMeridian) {
  sim::GsfSoundingReport report;
  auto pings = sim::gsf_soundings(one_ping(165.0, 0.0, 0.0, {{1000.0, 0.0}, {0.0, 500.0}}), "t.gsf", {}, &report);
  EXPECT_EQ(report.crs, "EPSG:32658");
  ASSERT_EQ(pings.size(), 1u);
  const auto& p = pings[0];
  EXPECT_NEAR(p.origin.x(), 500000.0, 1e-6);
  EXPECT_NEAR(p.origin.y(), 0.0, 1e-6);
  EXPECT_EQ(p.origin.z(), 0.0);
  ASSERT_EQ(p.soundings.size(), 2u);
  EXPECT_NEAR(p.soundings[0].x() - p.origin.x(), 0.0, 1e-6);
  EXPECT_NEAR(p.soundings[0].y() - p.origin.y(), 999.6, 1e-3);
  EXPECT_NEAR(p.soundings[1].x() - p.origin.x(), 499.8, 1e-3);
  EXPECT_DOUBLE_EQ(p.soundings[0].z(), -100.0);

  pings = sim::gsf_soundings(one_ping(165.0, 0.0, 90.0, {{0.0, 500.0}}), "t.gsf", {}, nullptr);
  EXPECT_NEAR(pings[0].soundings[0].y() - pings[0].origin.y(), -499.8, 1e-3);
  EXPECT_NEAR(pings[0].soundings[0].x() - pings[0].origin.x(), 0.0, 1e-6);
}

// Off the central meridian grid north turns from true north by the
// convergence, gamma = atan(tan(lon - lon0) sin(lat)) (0.375 degrees at the
// EX1604 ship): a beam 4 km ahead of a north-going ship lies 26 m west of
// the ship in the grid, which turning the offsets by the heading in the
// grid would miss.
TEST(GsfSoundings, GridConvergenceIsKept) {
  const double lon = 167.475991, lat = 8.7115166;
  const auto pings = sim::gsf_soundings(one_ping(lon, lat, 0.0, {{4000.0, 0.0}}), "t.gsf", {}, nullptr);
  const Eigen::Vector3d d = pings[0].soundings[0] - pings[0].origin;
  const double gamma = std::atan(std::tan((lon - 165.0) * kDeg) * std::sin(lat * kDeg));
  EXPECT_NEAR(std::atan2(-d.x(), d.y()), gamma, 2e-5);
  EXPECT_LT(d.x(), -25.0);
}

TEST(GsfSoundings, FlaggedBeamsAndIgnoredPingsAreLeftOut) {
  sim::GsfSoundingReport report;
  const auto pings =
      sim::gsf_soundings(one_ping(165.0, 10.0, 0.0, {{0, -10}, {0, 0}, {0, 10}}, {1, 0, 9}), "t.gsf", {}, &report);
  ASSERT_EQ(pings.size(), 1u);
  EXPECT_EQ(pings[0].beams, std::vector<int>{1});
  EXPECT_EQ(report.beams, 1u);
  EXPECT_EQ(report.beams_flagged, 2u);
  const auto none = sim::gsf_soundings(one_ping(165.0, 10.0, 0.0, {{0, 0}}, {1}), "t.gsf", {}, &report);
  EXPECT_TRUE(none.empty());
  EXPECT_EQ(report.pings_ignored, 1u);
}

TEST(GsfSoundings, AGivenCrsIsUsedAndAbsurdBeamsAreRefused) {
  sim::GsfSoundingOptions options;
  options.crs = "EPSG:32659";  // the next zone east: still a valid projection here
  sim::GsfSoundingReport report;
  const auto pings = sim::gsf_soundings(one_ping(167.0, 8.0, 0.0, {{0, 0}}), "t.gsf", options, &report);
  EXPECT_EQ(report.crs, "EPSG:32659");
  EXPECT_LT(pings[0].origin.x(), 500000.0);  // west of zone 59's meridian (171 E)
  options.crs = "EPSG:4326";
  EXPECT_THROW(sim::gsf_soundings(one_ping(167.0, 8.0, 0.0, {{0, 0}}), "t.gsf", options, nullptr), Error);
  options.crs.clear();
  options.max_distance = 110.0;
  try {
    sim::gsf_soundings(one_ping(167.0, 8.0, 0.0, {{0, 0}, {0, 60}}), "t.gsf", options, nullptr);
    FAIL() << "a beam 116.6 m from its ship was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("t.gsf: record 2 (ping 0): beam 1 lies 116.6"), std::string::npos) << e.what();
  }
}

TEST(GsfSoundings, UnknownRecordsAreWarnedAbout) {
  std::vector<std::string> warnings;
  const WarningFn old = set_warning_handler([&](const std::string& m) { warnings.push_back(m); });
  GsfTestPing p;
  p.beams = 1;
  p.scales = {{1, 0x40, 100, 0}, {2, 0x40, 100, 0}, {3, 0x40, 100, 0}};
  p.arrays = {{1, 4, {1000}}, {2, 4, {0}}, {3, 4, {0}}};
  const io::GsfFile f = io::parse_gsf(gsf_header() + gsf_record(42, "new") + gsf_ping(p) + gsf_record(43, "x"), "t.gsf");
  sim::gsf_soundings(f, "dir/t.gsf", {}, nullptr);
  set_warning_handler(old);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], "dir/t.gsf: skipped 2 GSF records of unknown type");
}

// The geodesic step against the parallel: 4 km due east at 60 N ends 2.2 m
// south of the parallel (d^2 tan(lat) / 2N), not on it.
TEST(GsfSoundings, OffsetsFollowTheGeodesic) {
  double lon, lat;
  io::offset_lonlat(10.0, 60.0, 4000.0, 0.0, lon, lat);
  const double drop_m = (60.0 - lat) * kDeg * 6.383454e6;  // meridian radius at 60 N
  EXPECT_NEAR(drop_m, 4000.0 * 4000.0 * std::tan(60.0 * kDeg) / (2.0 * 6.394209e6), 0.01);
  io::offset_lonlat(10.0, 60.0, 0.0, 0.0, lon, lat);
  EXPECT_EQ(lon, 10.0);
  EXPECT_EQ(lat, 60.0);
}
