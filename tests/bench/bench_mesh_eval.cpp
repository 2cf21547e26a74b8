// Stage timings of mesh-eval on a synthetic survey (the paper's 50 x 75 m at
// 0.1 m), and PCL against CGAL Poisson on the same input. Each benchmark
// reports, besides time, the mean error both ways against the analytic
// ground truth (counters to_truth_mm, from_truth_mm), so speed and accuracy
// are read side by side.
//
//   build/bench/bench_mesh_eval --benchmark_filter='/6/6'    (a 6 x 6 m patch: seconds)
//   build/bench/bench_mesh_eval                               (everything: minutes)
#include <benchmark/benchmark.h>

#include <chrono>
#include <map>
#include <random>

#include "../unit/eval/synthetic.hpp"
#include "auvsurvey/eval/evaluate.hpp"

using namespace auvsurvey;
using namespace auvsurvey::eval;

namespace {

constexpr double kResolution = 0.1;

struct Survey {
  std::vector<Eigen::Vector3d> points;  // occupied voxel centres
  io::TriangleMesh truth;
  Area area;
  double map_seconds = 0.0;
};

// One survey per size, built once: inserting it is not what is measured.
const Survey& survey(int width, int height) {
  static std::map<std::pair<int, int>, Survey> cache;
  auto it = cache.find({width, height});
  if (it != cache.end()) return it->second;
  Survey s;
  const auto start = std::chrono::steady_clock::now();
  const auto occupancy = synthetic::surveyed_map(0, 0, width, height, kResolution, kResolution, synthetic::seafloor);
  s.map_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  s.area = Area{{0, 0}, {static_cast<double>(width), static_cast<double>(height)}};
  s.points = occupied_voxel_centres(occupancy, s.area);
  // Ground truth at half the map's resolution, a little beyond the area.
  const double cell = 0.05;
  s.truth = synthetic::grid_mesh(-0.5, -0.5, static_cast<int>((width + 1) / cell), static_cast<int>((height + 1) / cell),
                                 cell, synthetic::seafloor);
  return cache.emplace(std::make_pair(width, height), std::move(s)).first->second;
}

EvaluationOptions options_for(const Survey& s) {
  EvaluationOptions options;
  options.area = s.area;
  options.icp = false;
  return options;
}

void report_errors(benchmark::State& state, const Survey& s, const io::TriangleMesh& mesh) {
  auto options = options_for(s);
  options.samples = 100000;
  const auto result = evaluate_mesh(mesh, s.truth, options);
  state.counters["points"] = static_cast<double>(s.points.size());
  state.counters["faces"] = static_cast<double>(mesh.faces.size());
  state.counters["to_truth_mm"] = 1000.0 * result.to_truth.mean;
  state.counters["from_truth_mm"] = 1000.0 * result.from_truth.mean;
  state.counters["hausdorff_mm"] = 1000.0 * result.hausdorff;
  state.counters["rug_mse_1m"] = result.rugosity.size() > 1 ? result.rugosity[1].mse : 0.0;
}

void BM_MakeMap(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  for (auto _ : state) {
    const auto occupancy = synthetic::surveyed_map(0, 0, w, h, kResolution, kResolution, synthetic::seafloor);
    benchmark::DoNotOptimize(occupancy.leaf_count());
  }
}

void BM_VoxelCentres(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const auto occupancy = synthetic::surveyed_map(0, 0, w, h, kResolution, kResolution, synthetic::seafloor);
  for (auto _ : state) benchmark::DoNotOptimize(occupied_voxel_centres(occupancy, std::nullopt).size());
}

void reconstruct(benchmark::State& state, ReconstructionMethod method, PoissonEngine engine) {
  const Survey& s = survey(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  ReconstructionOptions options;
  options.method = method;
  options.engine = engine;
  Reconstruction r;
  for (auto _ : state) r = reconstruct_surface(s.points, kResolution, options);
  report_errors(state, s, r.mesh);
}
void BM_Heightfield(benchmark::State& state) { reconstruct(state, ReconstructionMethod::heightfield, PoissonEngine::pcl); }
void BM_PoissonPcl(benchmark::State& state) { reconstruct(state, ReconstructionMethod::poisson, PoissonEngine::pcl); }
void BM_PoissonCgal(benchmark::State& state) { reconstruct(state, ReconstructionMethod::poisson, PoissonEngine::cgal); }

// The stages after reconstruction, on the height-field surface.
void BM_Icp(benchmark::State& state) {
  const Survey& s = survey(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  ReconstructionOptions ro;
  ro.method = ReconstructionMethod::heightfield;
  const auto mesh = reconstruct_surface(s.points, kResolution, ro).mesh;
  std::mt19937_64 rng(1);
  std::vector<Eigen::Vector3d> normals;
  const auto target = sample_surface(s.truth, 200000, rng, &normals);
  const auto source = sample_surface(mesh, 50000, rng);
  IcpOptions io;
  for (auto _ : state) benchmark::DoNotOptimize(align_icp(source, target, io, normals).fitness_m2);
}

void BM_Distances(benchmark::State& state) {
  const Survey& s = survey(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  ReconstructionOptions ro;
  ro.method = ReconstructionMethod::heightfield;
  const auto mesh = reconstruct_surface(s.points, kResolution, ro).mesh;
  std::mt19937_64 rng(1);
  const auto a = sample_surface(mesh, 200000, rng), b = sample_surface(s.truth, 200000, rng);
  for (auto _ : state) {
    // Both directions, tree building included: what mesh-eval does.
    benchmark::DoNotOptimize(summarize(SurfaceDistance(s.truth).distances(a)).mean);
    benchmark::DoNotOptimize(summarize(SurfaceDistance(mesh).distances(b)).mean);
  }
}

void BM_Rugosity(benchmark::State& state) {
  const Survey& s = survey(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  ReconstructionOptions ro;
  ro.method = ReconstructionMethod::heightfield;
  const auto mesh = reconstruct_surface(s.points, kResolution, ro).mesh;
  for (auto _ : state)
    for (double size : {0.5, 1.0, 2.0, 4.0}) {
      const auto e = window_rugosity(mesh, s.area, size);
      const auto t = window_rugosity(s.truth, s.area, size);
      benchmark::DoNotOptimize(compare_rugosity(e, t, 0.95).mse);
    }
}

}  // namespace

#define SIZES Args({6, 6})->Args({10, 15})->Args({50, 75})->Unit(benchmark::kMillisecond)->Iterations(1)
BENCHMARK(BM_MakeMap)->SIZES;
BENCHMARK(BM_VoxelCentres)->SIZES;
BENCHMARK(BM_Heightfield)->SIZES;
BENCHMARK(BM_PoissonPcl)->SIZES;
BENCHMARK(BM_PoissonCgal)->SIZES;
BENCHMARK(BM_Icp)->SIZES;
BENCHMARK(BM_Distances)->SIZES;
BENCHMARK(BM_Rugosity)->SIZES;
BENCHMARK_MAIN();
