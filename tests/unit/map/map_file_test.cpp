#include <gtest/gtest.h>
#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <sstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/map/occupancy_map.hpp"
#include "../scratch_dir.hpp"
#include "scans.hpp"

using namespace auvsurvey;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  return test_support::process_scratch_dir("auvsurvey-map-test-") / name;
}

map::OccupancyMap sample_map(double res = 0.1, map::MapFrame frame = {}) {
  map::OccupancyMap m(res, frame);
  for (int v = 0; v < 3; ++v) {
    auto scan = synthetic::stereo_view(0.7 * v, 0.0, 3.0, 64, 48, v + 1);
    for (auto& p : scan.points) p += frame.origin;
    m.insert_scan(scan.points, scan.origin + frame.origin, map::SensorModel::camera());
  }
  return m;
}

std::string data_part(const std::string& bytes) {
  const std::size_t at = bytes.find("\ndata\n");
  return bytes.substr(at + 6);
}

}  // namespace

TEST(MapFile, OtRoundTripKeepsEveryLogOddsAndTheFrame) {
  map::MapFrame frame;
  frame.origin = Eigen::Vector3d(500100.0, 8700200.0, -4000.0);
  frame.crs = "EPSG:32758";
  const map::OccupancyMap m = sample_map(0.1, frame);
  const fs::path path = scratch("m.ot");
  m.write(path.string());
  const map::OccupancyMap back = map::OccupancyMap::read(path.string());
  EXPECT_EQ(back.frame().origin, frame.origin);
  EXPECT_EQ(back.frame().crs, frame.crs);
  EXPECT_EQ(back.resolution(), 0.1);
  ASSERT_EQ(back.octree().size(), m.octree().size());
  for (auto it = m.octree().begin_leafs(); it != m.octree().end_leafs(); ++it) {
    const auto* node = back.octree().search(it.getKey(), it.getDepth());
    ASSERT_NE(node, nullptr);
    EXPECT_EQ(node->getLogOdds(), it->getLogOdds());
  }
}

TEST(MapFile, StockOctoMapReadsOurFiles) {
  const map::OccupancyMap m = sample_map();
  const fs::path ot = scratch("stock.ot"), bt = scratch("stock.bt");
  m.write(ot.string());
  m.write(bt.string());
  std::unique_ptr<octomap::AbstractOcTree> tree(octomap::AbstractOcTree::read(ot.string()));
  ASSERT_NE(tree, nullptr);
  auto* octree = dynamic_cast<octomap::OcTree*>(tree.get());
  ASSERT_NE(octree, nullptr);
  EXPECT_EQ(octree->size(), m.octree().size());
  octomap::OcTree from_bt(0.1);
  ASSERT_TRUE(from_bt.readBinary(bt.string()));
  EXPECT_GT(from_bt.size(), 0u);
}

TEST(MapFile, BtDataEqualStockWriteBinary) {
  const map::OccupancyMap m = sample_map();
  const fs::path bt = scratch("same.bt");
  m.write(bt.string());
  octomap::OcTree copy(m.octree());
  std::ostringstream stock;
  copy.writeBinary(stock);  // converts to maximum likelihood and prunes, as we do on a copy
  // The same tree bytes, then the camera-coverage record (map/coverage.hpp).
  const std::string ours = data_part(io::read_file(bt.string())), theirs = data_part(stock.str());
  ASSERT_GT(ours.size(), theirs.size());
  EXPECT_EQ(ours.substr(0, theirs.size()), theirs);
  EXPECT_EQ(ours.compare(theirs.size(), 28, "auvsurvey camera_coverage 1 "), 0);
}

TEST(MapFile, ReadsStockFilesWithoutFrameAsFrameZero) {
  const map::OccupancyMap m = sample_map();
  octomap::OcTree stock(m.octree());
  const fs::path ot = scratch("plain.ot"), bt = scratch("plain.bt");
  ASSERT_TRUE(stock.write(ot.string()));
  ASSERT_TRUE(stock.writeBinary(bt.string()));
  const auto a = map::OccupancyMap::read(ot.string());
  const auto b = map::OccupancyMap::read(bt.string());
  EXPECT_EQ(a.frame().origin, Eigen::Vector3d::Zero());
  EXPECT_EQ(a.octree().size(), m.octree().size());
  EXPECT_EQ(b.octree().size(), stock.size());
}

