// oct-insert's insertion (map::OccupancyMap::insert_scan) against stock
// octomap::OcTree::insertPointCloud on the same scans, side by side in one
// process, runs interleaved: multibeam-like pings (40 x 600 beams from 10 m)
// and stereo-like views (4 x 256 x 192 points from 3 m), at 0.1 m and 0.05 m.
//
// Per scan: stock insertPointCloud (which updates its tree as it goes)
// against ours, whose scans update the block grid and whose tree is written
// once when the map is next read: that write is timed apart, and "ours, all"
// is insertion plus the write. End to end: read a map of the first half of
// the scans (.bt), insert the second half, write it (.bt), stock's readBinary
// / insertPointCloud / writeBinary against OccupancyMap::read / insert_scan /
// write. Thread CPU seconds (the machine is shared), min / median / max over
// the repetitions; ratios are stock / ours of the medians (above 1: ours is
// faster). Every run also counts the leaves whose log-odds differ from stock's.
//   build/bench/bench_insert [REPETITIONS=5]
//   build/bench/bench_insert --peak ours|stock multibeam|stereo RES_CM SCALE MAP.bt OUT.bt
// (--peak: one end-to-end run, for /usr/bin/time -f %M; tests/bench/insert_memory.sh)
#include <octomap/OcTree.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "../unit/map/scans.hpp"
#include "auvsurvey/map/occupancy_map.hpp"
#include "timing.hpp"

using namespace auvsurvey;
using bench::cpu_seconds;
using bench::Spread;
using bench::spread;

