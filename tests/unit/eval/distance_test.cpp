// Mesh error and ICP against closed forms: a mesh against itself, against a
// shifted copy, a known rigid motion, and a real coral pair cross-checked
// with CloudCompare.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <sstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/eval/evaluate.hpp"
#include "synthetic.hpp"

using namespace auvsurvey;
using namespace auvsurvey::eval;
using synthetic::grid_mesh;

namespace {

EvaluationOptions quick_options() {
  EvaluationOptions options;
  options.samples = 20000;
  options.window_sizes = {1.0, 2.0};
  return options;
}

io::TriangleMesh swell_mesh(double shift_x = 0, double shift_y = 0, double shift_z = 0) {
  // Swells in both directions, so that ICP is constrained along every axis.
  return grid_mesh(0, 0, 100, 100, 0.1, [&](double x, double y) {
    const double u = x - shift_x, v = y - shift_y;
    return shift_z + 0.5 * std::sin(2 * M_PI * u / 5.0) * std::cos(2 * M_PI * v / 4.0) + 0.2 * std::sin(2 * M_PI * u / 3.0);
  });
}

}  // namespace

TEST(Sampling, IsUniformOverArea) {
  // Two triangles of areas 1 and 3: samples fall 1:3.
  io::TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 2, 0}, {10, 0, 0}, {13, 0, 0}, {10, 2, 0}};
  mesh.faces = {{0, 1, 2}, {3, 4, 5}};
  std::mt19937_64 rng(7);
  const auto samples = sample_surface(mesh, 40000, rng);
  std::size_t in_second = 0;
  for (const auto& p : samples) in_second += p.x() >= 10.0;
  EXPECT_NEAR(static_cast<double>(in_second) / samples.size(), 0.75, 0.01);
  // Inside the triangle, the mean is its centroid.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  for (const auto& p : samples)
    if (p.x() >= 10.0) mean += p, ++n;
  mean /= static_cast<double>(n);
  EXPECT_NEAR(mean.x(), 11.0, 0.02);
  EXPECT_NEAR(mean.y(), 2.0 / 3.0, 0.02);
}

TEST(Sampling, SameSeedSameSamples) {
  const auto mesh = swell_mesh();
  std::mt19937_64 a(3), b(3), c(4);
  EXPECT_EQ(sample_surface(mesh, 100, a), sample_surface(mesh, 100, b));
  EXPECT_NE(sample_surface(mesh, 100, a), sample_surface(mesh, 100, c));
}

TEST(SurfaceDistance, PointToTriangleClosedForms) {
  io::TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.faces = {{0, 1, 2}};
  const SurfaceDistance distance(mesh);
  EXPECT_DOUBLE_EQ(distance.distance({0.2, 0.2, 0.5}), 0.5);               // above the face
  EXPECT_DOUBLE_EQ(distance.distance({2, 0, 0}), 1.0);                     // beyond a corner
  EXPECT_NEAR(distance.distance({1, 1, 0}), std::sqrt(0.5), 1e-15);        // off the hypotenuse
  EXPECT_NEAR(distance.distance({-3, 0.5, 4}), 5.0, 1e-15);                // off an edge, 3-4-5
}

TEST(SurfaceDistance, KeepsMillimetresAtUtmOffsets) {
  io::TriangleMesh mesh;
  const Eigen::Vector3d utm(500000.0, 7000000.0, -40.0);
  mesh.vertices = {utm, utm + Eigen::Vector3d(10, 0, 0), utm + Eigen::Vector3d(0, 10, 0)};
  mesh.faces = {{0, 1, 2}};
  EXPECT_NEAR(SurfaceDistance(mesh).distance(utm + Eigen::Vector3d(1, 1, 0.0012)), 0.0012, 1e-9);
}

TEST(MeshError, MeshAgainstItselfIsZero) {
  auto options = quick_options();
  options.icp = false;
  const auto mesh = swell_mesh();
  const auto result = evaluate_mesh(mesh, mesh, options);
  EXPECT_LT(result.to_truth.max, 1e-12);
  EXPECT_LT(result.from_truth.max, 1e-12);
  EXPECT_LT(result.hausdorff, 1e-12);
  for (const auto& r : result.rugosity) {
    EXPECT_GT(r.windows, 0u);
    EXPECT_LT(r.mse, 1e-20);
  }
}