TEST(MapFile, FormatIsToldByContentNotName) {
  const map::OccupancyMap m = sample_map();
  const fs::path path = scratch("really-ot.bt.x");
  m.write(path.string(), map::MapFormat::ot);
  EXPECT_EQ(map::OccupancyMap::read(path.string()).octree().size(), m.octree().size());
}

TEST(MapFile, MalformedMapsAreErrors) {
  const map::OccupancyMap m = sample_map();
  const fs::path ot = scratch("good.ot"), bt = scratch("good.bt");
  m.write(ot.string());
  m.write(bt.string());
  const std::string good_ot = io::read_file(ot.string()), good_bt = io::read_file(bt.string());
  auto replace = [](std::string s, const std::string& from, const std::string& to) {
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"empty", ""},
      {"not a map", "hello\n"},
      {"header only", "# Octomap OcTree file\n"},
      {"truncated .ot", good_ot.substr(0, good_ot.size() - 7)},
      {"truncated .bt", good_bt.substr(0, good_bt.size() - 3)},
      {".ot cut in the header", good_ot.substr(0, 40)},
      {"zero resolution", replace(good_ot, "res 0.1", "res 0")},
      {"negative resolution", replace(good_bt, "res 0.1", "res -0.1")},
      {"nan resolution", replace(good_ot, "res 0.1", "res nan")},
      {"huge resolution", replace(good_ot, "res 0.1", "res 1e300")},
      {"wrong node count .ot", replace(good_ot, "size ", "size 1")},
      {"wrong node count .bt", replace(good_bt, "size ", "size 9")},
      {"other tree type", replace(good_ot, "id OcTree", "id ColorOcTree")},
      {"unknown keyword", replace(good_ot, "id OcTree", "id OcTree\nbogus 1")},
      {"no id", replace(good_ot, "id OcTree\n", "")},
  };
  for (const auto& [what, bytes] : cases) EXPECT_THROW(map::read_map_bytes(bytes, "bad"), Error) << what;
}

TEST(MapFile, DeepOrLoopingTreesAreRefused) {
  // A .bt whose every node claims an inner child forever would make OctoMap
  // recurse without bound; a .ot whose leaves claim children likewise.
  std::string bt = "# Octomap OcTree binary file\nid OcTree\nsize 40\nres 0.1\ndata\n";
  for (int i = 0; i < 40; ++i) bt += std::string("\x03\x00", 2);
  EXPECT_THROW(map::read_map_bytes(bt, "deep.bt"), Error);
  std::string ot = "# Octomap OcTree file\nid OcTree\nsize 40\nres 0.1\ndata\n";
  for (int i = 0; i < 40; ++i) ot += std::string("\x00\x00\x00\x00\x01", 5);
  EXPECT_THROW(map::read_map_bytes(ot, "deep.ot"), Error);
  // Non-finite log-odds in a .ot.
  std::string nan_ot = "# Octomap OcTree file\nid OcTree\nsize 1\nres 0.1\ndata\n" + std::string("\x00\x00\xc0\x7f\x00", 5);
  EXPECT_THROW(map::read_map_bytes(nan_ot, "nan.ot"), Error);
}

TEST(MapFile, EmptyMapRoundTrips) {
  map::OccupancyMap m(0.2);
  const fs::path bt = scratch("empty.bt"), ot = scratch("empty.ot");
  m.write(bt.string());
  m.write(ot.string());
  EXPECT_TRUE(map::OccupancyMap::read(bt.string()).empty());
  EXPECT_TRUE(map::OccupancyMap::read(ot.string()).empty());
}

TEST(MapFile, OutputNameMustSayTheFormat) {
  map::OccupancyMap m(0.2);
  EXPECT_THROW(m.write(scratch("map.txt").string()), UsageError);
}

