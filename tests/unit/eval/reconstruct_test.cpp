// Reconstruction: degenerate input is refused before PCL or CGAL sees it, a
// surveyed analytic surface comes back within a voxel, and the voxel centres
// of pruned leaves are expanded.
#include <gtest/gtest.h>

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/stage_error.hpp"
#include "auvsurvey/eval/evaluate.hpp"
#include "synthetic.hpp"

using namespace auvsurvey;
using namespace auvsurvey::eval;

namespace {

std::vector<ReconstructionOptions> every_method() {
  ReconstructionOptions pcl, cgal, height;
  cgal.engine = PoissonEngine::cgal;
  height.method = ReconstructionMethod::heightfield;
  return {pcl, cgal, height};
}

std::vector<Eigen::Vector3d> grid_points(int n, double cell, double (*height)(double, double)) {
  std::vector<Eigen::Vector3d> points;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) points.emplace_back(i * cell, j * cell, height(i * cell, j * cell));
  return points;
}

}  // namespace

TEST(Reconstruction, DegenerateInputIsAnError) {
  const std::vector<std::vector<Eigen::Vector3d>> degenerate = {
      {},
      {{1, 2, 3}},
      {{1, 2, 3}, {2, 2, 3}},
      {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3}, {4, 4, 4}},                // collinear
      std::vector<Eigen::Vector3d>(50, Eigen::Vector3d(5, 5, 5)),             // identical
      {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {std::nan(""), 1, 1}, {1, 1, 0.5}},  // NaN
  };
  for (const auto& options : every_method())
    for (std::size_t i = 0; i < degenerate.size(); ++i)
      EXPECT_THROW(reconstruct_surface(degenerate[i], 0.1, options), Error)
          << method_name(options.method) << "/" << engine_name(options.engine) << " case " << i;
  // Coplanar points leave Poisson's indicator function undetermined (and
  // crash CGAL 5.5); a height field of them is a plane.
  const auto flat = grid_points(10, 0.1, [](double, double) { return 0.0; });
  for (const auto& options : every_method()) {
    if (options.method == ReconstructionMethod::poisson) {
      EXPECT_THROW(reconstruct_surface(flat, 0.1, options), Error) << engine_name(options.engine);
    } else {
      const auto r = reconstruct_surface(flat, 0.1, options);
      EXPECT_EQ(r.mesh.faces.size(), 2u * 9u * 9u);
    }
  }
  EXPECT_THROW(estimate_normals({}, 16), Error);
  EXPECT_THROW(poisson_cgal({{0, 0, 0}}, {{0, 0, 1}}, 0.1), Error);
  EXPECT_THROW(poisson_pcl({{0, 0, 0}}, {{0, 0, 1}}, 8), Error);
}

// A stage's refusal names the stage, not a file; the tool names the file.
TEST(Reconstruction, RefusalCarriesItsStage) {
  try {
    reconstruct_surface({{1, 2, 3}}, 0.1, ReconstructionOptions{});
    FAIL() << "one point was reconstructed";
  } catch (const StageError& e) {
    EXPECT_EQ(e.file(), "");
    EXPECT_EQ(e.stage(), "reconstruction");
    EXPECT_EQ(std::string(e.what()), "reconstruction: " + e.what_failed());
    const StageError named = e.in_file("survey.pcd");
    EXPECT_EQ(named.file(), "survey.pcd");
    EXPECT_EQ(named.stage(), "reconstruction");
    EXPECT_EQ(std::string(named.what()), "survey.pcd: reconstruction: " + e.what_failed());
  }
}

TEST(Reconstruction, NormalsPointUp) {
  const auto points = grid_points(20, 0.1, [](double x, double y) { return 0.5 * x - 0.2 * y; });
  const auto normals = estimate_normals(points, 16);
  const Eigen::Vector3d expected = Eigen::Vector3d(-0.5, 0.2, 1.0).normalized();
  for (const auto& n : normals) EXPECT_NEAR(n.dot(expected), 1.0, 1e-5);
}

TEST(Reconstruction, HeightfieldOfAGridIsExact) {
  const auto points = grid_points(21, 0.25, [](double x, double y) { return 0.3 * x + 0.1 * y * y; });
  ReconstructionOptions options;
  options.method = ReconstructionMethod::heightfield;
  const auto r = reconstruct_surface(points, 0.25, options);
  ASSERT_EQ(r.mesh.vertices.size(), points.size());
  EXPECT_EQ(r.mesh.faces.size(), 2u * 20u * 20u);
  auto sorted = [](std::vector<Eigen::Vector3d> v) {
    std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return std::tie(a.x(), a.y()) < std::tie(b.x(), b.y()); });
    return v;
  };
  const auto got = sorted(r.mesh.vertices), want = sorted(points);
  for (std::size_t i = 0; i < points.size(); ++i) EXPECT_LT((got[i] - want[i]).norm(), 1e-12);
}