TEST(MeshError, ShiftedPlaneGivesTheShift) {
  auto options = quick_options();
  options.icp = false;
  const double d = 0.07;
  const auto truth = grid_mesh(0, 0, 20, 20, 0.5, [](double, double) { return 0.0; });
  const auto shifted = grid_mesh(0, 0, 20, 20, 0.5, [&](double, double) { return d; });
  const auto result = evaluate_mesh(shifted, truth, options);
  for (const auto* s : {&result.to_truth, &result.from_truth}) {
    EXPECT_NEAR(s->mean, d, 1e-12);
    EXPECT_NEAR(s->rms, d, 1e-12);
    EXPECT_NEAR(s->max, d, 1e-12);
    EXPECT_LT(s->stddev, 1e-9);
  }
}

TEST(MeshError, IcpRecoversAShift) {
  auto options = quick_options();
  options.icp_options.max_correspondence_distance = 0.5;
  options.icp_options.iterations = 100;
  const Eigen::Vector3d shift(0.08, -0.05, 0.06);
  const auto truth = swell_mesh();
  const auto moved = transformed(truth, Eigen::Isometry3d(Eigen::Translation3d(shift)));
  // Only the overlap: the shifted copy sticks out of the truth's area.
  options.area = Area{{0.5, 0.5}, {9.5, 9.5}};
  auto no_icp = options;
  no_icp.icp = false;
  const auto before = evaluate_mesh(moved, truth, no_icp);
  EXPECT_GT(before.to_truth.mean, 0.03);
  const auto after = evaluate_mesh(moved, truth, options);
  ASSERT_TRUE(after.icp);
  EXPECT_TRUE(after.icp->converged);
  EXPECT_LT((after.icp->transform.translation() + shift).norm(), 0.005);
  EXPECT_LT(after.from_truth.mean, 0.002);
}

TEST(MeshError, IcpRecoversARotationAndTranslation) {
  IcpOptions options;
  options.max_correspondence_distance = 0.5;
  options.iterations = 200;
  const auto truth = swell_mesh();
  std::mt19937_64 rng(11);
  std::vector<Eigen::Vector3d> normals;
  const auto target = sample_surface(truth, 20000, rng, &normals);
  // A rigid motion about the patch centre: yaw 3 deg, roll 1.5 deg, pitch -1 deg.
  const Eigen::Vector3d centre(5, 5, 0);
  const Eigen::Isometry3d motion = Eigen::Translation3d(centre + Eigen::Vector3d(0.06, 0.04, -0.05)) *
                                   Eigen::AngleAxisd(0.0524, Eigen::Vector3d::UnitZ()) *
                                   Eigen::AngleAxisd(-0.0175, Eigen::Vector3d::UnitY()) *
                                   Eigen::AngleAxisd(0.0262, Eigen::Vector3d::UnitX()) * Eigen::Translation3d(-centre);
  std::vector<Eigen::Vector3d> source;
  for (const auto& p : sample_surface(truth, 20000, rng))
    if (p.x() > 1 && p.x() < 9 && p.y() > 1 && p.y() < 9) source.push_back(motion * p);
  for (const bool point_to_plane : {true, false}) {
    const IcpResult result = align_icp(source, target, options, point_to_plane ? normals : std::vector<Eigen::Vector3d>{});
    EXPECT_TRUE(result.converged);
    const Eigen::Isometry3d residual = result.transform * motion;  // identity when recovered
    const double tolerance = point_to_plane ? 1.0 : 3.0;  // point-to-point is pulled toward the samples
    EXPECT_LT(Eigen::AngleAxisd(residual.linear()).angle(), 0.002 * tolerance) << point_to_plane;
    EXPECT_LT((residual * centre - centre).norm(), 0.005 * tolerance) << point_to_plane;
    // The floor of the fitness is the target's sample spacing (7 cm here).
    EXPECT_LT(result.fitness_m2, 0.003);
  }
}