// A .bt is written from the map's own tree, not from a maximum-likelihood
// copy of it; its bytes must be what the copy would have written (what
// OcTree::writeBinary writes), prune()'s early stop included.
TEST(MapFile, BinaryIsWhatAMaximumLikelihoodCopyWrites) {
  struct Setup {
    double res;
    bool stereo;
    int scans;
    double clamp_min, clamp_max;
  };
  for (const Setup& s : {Setup{0.1, false, 12, 0.12, 0.97}, Setup{0.05, true, 3, 0.12, 0.97},
                         Setup{0.1, true, 2, 0.4, 0.6}, Setup{0.2, false, 1, 0.12, 0.97}}) {
    map::OccupancyMap m(s.res);
    map::SensorModel model = s.stereo ? map::SensorModel::camera() : map::SensorModel::sonar();
    model.clamp_min = s.clamp_min;
    model.clamp_max = s.clamp_max;
    for (int i = 0; i < s.scans; ++i) {
      const auto scan = s.stereo ? synthetic::stereo_view(0.6 * i, 0.2 * i, 3.0, 64, 48, i + 1)
                                 : synthetic::multibeam_ping(0.0, 0.3 * i, 10.0, 200);
      m.insert_scan(scan.points, scan.origin, model);
    }
    octomap::OcTree copy(m.octree());
    copy.toMaxLikelihood();
    copy.prune();
    std::ostringstream reference;
    copy.writeBinaryData(reference);
    const std::string path = scratch("ml.bt").string();
    m.write(path);
    const std::string bytes = io::read_file(path);
    const std::size_t data = bytes.find("\ndata\n");
    ASSERT_NE(data, std::string::npos);
    EXPECT_NE(bytes.find("\nsize " + std::to_string(copy.size()) + "\n"), std::string::npos) << s.res;
    EXPECT_EQ(bytes.substr(data + 6, reference.str().size()), reference.str()) << s.res << ' ' << s.stereo;
    EXPECT_GT(copy.size(), 100u);
    // And the map itself keeps its probabilities.
    EXPECT_EQ(m.octree().size(), octomap::OcTree(m.octree()).size());
  }
}

TEST(MapFile, AFifoOrADeviceAsTheFrameSidecarIsRefusedWithoutBlocking) {
  // A stock copy (no frame header) reads its frame from the sidecar; a FIFO
  // there would block every reader of the map, /dev/zero would be read on.
  const map::OccupancyMap m = sample_map();
  octomap::OcTree stock(m.octree());
  const fs::path ot = scratch("fifo-frame.ot"), sidecar = scratch("fifo-frame.frame");
  ASSERT_TRUE(stock.write(ot.string()));
  fs::remove(sidecar);
  ASSERT_EQ(::mkfifo(sidecar.c_str(), 0600), 0);
  try {
    map::OccupancyMap::read(ot.string());
    FAIL() << "a FIFO sidecar was read";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), sidecar.string());
  }
  fs::remove(sidecar);
  if (fs::exists("/dev/zero")) {
    fs::create_symlink("/dev/zero", sidecar);
    EXPECT_THROW(map::OccupancyMap::read(ot.string()), Error);
    fs::remove(sidecar);
  }
}

TEST(MapFile, NoMapIsMadeThatCannotBeReadBack) {
  // The readers take frame origins of at most 1e9 m; the constructor refuses
  // more, so a tool cannot write a map (oct-insert of a point at x = 5e9) that
  // every tool then refuses.
  map::MapFrame far;
  far.origin = Eigen::Vector3d(5e9, 0.0, 0.0);
  EXPECT_THROW(map::OccupancyMap(0.05, far), Error);
  far.origin = Eigen::Vector3d(0.0, -1e20, 0.0);
  EXPECT_THROW(map::OccupancyMap(0.05, far), Error);
  // At the limit: written, and read back to the same origin.
  map::MapFrame edge;
  edge.origin = Eigen::Vector3d(1e9, -1e9, 100.0);
  map::OccupancyMap m(0.1, edge);
  auto scan = synthetic::multibeam_ping(0.0, 0.0, 10.0, 50);
  for (auto& p : scan.points) p += edge.origin;
  m.insert_scan(scan.points, scan.origin + edge.origin, map::SensorModel::sonar());
  const fs::path ot = scratch("edge-origin.ot");
  m.write(ot.string());
  EXPECT_EQ(map::OccupancyMap::read(ot.string()).frame().origin, edge.origin);
  // A sidecar past the limit is refused as the header is, not read with its
  // precision lost.
  octomap::OcTree stock(m.octree());
  const fs::path plain = scratch("far-sidecar.ot"), sidecar = scratch("far-sidecar.frame");
  ASSERT_TRUE(stock.write(plain.string()));
  for (const char* origin : {"1e15 0 0", "0 -1e20 0"}) {
    io::write_file_atomically(sidecar.string(), std::string("frame_origin ") + origin + "\nres 0.1\n");
    try {
      map::OccupancyMap::read(plain.string());
      FAIL() << "a sidecar origin of " << origin << " was read";
    } catch (const UsageError&) {
      FAIL() << "a bad sidecar is bad data (exit 1), not a usage error";
    } catch (const Error& e) {
      EXPECT_EQ(e.line(), 1);
    }
  }
  fs::remove(sidecar);
}
