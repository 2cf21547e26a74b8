// The ICP motion is reported about the truth's centroid, so georeferenced
// inputs read as local ones; the reconstruction is scored inside the area
// only, unless the whole mesh is asked for.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <sstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/warning.hpp"
#include "auvsurvey/eval/evaluate.hpp"
#include "synthetic.hpp"

using namespace auvsurvey;
using namespace auvsurvey::eval;
using synthetic::grid_mesh;

namespace {

io::TriangleMesh swell(double x0, double y0) {
  return grid_mesh(x0, y0, 80, 80, 0.1, [&](double x, double y) {
    const double u = x - x0, v = y - y0;
    return 0.5 * std::sin(2 * M_PI * u / 5.0) * std::cos(2 * M_PI * v / 4.0) + 0.2 * std::sin(2 * M_PI * u / 3.0);
  });
}

io::TriangleMesh shifted(io::TriangleMesh mesh, const Eigen::Vector3d& by) {
  for (auto& v : mesh.vertices) v += by;
  return mesh;
}

std::string column(const std::string& csv, const std::string& name) {
  std::istringstream in(csv);
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  std::istringstream h(header), r(row);
  std::string a, b;
  while (std::getline(h, a, ',') && std::getline(r, b, ','))
    if (a == name) return b;
  return "?";
}

}  // namespace

TEST(IcpFrame, ShiftedInputsGiveTheSameTranslation) {
  EvaluationOptions options;
  options.samples = 20000;
  options.window_sizes = {2.0};
  options.icp_options.max_correspondence_distance = 0.5;
  options.icp_options.iterations = 100;
  const Eigen::Vector3d utm(500000.0, 8700000.0, 0.0);
  // A small rotation about a point of the survey and a shift: the motion
  // about the truth's centroid is what ICP must undo.
  const Eigen::Isometry3d motion = Eigen::Translation3d(0.05, -0.04, 0.03) * Eigen::Translation3d(4, 4, 0) *
                                   Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitZ()) * Eigen::Translation3d(-4, -4, 0);
  const auto truth = swell(0, 0);
  const auto estimate = transformed(truth, motion);
  options.area = Area{{0.5, 0.5}, {7.5, 7.5}};
  const auto local = evaluate_mesh(estimate, truth, options);
  auto far = options;
  far.area = Area{{0.5 + utm.x(), 0.5 + utm.y()}, {7.5 + utm.x(), 7.5 + utm.y()}};
  const auto georeferenced = evaluate_mesh(shifted(estimate, utm), shifted(truth, utm), far);
  ASSERT_TRUE(local.icp && georeferenced.icp);
  EXPECT_NEAR((georeferenced.icp->centre - local.icp->centre - utm).norm(), 0.0, 1e-6);
  const Eigen::Vector3d t0 = local.icp->local.translation(), t1 = georeferenced.icp->local.translation();
  EXPECT_LT((t1 - t0).norm(), 2e-4) << t0.transpose() << " vs " << t1.transpose();
  EXPECT_LT(Eigen::AngleAxisd(local.icp->local.linear().transpose() * georeferenced.icp->local.linear()).angle(), 1e-5);
  // The world translation about the origin would differ by R c - c, metres here.
  EXPECT_GT((georeferenced.icp->transform.translation() - local.icp->transform.translation()).norm(), 1.0);
  // The tables carry the local translation and the centre.
  std::ostringstream a, b;
  write_summary_csv(a, local, options, true);
  write_summary_csv(b, georeferenced, far, true);
  EXPECT_NEAR(std::stod(column(a.str(), "icp_tx_m")), std::stod(column(b.str(), "icp_tx_m")), 2e-4);
  EXPECT_NEAR(std::stod(column(a.str(), "icp_ty_m")), std::stod(column(b.str(), "icp_ty_m")), 2e-4);
  EXPECT_NEAR(std::stod(column(b.str(), "icp_centre_y_m")) - utm.y(), std::stod(column(a.str(), "icp_centre_y_m")), 1e-6);
  // It undoes the motion: about the centre c the inverse moves p to R^-1 (p - c) + c + t.
  const Eigen::Vector3d c = local.icp->centre;
  const Eigen::Isometry3d undo = motion.inverse();
  EXPECT_LT((t0 - (undo * c - c)).norm(), 0.005);
  EXPECT_LT(local.from_truth.mean, 0.002);
}

