// oct-insert's insertion (map::OccupancyMap::insert_scan) against stock
// octomap::OcTree::insertPointCloud on the same scans, side by side in one
// process: multibeam-like pings (600 beams from 10 m) and stereo-like views
// (256 x 192 points from 3 m), at 0.1 m and 0.05 m. Prints points per second
// for both and their ratio (ours / stock; 1.0 = same speed).
//   build/bench/bench_insert [--benchmark_repetitions=5]
#include <benchmark/benchmark.h>
#include <octomap/OcTree.h>

#include <iomanip>
#include <iostream>
#include <map>

#include "../unit/map/scans.hpp"
#include "auvsurvey/map/occupancy_map.hpp"

using namespace auvsurvey;

namespace {

std::vector<synthetic::Scan> make_scans(int kind) {
  std::vector<synthetic::Scan> scans;
  if (kind == 0)
    for (int i = 0; i < 40; ++i) scans.push_back(synthetic::multibeam_ping(0.0, 0.25 * i, 10.0, 600));
  else
    for (int i = 0; i < 4; ++i) scans.push_back(synthetic::stereo_view(0.5 * i, 0.0, 3.0, 256, 192, i + 1));
  return scans;
}

std::size_t points_in(const std::vector<synthetic::Scan>& scans) {
  std::size_t n = 0;
  for (const auto& s : scans) n += s.points.size();
  return n;
}

void BM_Ours(benchmark::State& state) {
  const auto scans = make_scans(static_cast<int>(state.range(0)));
  const double res = state.range(1) / 100.0;
  const map::SensorModel model = state.range(0) == 0 ? map::SensorModel::sonar() : map::SensorModel::camera();
  for (auto _ : state) {
    map::OccupancyMap m(res);
    for (const auto& s : scans) m.insert_scan(s.points, s.origin, model);
    benchmark::DoNotOptimize(m.leaf_count());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * points_in(scans)));
}

void BM_Stock(benchmark::State& state) {
  const auto scans = make_scans(static_cast<int>(state.range(0)));
  const double res = state.range(1) / 100.0;
  const map::SensorModel model = state.range(0) == 0 ? map::SensorModel::sonar() : map::SensorModel::camera();
  std::vector<octomap::Pointcloud> clouds;
  for (const auto& s : scans) {
    octomap::Pointcloud c;
    for (const auto& p : s.points) c.push_back(p.x(), p.y(), p.z());
    clouds.push_back(c);
  }
  for (auto _ : state) {
    octomap::OcTree tree(res);
    tree.setProbHit(model.p_hit);
    tree.setProbMiss(model.p_miss);
    tree.setClampingThresMin(model.clamp_min);
    tree.setClampingThresMax(model.clamp_max);
    for (std::size_t i = 0; i < clouds.size(); ++i) {
      const auto& o = scans[i].origin;
      tree.insertPointCloud(clouds[i], octomap::point3d(o.x(), o.y(), o.z()), model.max_range);
    }
    benchmark::DoNotOptimize(tree.getNumLeafNodes());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * points_in(scans)));
}

// Alternate ours and stock per configuration so drift on a shared machine hits both.
void register_all() {
  for (int kind : {0, 1})
    for (int res_cm : {10, 5}) {
      benchmark::RegisterBenchmark("ours", BM_Ours)->Args({kind, res_cm})->Unit(benchmark::kMillisecond);
      benchmark::RegisterBenchmark("stock", BM_Stock)->Args({kind, res_cm})->Unit(benchmark::kMillisecond);
    }
}

class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const auto& run : runs) {
      if (run.run_type == Run::RT_Aggregate && run.aggregate_name != "median") continue;
      auto it = run.counters.find("items_per_second");
      if (it == run.counters.end()) continue;
      const std::string name = run.run_name.function_name;
      const std::string config = run.run_name.args;
      rates_[config][name] = it->second.value;
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    std::cout << "\nscan type   res    ours pts/s    stock pts/s   ratio ours/stock\n";
    for (const auto& [config, by] : rates_) {
      if (!by.count("ours") || !by.count("stock")) continue;
      const bool multibeam = config.rfind("0/", 0) == 0;
      const std::string res = config.substr(config.find('/') + 1) == "10" ? "0.10" : "0.05";
      std::cout << std::left << std::setw(11) << (multibeam ? "multibeam" : "stereo") << ' ' << res << "  "
                << std::right << std::setw(12) << std::fixed << std::setprecision(0) << by.at("ours") << "  "
                << std::setw(13) << by.at("stock") << "  " << std::setprecision(3) << by.at("ours") / by.at("stock")
                << '\n';
    }
  }

 private:
  std::map<std::string, std::map<std::string, double>> rates_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  register_all();
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