TEST(Reconstruction, PrunedLeavesExpandToVoxels) {
  map::OccupancyMap occupancy(0.1);
  // The eight voxels of one aligned 0.2 m block, all hit once: OctoMap prunes them into one leaf.
  std::vector<Eigen::Vector3d> hits;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k) hits.emplace_back(0.05 + 0.1 * i, 0.05 + 0.1 * j, 0.05 + 0.1 * k);
  occupancy.insert_scan(hits, Eigen::Vector3d(0.1, 0.1, 0.1), map::SensorModel::camera());
  std::size_t big = 0;
  occupancy.for_each_leaf([&](const map::Leaf& leaf) { big += leaf.probability > 0.5 && leaf.size > 0.15; });
  EXPECT_EQ(big, 1u);
  auto centres = occupied_voxel_centres(occupancy, std::nullopt);
  ASSERT_EQ(centres.size(), 8u);
  std::sort(centres.begin(), centres.end(), [](const auto& a, const auto& b) {
    return std::tie(a.x(), a.y(), a.z()) < std::tie(b.x(), b.y(), b.z());
  });
  std::sort(hits.begin(), hits.end(), [](const auto& a, const auto& b) {
    return std::tie(a.x(), a.y(), a.z()) < std::tie(b.x(), b.y(), b.z());
  });
  for (std::size_t i = 0; i < 8; ++i) EXPECT_LT((centres[i] - hits[i]).norm(), 1e-6);  // OctoMap keys are float
  EXPECT_EQ(occupied_voxel_centres(occupancy, Area{{0, 0}, {0.1, 0.1}}).size(), 2u);
}

TEST(Reconstruction, SurveyedSurfaceComesBackWithinAVoxel) {
  const double resolution = 0.1;
  const auto occupancy = synthetic::surveyed_map(0, 0, 6, 6, resolution, 0.05, synthetic::seafloor);
  const auto truth = synthetic::grid_mesh(-1, -1, 160, 160, 0.05, synthetic::seafloor);
  const auto points = occupied_voxel_centres(occupancy, Area{{0, 0}, {6, 6}});
  ASSERT_GT(points.size(), 3000u);
  EvaluationOptions options;
  options.area = Area{{0.5, 0.5}, {5.5, 5.5}};
  options.samples = 20000;
  options.icp = false;
  options.window_sizes = {1.0};
  for (const auto& method : every_method()) {
    options.reconstruction = method;
    const auto result = evaluate(points, resolution, truth, options);
    const std::string name = result.method;
    // Voxel centres lie within half a voxel diagonal of the surface.
    EXPECT_LT(result.to_truth.mean, 0.5 * resolution) << name;
    EXPECT_LT(result.from_truth.mean, 0.5 * resolution) << name;
    EXPECT_LT(result.hausdorff, 3 * resolution) << name;
    ASSERT_EQ(result.rugosity.size(), 1u);
    EXPECT_GT(result.rugosity[0].windows, 15u) << name;
    EXPECT_LT(result.rugosity[0].mse, 0.01) << name;
  }
}

// The sub-voxel top surface as a reconstruction's input: one point per
// column, near the surface the camera saw, where voxel centres step by a
// voxel. On a tilted plane (rugosity 1 about its own plane) the height field
// of the sub-voxel points scores almost exactly 1; that of the voxel centres
// scores the steps.
TEST(Reconstruction, SubvoxelTopSurfaceHasNoVoxelSteps) {
  const double resolution = 0.1;
  const auto plane = [](double x, double y) { return 0.15 * x + 0.04 * y + 0.013; };
  const auto occupancy = synthetic::surveyed_map(0, 0, 6, 6, resolution, 0.025, plane);
  const auto truth = synthetic::grid_mesh(-1, -1, 160, 160, 0.05, plane);
  const Area area{{0, 0}, {6, 6}};
  const auto voxels = surface_points(occupancy, area, metrics::TopSurface::voxel);
  EXPECT_EQ(voxels, occupied_voxel_centres(occupancy, area));
  const auto tops = surface_points(occupancy, area, metrics::TopSurface::subvoxel);
  ASSERT_EQ(tops.size(), 3600u);  // every 0.1 m column of the 6 x 6 m map once
  double worst = 0.0;
  for (const auto& p : tops) {
    EXPECT_NEAR(std::fmod(p.x() + 1e-6, resolution), 0.05, 1e-5);  // on the column centres
    // A column's hits span 0.019 m; where they straddle two voxels only the
    // top voxel's count, so the mean sits up to half of that above the plane.
    worst = std::max(worst, std::abs(p.z() - plane(p.x(), p.y())));
  }
  EXPECT_LT(worst, 0.01);
  EXPECT_TRUE(surface_points(occupancy, Area{{10, 10}, {11, 11}}, metrics::TopSurface::subvoxel).empty());

  EvaluationOptions options;
  options.area = Area{{0.5, 0.5}, {5.5, 5.5}};
  options.samples = 20000;
  options.icp = false;
  options.window_sizes = {1.0};
  options.reconstruction.method = ReconstructionMethod::heightfield;
  const auto stepped = evaluate(voxels, resolution, truth, options);
  const auto smooth = evaluate(tops, resolution, truth, options);
  ASSERT_EQ(smooth.rugosity.size(), 1u);
  EXPECT_EQ(smooth.rugosity[0].windows, 25u);
  EXPECT_LT(smooth.rugosity[0].mse, 1e-4);
  EXPECT_GT(stepped.rugosity[0].mse, 10.0 * smooth.rugosity[0].mse);
  EXPECT_LT(smooth.to_truth.mean, 0.005);
}

