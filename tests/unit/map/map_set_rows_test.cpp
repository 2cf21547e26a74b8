// A map set written by one job a row of tiles (TiledInserter's tile_row,
// MapSet::join; issue 28 item 5): the rows' jobs together write the
// sequential run's tiles and index, byte for byte, new or updated.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>

#include "../scratch_dir.hpp"
#include "auvsurvey/core/error.hpp"
#include "auvsurvey/map/map_set.hpp"
#include "scans.hpp"

using namespace auvsurvey;
using auvsurvey::test_support::ScratchDirTest;

namespace {

// Pings along x and along y, and camera views: rays that cross rows.
std::vector<map::Scan> scans() {
  std::vector<map::Scan> out;
  for (double x = 0.3; x < 6.0; x += 0.4) {
    const auto ping = synthetic::multibeam_ping(x, 2.5, 4.0, 90);
    out.push_back({ping.origin, ping.points, {}, map::SensorModel::sonar(), 0.0});
  }
  for (double x = 1.0; x < 5.5; x += 1.5) {
    const auto view = synthetic::stereo_view(x, 2.0, 2.0, 32, 24, 3);
    out.push_back({view.origin, view.points, {}, map::SensorModel::camera(), 0.05});
  }
  return out;
}

// Every file of the folder (spill folders left out), by name.
std::map<std::string, std::string> files(const std::string& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::ifstream in(e.path(), std::ios::binary);
    out[e.path().filename().string()] = std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  return out;
}

map::MapSetIndex small_index() {
  map::MapSetIndex index;
  index.resolution = 0.1;
  index.tile_edge = 1.6;  // the 6 x 5 m site in rows -1 to 4
  index.margin = 0.8;
  return index;
}

class MapSetRowsTest : public ScratchDirTest {};

}  // namespace

TEST_F(MapSetRowsTest, RowsTogetherAreTheSequentialSet) {
  const auto all = scans();
  const map::MapSetIndex index = small_index();
  {
    const map::MapSet set = map::MapSet::create(path("seq"), index);
    map::TiledInserter inserter(set, false);
    for (const auto& s : all) inserter.add(s, "scan");
    inserter.finish();
  }
  std::size_t written = 0;
  for (int row = -3; row <= 6; ++row) {
    const map::MapSet set = map::MapSet::join(path("rows"), index);
    map::TiledInserter inserter(set, false, row);
    for (const auto& s : all) inserter.add(s, "scan");
    const std::size_t tiles = inserter.finish().tiles_written;
    for (const auto& key : set.tiles()) EXPECT_TRUE(key.y != row || tiles > 0);
    written += tiles;
  }
  const auto seq = files(path("seq")), rows = files(path("rows"));
  EXPECT_GT(seq.size(), 12u);
  EXPECT_EQ(written + 1, seq.size());  // the tiles and the index
  EXPECT_TRUE(seq == rows);

  // Updating row by row is updating the whole set.
  {
    const map::MapSet set = map::MapSet::open(path("seq"));
    map::TiledInserter inserter(set, true);
    for (std::size_t i = 0; i < all.size(); i += 2) inserter.add(all[i], "scan");
    inserter.finish();
  }
  for (int row = -3; row <= 6; ++row) {
    const map::MapSet set = map::MapSet::open(path("rows"));
    map::TiledInserter inserter(set, true, row);
    for (std::size_t i = 0; i < all.size(); i += 2) inserter.add(all[i], "scan");
    inserter.finish();
  }
  EXPECT_TRUE(files(path("seq")) == files(path("rows")));
  EXPECT_NE(files(path("seq")), seq);
}

TEST_F(MapSetRowsTest, AJobJoinsOnlyTheSameIndexAndANewRowOnly) {
  const map::MapSetIndex index = small_index();
  const map::MapSet first = map::MapSet::join(path("set"), index);
  {
    map::TiledInserter inserter(first, false, 1);
    for (const auto& s : scans()) inserter.add(s, "scan");
    EXPECT_GT(inserter.finish().tiles_written, 0u);
  }
  // Another job of the same run: the same index, another row.
  const map::MapSet second = map::MapSet::join(path("set"), index);
  EXPECT_NO_THROW(map::TiledInserter(second, false, 2));
  // The row again, or a new set over it, is refused; updating it is not.
  EXPECT_THROW(map::TiledInserter(second, false, 1), Error);
  EXPECT_THROW(map::TiledInserter(second, false), Error);
  EXPECT_NO_THROW(map::TiledInserter(second, true, 1));
  // A job of other options.
  map::MapSetIndex other = index;
  other.margin = 0.4;
  EXPECT_THROW(map::MapSet::join(path("set"), other), Error);
  EXPECT_THROW(map::MapSet::create(path("set"), index), Error);
  // No spill folder is left.
  for (const auto& e : std::filesystem::directory_iterator(path("set")))
    EXPECT_EQ(e.path().filename().string().find(".spill"), std::string::npos);
}
