// MB-System mblist listings read natively (sim/mblist_soundings.hpp).
#include <gtest/gtest.h>

#include <cmath>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/sim/mblist_soundings.hpp"

using namespace auvsurvey;

namespace {

std::string error_of(const std::string& text) {
  try {
    sim::mblist_soundings(text, "b.txt", {});
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Mblist, RecognisedByItsFirstLine) {
  EXPECT_TRUE(sim::looks_like_mblist("0,1458759353.856,167.4759910,8.7115166,0.000,167.4670236,8.7077383,4088.09\n"));
  EXPECT_TRUE(sim::looks_like_mblist("# mblist\n\n0\t1\t165\t0\t0\t165\t0.001\t100\n"));
  EXPECT_TRUE(sim::looks_like_mblist("0 1 165 0 0 165 0.001 100"));
  EXPECT_FALSE(sim::looks_like_mblist("ping_id,time_s,sensor_x_m,sensor_y_m,sensor_z_m,x_m,y_m,z_m\n0,0,0,0,1,0,0,0\n"));
  EXPECT_FALSE(sim::looks_like_mblist("0,1,165,0,0,165,0.001\n"));
  EXPECT_FALSE(sim::looks_like_mblist(""));
}

// On UTM zone 58's central meridian at the equator, a beam 0.001 degrees
// north of its sensor lies 110.6 m x 0.9996 up the grid; depths become z.
TEST(Mblist, PingsAreGroupedAndProjected) {
  sim::MblistReport report;
  const auto pings = sim::mblist_soundings(
      "0,10,165,0,2,165,0.001,100\n0,10,165,0,2,165.001,0,101\n1,11,165,0.0001,2,-195,0,102\n", "b.txt", {}, &report);
  EXPECT_EQ(report.crs, "EPSG:32658");
  EXPECT_EQ(report.beams, 3u);
  ASSERT_EQ(pings.size(), 2u);
  EXPECT_EQ(pings[0].soundings.size(), 2u);
  EXPECT_NEAR(pings[0].origin.x(), 500000.0, 1e-6);
  EXPECT_DOUBLE_EQ(pings[0].origin.z(), -2.0);
  EXPECT_NEAR(pings[0].soundings[0].y(), 110.574 * 0.9996, 0.01);
  EXPECT_DOUBLE_EQ(pings[0].soundings[1].z(), -101.0);
  EXPECT_EQ(pings[1].id, 1);
  EXPECT_DOUBLE_EQ(pings[1].time, 11.0);
  // 195 degrees west is 165 east.
  EXPECT_NEAR(pings[1].soundings[0].x(), 500000.0, 1e-6);
}

TEST(Mblist, BadLinesAreRefusedWithTheirNumber) {
  EXPECT_NE(error_of("0,1,165,0,0,165,0,100\n0,1,165,0,0,165,0\n").find("b.txt:2: an mblist line has 7 fields"),
            std::string::npos);
  EXPECT_NE(error_of("0,1,165,0,0,165,0,nan\n").find("b.txt:1: field 8 'nan' is not a finite number"), std::string::npos);
  EXPECT_NE(error_of("0.5,1,165,0,0,165,0,100\n").find("b.txt:1: ping number 0.5 is not an integer"), std::string::npos);
  EXPECT_NE(error_of("0,1,165,95,0,165,0,100\n").find("b.txt:1: longitude 165, latitude 95 is not a position"),
            std::string::npos);
  EXPECT_NE(error_of("0,1,165,0,0,166,0,100\n").find("b.txt:1: beam lies"), std::string::npos);
  EXPECT_NE(error_of("# nothing\n").find("b.txt: the mblist listing has no beams"), std::string::npos);
  EXPECT_NE(error_of("0,1,165,0,0,165,0,1e9\n").find("b.txt:1: depth 1000000000 m is absurd"), std::string::npos);
}