namespace {



struct Case {
  bool multibeam;
  double resolution;
  std::vector<synthetic::Scan> scans;
  std::vector<octomap::Pointcloud> clouds;
  map::SensorModel model;
};

// `scale` times the scans over `scale` times the track (the peak memory runs
// want a map large enough to outweigh the libraries).
Case make_case(bool multibeam, double resolution, int scale = 1) {
  Case c{multibeam, resolution, {}, {}, multibeam ? map::SensorModel::sonar() : map::SensorModel::camera()};
  if (multibeam)
    for (int i = 0; i < 40 * scale; ++i) c.scans.push_back(synthetic::multibeam_ping(0.0, 0.25 * i, 10.0, 600));
  else
    for (int i = 0; i < 4 * scale; ++i)
      c.scans.push_back(synthetic::stereo_view(0.5 * (i % 8), 2.0 * (i / 8), 3.0, 256, 192, i + 1));
  for (const auto& s : c.scans) {
    octomap::Pointcloud cloud;
    for (const auto& p : s.points) cloud.push_back(p.x(), p.y(), p.z());
    c.clouds.push_back(cloud);
  }
  return c;
}

octomap::OcTree stock_tree(const Case& c) {
  octomap::OcTree tree(c.resolution);
  tree.setProbHit(c.model.p_hit);
  tree.setProbMiss(c.model.p_miss);
  tree.setClampingThresMin(c.model.clamp_min);
  tree.setClampingThresMax(c.model.clamp_max);
  return tree;
}

void stock_insert(octomap::OcTree& tree, const Case& c, std::size_t first, std::size_t last) {
  for (std::size_t i = first; i < last; ++i) {
    const auto& o = c.scans[i].origin;
    tree.insertPointCloud(c.clouds[i], octomap::point3d(o.x(), o.y(), o.z()), c.model.max_range);
  }
}

void ours_insert(map::OccupancyMap& m, const Case& c, std::size_t first, std::size_t last) {
  for (std::size_t i = first; i < last; ++i) m.insert_scan(c.scans[i].points, c.scans[i].origin, c.model);
}

// Leaves of `stock` whose log-odds `ours` does not have at the same key and depth.
std::size_t leaves_differing(const octomap::OcTree& ours, const octomap::OcTree& stock) {
  std::size_t bad = ours.getNumLeafNodes() == stock.getNumLeafNodes() ? 0 : 1;
  for (auto it = stock.begin_leafs(), end = stock.end_leafs(); it != end; ++it) {
    const octomap::OcTreeNode* node = ours.search(it.getKey(), it.getDepth());
    if (!node || node->getLogOdds() != it->getLogOdds()) ++bad;
  }
  return bad;
}

struct Timings {
  std::vector<double> stock, ours_insert, ours_write, ours_all;    // seconds a scan (write: a map)
  std::vector<double> stock_e2e, ours_e2e;                          // seconds a run
  std::size_t leaves = 0, differing = 0, e2e_differing = 0;
};

void run_once(const Case& c, const std::string& base, const std::string& out, Timings& t) {
  const double n = static_cast<double>(c.scans.size());
  octomap::OcTree stock = stock_tree(c);
  double t0 = cpu_seconds();
  stock_insert(stock, c, 0, c.scans.size());
  t.stock.push_back((cpu_seconds() - t0) / n);

  map::OccupancyMap ours(c.resolution);
  t0 = cpu_seconds();
  ours_insert(ours, c, 0, c.scans.size());
  const double inserted = cpu_seconds() - t0;
  t0 = cpu_seconds();
  const octomap::OcTree& tree = ours.octree();  // writes the block grid into the tree
  const double written = cpu_seconds() - t0;
  t.ours_insert.push_back(inserted / n);
  t.ours_write.push_back(written);
  t.ours_all.push_back((inserted + written) / n);
  t.leaves = stock.getNumLeafNodes();
  t.differing = std::max(t.differing, leaves_differing(tree, stock));

  // End to end, from the map of the first half.
  const std::size_t half = c.scans.size() / 2;
  t0 = cpu_seconds();
  {
    octomap::OcTree s(base);
    s.setProbHit(c.model.p_hit);
    s.setProbMiss(c.model.p_miss);
    s.setClampingThresMin(c.model.clamp_min);
    s.setClampingThresMax(c.model.clamp_max);
    stock_insert(s, c, half, c.scans.size());
    s.writeBinary(out + ".stock.bt");
  }
  t.stock_e2e.push_back(cpu_seconds() - t0);
  t0 = cpu_seconds();
  {
    map::OccupancyMap m = map::OccupancyMap::read(base);
    ours_insert(m, c, half, c.scans.size());
    m.write(out + ".ours.bt");
  }
  t.ours_e2e.push_back(cpu_seconds() - t0);
  octomap::OcTree a(out + ".stock.bt"), b(out + ".ours.bt");
  t.e2e_differing = std::max(t.e2e_differing, leaves_differing(b, a));
}

void write_base(const Case& c, const std::string& path) {
  octomap::OcTree tree = stock_tree(c);
  stock_insert(tree, c, 0, c.scans.size() / 2);
  tree.writeBinary(path);
}

void print_row(const char* what, const Spread& s, double scale, const char* unit) {
  std::printf("  %-26s min %9.3f  median %9.3f  max %9.3f %s\n", what, s.min * scale, s.median * scale,
              s.max * scale, unit);
}

int peak(int argc, char** argv) {
  if (argc != 8) {
    std::fprintf(stderr, "usage: bench_insert --peak ours|stock multibeam|stereo RES_CM SCALE MAP.bt OUT.bt\n");
    return 2;
  }
  const bool ours = std::strcmp(argv[2], "ours") == 0;
  const Case c =
      make_case(std::strcmp(argv[3], "multibeam") == 0, std::atoi(argv[4]) / 100.0, std::max(1, std::atoi(argv[5])));
  argv += 1;
  const std::string base = argv[5], out = argv[6];
  if (!std::filesystem::exists(base)) write_base(c, base);
  const std::size_t half = c.scans.size() / 2;
  if (ours) {
    map::OccupancyMap m = map::OccupancyMap::read(base);
    ours_insert(m, c, half, c.scans.size());
    m.write(out);
  } else {
    octomap::OcTree s(base);
    s.setProbHit(c.model.p_hit);
    s.setProbMiss(c.model.p_miss);
    s.setClampingThresMin(c.model.clamp_min);
    s.setClampingThresMax(c.model.clamp_max);
    stock_insert(s, c, half, c.scans.size());
    s.writeBinary(out);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::strcmp(argv[1], "--peak") == 0) return peak(argc, argv);
  const int reps = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
  const auto dir = std::filesystem::temp_directory_path() / ("bench_insert." + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::printf("insertion, thread CPU seconds; %d repetitions, ours and stock interleaved\n", reps);
  for (bool multibeam : {true, false})
    for (int res_cm : {10, 5}) {
      const Case c = make_case(multibeam, res_cm / 100.0);
      const std::string base = (dir / "base.bt").string(), out = (dir / "out").string();
      write_base(c, base);
      Timings t;
      for (int r = 0; r < reps; ++r) run_once(c, base, out, t);
      std::size_t points = 0;
      for (const auto& s : c.scans) points += s.points.size();
      std::printf("\n%s at %.2f m: %zu scans, %zu points; %zu leaves, %zu differ from stock (end to end: %zu)\n",
                  multibeam ? "multibeam" : "stereo", c.resolution, c.scans.size(), points, t.leaves, t.differing,
                  t.e2e_differing);
      const Spread stock = spread(t.stock), ins = spread(t.ours_insert), all = spread(t.ours_all);
      (void)all;
      const Spread se = spread(t.stock_e2e), oe = spread(t.ours_e2e);
      print_row("stock insertPointCloud", stock, 1e3, "ms a scan");
      print_row("ours insert_scan", ins, 1e3, "ms a scan");
      print_row("ours tree write", spread(t.ours_write), 1e3, "ms a map");
      print_row("ours, all", all, 1e3, "ms a scan");
      print_row("stock end to end", se, 1e3, "ms");
      print_row("ours end to end", oe, 1e3, "ms");
      // Ratios of the runs side by side (repetition r of each).
      auto ratios = [](const std::vector<double>& a, const std::vector<double>& b) {
        std::vector<double> r;
        for (std::size_t i = 0; i < a.size(); ++i) r.push_back(a[i] / b[i]);
        return spread(r);
      };
      const Spread per_scan = ratios(t.stock, t.ours_insert), with_write = ratios(t.stock, t.ours_all),
                   e2e = ratios(t.stock_e2e, t.ours_e2e);
      std::printf("  ratio stock/ours (min/median/max): per scan %.2f/%.2f/%.2f, with the write %.2f/%.2f/%.2f, "
                  "end to end %.2f/%.2f/%.2f\n",
                  per_scan.min, per_scan.median, per_scan.max, with_write.min, with_write.median, with_write.max,
                  e2e.min, e2e.median, e2e.max);
    }
  std::filesystem::remove_all(dir);
  return 0;
}