TEST(MeshError, IcpRefusesTooFewPoints) {
  const std::vector<Eigen::Vector3d> target = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 1}};
  EXPECT_THROW(align_icp({}, target, {}), Error);
  EXPECT_THROW(align_icp({{0, 0, 0}}, target, {}), Error);
  EXPECT_THROW(align_icp(target, {}, {}), Error);
  EXPECT_THROW(align_icp({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, target, {}), Error);  // collinear
}

TEST(MeshError, SameSeedSameSummary) {
  auto options = quick_options();
  const auto truth = swell_mesh();
  const auto moved = transformed(truth, Eigen::Isometry3d(Eigen::Translation3d(0.01, 0.0, 0.02)));
  std::ostringstream a, b;
  write_summary_csv(a, evaluate_mesh(moved, truth, options), options, true);
  write_summary_csv(b, evaluate_mesh(moved, truth, options), options, true);
  EXPECT_EQ(a.str(), b.str());
  const std::string header = a.str().substr(0, a.str().find('\n'));
  EXPECT_NE(header.find("to_truth_mean_m"), std::string::npos);
  EXPECT_NE(header.find("rugosity_mse_1m"), std::string::npos);
}

TEST(MeshError, ValidatesMeshes) {
  io::TriangleMesh bad;
  EXPECT_THROW(validate_mesh(bad, "m"), Error);  // no faces
  bad.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  bad.faces = {{0, 1, 3}};
  EXPECT_THROW(validate_mesh(bad, "m"), Error);  // index out of range
  bad.faces = {{0, 1, -1}};
  EXPECT_THROW(validate_mesh(bad, "m"), Error);
  bad.faces = {{0, 1, 2}};
  bad.vertices[2].z() = std::nan("");
  EXPECT_THROW(validate_mesh(bad, "m"), Error);  // NaN vertex
  bad.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  EXPECT_THROW(validate_mesh(bad, "m"), Error);  // no area
  EXPECT_THROW(SurfaceDistance{bad}, Error);
}

// The coral pair of habtools, vertices of mcap.ply to the surface of
// mcap2.ply, against CloudCompare 2.11.3 (Debian), run as
//   xvfb-run -a CloudCompare -SILENT -AUTO_SAVE OFF -M_EXPORT_FMT PLY -PLY_EXPORT_FMT ASCII
//     -O mcap.ply -O mcap2.ply -c2m_dist -SAVE_MESHES FILE "a_c2m.ply b.ply"
// and the absolute values of its C2M distances summarized: over 5568 vertices
// mean 0.000642935 m, RMS 0.000875374 m, max 0.00578481 m; the other way
// (-O mcap2.ply -O mcap.ply), over 17100 vertices, mean 0.000919647 m, RMS
// 0.00289769 m, max 0.0173468 m. CloudCompare stores float32, so agreement
// is to a few micrometres.
TEST(MeshError, CoralPairAgreesWithCloudCompare) {
  const std::string dir = std::string(AUVSURVEY_SHARED_DATA) + "/coral-mcap";
  if (!std::filesystem::exists(dir + "/mcap.ply")) GTEST_SKIP() << "needs " << dir;
  const auto a = io::read_mesh(dir + "/mcap.ply");
  const auto b = io::read_mesh(dir + "/mcap2.ply");
  ASSERT_EQ(a.vertices.size(), 5568u);
  const auto stats = summarize(SurfaceDistance(b).distances(a.vertices));
  EXPECT_NEAR(stats.mean, 0.000642935, 5e-6);
  EXPECT_NEAR(stats.rms, 0.000875374, 5e-6);
  EXPECT_NEAR(stats.max, 0.00578481, 5e-6);
  const auto back = summarize(SurfaceDistance(a).distances(b.vertices));
  EXPECT_EQ(back.samples, 17100u);
  EXPECT_NEAR(back.mean, 0.000919647, 5e-6);
  EXPECT_NEAR(back.rms, 0.00289769, 5e-6);
  EXPECT_NEAR(back.max, 0.0173468, 5e-6);
}