TEST(Clipping, ReconstructionOutsideTheTruthIsNotScored) {
  EvaluationOptions options;
  options.icp = false;
  options.samples = 20000;
  options.window_sizes = {1.0};
  const double d = 0.01;
  const auto truth = grid_mesh(0, 0, 8, 8, 0.5, [](double, double) { return 0.0; });
  // The estimate runs 1 m past the truth on every side, d above it.
  const auto estimate = grid_mesh(-1, -1, 12, 12, 0.5, [&](double, double) { return d; });
  const auto clipped = evaluate_mesh(estimate, truth, options);
  EXPECT_NEAR(clipped.to_truth.mean, d, 1e-12);
  EXPECT_NEAR(clipped.to_truth.max, d, 1e-12);
  EXPECT_NEAR(clipped.outside_area_m2, 36.0 - 16.0, 1e-9);
  EXPECT_NEAR(mesh_area(clipped.reconstruction.mesh), 16.0, 1e-9);
  auto whole = options;
  whole.whole_mesh = true;
  const auto all = evaluate_mesh(estimate, truth, whole);
  EXPECT_GT(all.to_truth.max, 0.7);  // a corner 1 m out in x and y
  EXPECT_GT(all.to_truth.mean, 3 * d);
  EXPECT_EQ(all.outside_area_m2, 0.0);
  // Distances from the truth do not change.
  EXPECT_NEAR(all.from_truth.mean, clipped.from_truth.mean, 1e-12);
}

TEST(Clipping, CutsTrianglesExactlyAtTheArea) {
  // Triangles of 1.3 m across an area whose edges cut them anywhere.
  const auto mesh = grid_mesh(-0.4, -0.9, 5, 5, 1.3, [](double x, double y) { return 0.3 * x + 0.1 * y; });
  const Area area{{0.25, 0.1}, {3.05, 2.6}};
  const auto cut = clip_mesh(mesh, area);
  EXPECT_NEAR(mesh_area(cut), area.width() * area.height() * std::sqrt(1 + 0.09 + 0.01), 1e-9);
  for (const auto& v : cut.vertices) EXPECT_TRUE(area.contains(v.x(), v.y()));
  EXPECT_TRUE(clip_mesh(mesh, Area{{100, 100}, {101, 101}}).faces.empty());
}

TEST(FarPoints, AreLeftOutWithAWarningAndChangeNothingElse) {
  EvaluationOptions options;
  options.icp = false;
  options.samples = 5000;
  options.window_sizes = {1.0};
  options.reconstruction.method = ReconstructionMethod::heightfield;
  const auto height = [](double x, double y) { return 0.2 * std::sin(x) * std::cos(y); };
  const auto truth = grid_mesh(0, 0, 40, 40, 0.1, height);  // 4 x 4 m, the margin is 4 m
  std::vector<Eigen::Vector3d> points;
  for (int j = 0; j < 40; ++j)
    for (int i = 0; i < 40; ++i) points.emplace_back(0.05 + 0.1 * i, 0.05 + 0.1 * j, height(0.05 + 0.1 * i, 0.05 + 0.1 * j));
  std::vector<std::string> warnings;
  const auto previous = set_warning_handler([&](const std::string& m) { warnings.push_back(m); });
  const auto clean = evaluate(points, 0.1, truth, options);
  EXPECT_EQ(clean.far_points, 0u);
  EXPECT_TRUE(warnings.empty());
  // Each far in one axis: past x, past y, below z, and at the corner of 2^31 m.
  auto noisy = points;
  for (const Eigen::Vector3d p : {Eigen::Vector3d(8.1, 2, 0), Eigen::Vector3d(2, -4.1, 0), Eigen::Vector3d(2, 2, -4.5),
                                  Eigen::Vector3d(2147483649.0, 2147483649.0, 0)})
    noisy.push_back(p);
  const auto dropped = evaluate(noisy, 0.1, truth, options);
  set_warning_handler(previous);
  EXPECT_EQ(dropped.far_points, 4u);
  EXPECT_EQ(dropped.input_points, noisy.size());
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("4 of 1604 survey points lie more than 4 m beyond"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("the first at 8.1, 2, 0"), std::string::npos) << warnings[0];
  // The same surface and scores as without them.
  std::ostringstream a, b;
  write_summary_csv(a, clean, options, false);
  write_summary_csv(b, dropped, options, false);
  EXPECT_EQ(a.str().substr(a.str().find(',', a.str().find(',') + 1)), b.str().substr(b.str().find(',', b.str().find(',') + 1)));
  EXPECT_EQ(dropped.reconstruction.mesh.vertices, clean.reconstruction.mesh.vertices);
  // Inside the margin a point is kept: it is the surveyor's business.
  auto near = points;
  near.emplace_back(7.9, 2, 0);
  EXPECT_EQ(evaluate(near, 0.1, truth, options).far_points, 0u);
  // All far: the empty-input error, not a blow-up.
  EXPECT_THROW(evaluate({Eigen::Vector3d(1e5, 0, 0), Eigen::Vector3d(1e5, 1, 0), Eigen::Vector3d(1e5, 0, 1),
                         Eigen::Vector3d(1e5, 1, 1)},
                        0.1, truth, options),
               Error);
}
