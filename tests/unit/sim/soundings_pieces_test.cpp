// Issue 28: a soundings table streamed into a map set in pieces of whole
// pings gives the pings read whole, the same errors, and the one map's voxels.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "../scratch_dir.hpp"
#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/map/map_set.hpp"
#include "auvsurvey/sim/multibeam_soundings.hpp"

using namespace auvsurvey;
using auvsurvey::test_support::ScratchDirTest;

namespace {

// A 6 m line of pings along x, 41 beams each over a rippled floor.
std::vector<sim::SonarPing> line_of_pings() {
  std::vector<sim::SonarPing> pings;
  for (int k = 0; k < 60; ++k) {
    sim::SonarPing p;
    p.id = 100 + k;
    p.time = 0.1 * k;
    p.origin = Eigen::Vector3d(0.1 * k, 2.0, 4.0);
    for (int b = 0; b < 41; ++b) {
      const double y = 2.0 + 4.0 * std::tan((-30.0 + 1.5 * b) * M_PI / 180.0);
      p.soundings.emplace_back(p.origin.x(), y, 0.2 * std::sin(1.3 * p.origin.x()) * std::cos(0.9 * y));
      p.beams.push_back(b);
    }
    pings.push_back(std::move(p));
  }
  return pings;
}

class SoundingsPieces : public ScratchDirTest {};

}  // namespace

TEST_F(SoundingsPieces, PiecesHoldWholePingsInOrder) {
  const auto pings = line_of_pings();
  sim::write_soundings_file(path("s.csv"), pings);
  const auto whole = sim::read_soundings_file(path("s.csv"));
  for (const std::size_t bytes : {std::size_t{1}, std::size_t{500}, std::size_t{7000}, std::size_t{1} << 26}) {
    std::vector<sim::SonarPing> got;
    std::size_t pieces = 0;
    sim::for_each_soundings_piece(path("s.csv"), 20000.0, bytes, [&](std::vector<sim::SonarPing>&& piece) {
      ++pieces;
      for (auto& p : piece) got.push_back(std::move(p));
    });
    ASSERT_EQ(got.size(), whole.size()) << bytes;
    for (std::size_t i = 0; i < got.size(); ++i) {
      EXPECT_EQ(got[i].id, whole[i].id);
      EXPECT_EQ(got[i].origin, whole[i].origin);
      EXPECT_EQ(got[i].soundings, whole[i].soundings);
      EXPECT_EQ(got[i].beams, whole[i].beams);
    }
    if (bytes == 1) EXPECT_EQ(pieces, whole.size());  // a ping a piece
    if (bytes == (std::size_t{1} << 26)) EXPECT_EQ(pieces, 1u);
  }
}

TEST_F(SoundingsPieces, AnErrorNamesTheFilesLine) {
  auto pings = line_of_pings();
  sim::write_soundings_file(path("s.csv"), pings);
  std::string text = io::read_file(path("s.csv"));
  // Line 2000 (a row of the 49th ping) gets a point 1e6 m off.
  std::size_t at = 0;
  for (int l = 1; l < 2000; ++l) at = text.find('\n', at) + 1;
  const std::size_t eol = text.find('\n', at);
  std::string row = text.substr(at, eol - at);
  row = row.substr(0, row.rfind(',', row.rfind(',') - 1)) + ",1e6,0";  // z_m, beam
  text = text.substr(0, at) + row + text.substr(eol);
  file("bad.csv", text);
  long line_whole = 0, line_pieces = 0;
  try {
    sim::read_soundings_file(path("bad.csv"));
  } catch (const Error& e) {
    line_whole = e.line();
  }
  try {
    sim::for_each_soundings_piece(path("bad.csv"), 20000.0, 3000, [](std::vector<sim::SonarPing>&&) {});
  } catch (const Error& e) {
    line_pieces = e.line();
  }
  EXPECT_EQ(line_whole, 2000);
  EXPECT_EQ(line_pieces, 2000);
}

TEST_F(SoundingsPieces, StreamedIntoTilesTheyAreTheOneMap) {
  const auto pings = line_of_pings();
  sim::write_soundings_file(path("s.csv"), pings);
  std::optional<map::OccupancyMap> one;
  map::NewMapOptions new_map;
  new_map.resolution = 0.1;
  const auto r1 = sim::insert_pings(one, sim::read_soundings_file(path("s.csv")), map::SensorModel::sonar(), new_map);
  std::optional<map::MapSet> set;
  const auto r2 = sim::insert_soundings_file_tiled(set, path("set"), path("s.csv"), 20000.0, map::SensorModel::sonar(),
                                                   new_map, 1.6, 1.6, sim::FootprintOptions{}, {}, 2000);
  EXPECT_EQ(r1.soundings, r2.soundings);
  EXPECT_EQ(r1.pings, r2.pings);
  EXPECT_EQ(r1.ping_spacing_m, r2.ping_spacing_m);
  EXPECT_EQ(r1.footprint_m, r2.footprint_m);
  EXPECT_GT(r2.tiles_written, 4u);
  const map::OccupancyMap merged = set->merged();
  std::vector<std::tuple<double, double, double, double, float>> a, b;
  one->for_each_leaf([&](const map::Leaf& l) { a.emplace_back(l.center.x(), l.center.y(), l.center.z(), l.size, l.log_odds); });
  merged.for_each_leaf([&](const map::Leaf& l) { b.emplace_back(l.center.x(), l.center.y(), l.center.z(), l.size, l.log_odds); });
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  EXPECT_GT(a.size(), 1000u);
  EXPECT_TRUE(a == b);
}