// PCL's Poisson runs one solve at a time in a process; the others run in
// worker processes, which must give the same mesh to the bit.
TEST(Reconstruction, PclPoissonInAWorkerProcessIsTheSameMesh) {
  const auto points =
      grid_points(30, 0.1, [](double x, double y) { return 0.3 * std::sin(2 * x) * std::cos(3 * y); });
  const auto normals = estimate_normals(points, 16);
  const io::TriangleMesh here = poisson_pcl(points, normals, 6);
  ASSERT_GT(here.faces.size(), 100u);
  const io::TriangleMesh worker = poisson_pcl(points, normals, 6, PoissonProcess::worker);
  EXPECT_TRUE(worker.vertices == here.vertices);
  EXPECT_TRUE(worker.faces == here.faces);
  // Three threads at once: one solves in this process, the others in workers.
  std::vector<io::TriangleMesh> meshes(3);
  std::vector<std::thread> threads;
  for (auto& mesh : meshes) threads.emplace_back([&] { mesh = poisson_pcl(points, normals, 6); });
  for (auto& t : threads) t.join();
  for (const auto& mesh : meshes) {
    EXPECT_TRUE(mesh.vertices == here.vertices);
    EXPECT_TRUE(mesh.faces == here.faces);
  }
}

namespace {

// The pids of this process's children whose name starts with `name`.
std::vector<pid_t> children_named(const std::string& name) {
  std::vector<pid_t> found;
  for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
    const std::string pid = entry.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream stat(entry.path() / "stat");
    std::string line;
    if (!std::getline(stat, line)) continue;
    // pid (comm) state ppid ...
    const std::size_t open = line.find('('), close = line.rfind(')');
    if (open == std::string::npos || close == std::string::npos) continue;
    std::istringstream rest(line.substr(close + 2));
    char state;
    long ppid = 0;
    rest >> state >> ppid;
    if (ppid == ::getpid() && line.compare(open + 1, name.size(), name) == 0) found.push_back(std::stoi(pid));
  }
  return found;
}

}  // namespace

// A worker killed in the middle of its solve (SIGKILL, as an OOM killer or a
// user's kill -9 does) is no answer about the points: the solve is done
// again and gives the same mesh; it never comes back as an error, which the
// scorer would take for a tile with no surface and drop.
TEST(Reconstruction, AKilledPoissonWorkerIsRetriedNotDropped) {
  if (!std::filesystem::exists("/proc/self/stat")) GTEST_SKIP() << "no /proc";
  const auto points =
      grid_points(80, 0.05, [](double x, double y) { return 0.3 * std::sin(2 * x) * std::cos(3 * y); });
  const auto normals = estimate_normals(points, 16);
  const io::TriangleMesh here = poisson_pcl(points, normals, 8);
  // Worker-only solves are retried in a new worker; shared ones (three at
  // once: one in this process, the others in workers) in this process.
  for (PoissonProcess where : {PoissonProcess::worker, PoissonProcess::shared}) {
    const int n = where == PoissonProcess::worker ? 1 : 3;
    std::atomic<int> done{0};
    std::vector<io::TriangleMesh> meshes(n);
    std::vector<std::string> errors(n);
    std::vector<std::thread> solves;
    for (int k = 0; k < n; ++k)
      solves.emplace_back([&, k] {
        try {
          meshes[k] = poisson_pcl(points, normals, 8, where);
        } catch (const std::exception& e) {
          errors[k] = e.what();
        }
        ++done;
      });
    int killed = 0;
    for (int i = 0; i < 20000 && done < n && killed == 0; ++i) {
      for (pid_t pid : children_named("auvsurvey-poiss")) killed += ::kill(pid, SIGKILL) == 0;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    for (auto& t : solves) t.join();
    EXPECT_GT(killed, 0) << "no worker was seen to kill";
    for (int k = 0; k < n; ++k) {
      EXPECT_EQ(errors[k], "");
      EXPECT_TRUE(meshes[k].vertices == here.vertices);
      EXPECT_TRUE(meshes[k].faces == here.faces);
    }
  }
}
