#include "auvsurvey/sim/raycaster.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "auvsurvey/core/error.hpp"

using auvsurvey::io::TriangleMesh;
using auvsurvey::sim::Raycaster;
using Eigen::Vector3d;

namespace {

// A grid of n x n cells over [x0, x0 + size]^2 at height z(x, y).
template <typename Height>
TriangleMesh grid_mesh(double x0, double y0, double size, int n, Height z) {
  TriangleMesh mesh;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = x0 + size * i / n, y = y0 + size * j / n;
      mesh.vertices.emplace_back(x, y, z(x, y));
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      mesh.faces.emplace_back(a, b, d);
      mesh.faces.emplace_back(a, d, c);
    }
  return mesh;
}

// Axis-aligned box [lo, hi] with outward-facing triangles.
TriangleMesh box_mesh(const Vector3d& lo, const Vector3d& hi) {
  TriangleMesh mesh;
  for (int k = 0; k < 8; ++k)
    mesh.vertices.emplace_back(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    mesh.faces.emplace_back(q[0], q[1], q[2]);
    mesh.faces.emplace_back(q[0], q[2], q[3]);
  }
  return mesh;
}

}  // namespace

TEST(Raycaster, HorizontalPlaneStraightDown) {
  const Raycaster caster(grid_mesh(-5, -5, 10, 20, [](double, double) { return -2.0; }));
  const auto hit = caster.cast(Vector3d(1.3, -0.7, 8.0), Vector3d(0, 0, -3), 100.0);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 10.0, 1e-9);
  EXPECT_NEAR(hit->point.x(), 1.3, 1e-9);
  EXPECT_NEAR(hit->point.y(), -0.7, 1e-9);
  EXPECT_NEAR(hit->point.z(), -2.0, 1e-9);
  EXPECT_NEAR(hit->normal.z(), 1.0, 1e-12);
  EXPECT_GE(hit->face, 0);
}

TEST(Raycaster, NormalFacesTheOriginFromBelow) {
  const Raycaster caster(grid_mesh(-5, -5, 10, 4, [](double, double) { return 0.0; }));
  const auto hit = caster.cast(Vector3d(0.2, 0.3, -4.0), Vector3d(0, 0, 1), 100.0);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 4.0, 1e-9);
  EXPECT_NEAR(hit->normal.z(), -1.0, 1e-12);
}

TEST(Raycaster, TiltedPlaneObliqueRays) {
  // z = 0.3 x - 0.2 y + 1; a ray o + t d meets it where the closed form says.
  const double a = 0.3, b = -0.2, c = 1.0;
  const Raycaster caster(grid_mesh(-10, -10, 20, 16, [&](double x, double y) { return a * x + b * y + c; }));
  const Vector3d n_expected = Vector3d(-a, -b, 1.0).normalized();
  for (int k = 0; k < 50; ++k) {
    const double angle = 0.1 * k;
    const Vector3d origin(2.0 * std::cos(angle), 1.5 * std::sin(angle), 12.0);
    const Vector3d dir = Vector3d(0.3 * std::sin(2 * angle), 0.25 * std::cos(angle), -1.0).normalized();
    const double t = (a * origin.x() + b * origin.y() + c - origin.z()) / (dir.z() - a * dir.x() - b * dir.y());
    const auto hit = caster.cast(origin, dir, 100.0);
    ASSERT_TRUE(hit) << k;
    EXPECT_NEAR(hit->distance, t, 1e-6) << k;
    EXPECT_NEAR((hit->point - (origin + t * dir)).norm(), 0.0, 1e-6) << k;
    EXPECT_NEAR(hit->normal.dot(n_expected), 1.0, 1e-9) << k;
  }
}

TEST(Raycaster, BoxFacesFromEverySide) {
  const Vector3d lo(-1, -2, -3), hi(1, 2, 3);
  const Raycaster caster(box_mesh(lo, hi));
  struct Case {
    Vector3d origin, dir, normal;
    double distance;
  };
  const Case cases[] = {
      {{10, 0.5, 0.5}, {-1, 0, 0}, {1, 0, 0}, 9.0},   {{-10, 0.5, 0.5}, {1, 0, 0}, {-1, 0, 0}, 9.0},
      {{0.5, 10, 0.5}, {0, -1, 0}, {0, 1, 0}, 8.0},   {{0.5, -10, 0.5}, {0, 1, 0}, {0, -1, 0}, 8.0},
      {{0.5, 0.5, 10}, {0, 0, -1}, {0, 0, 1}, 7.0},   {{0.5, 0.5, -10}, {0, 0, 1}, {0, 0, -1}, 7.0},
      // From inside, the first wall met faces back at the origin.
      {{0, 0, 0}, {0, 0, 1}, {0, 0, -1}, 3.0},
  };
  for (const auto& c : cases) {
    const auto hit = caster.cast(c.origin, c.dir, 100.0);
    ASSERT_TRUE(hit);
    EXPECT_NEAR(hit->distance, c.distance, 1e-9);
    EXPECT_NEAR((hit->normal - c.normal).norm(), 0.0, 1e-12);
  }
  // Misses: beside the box, and in front of it but pointing away.
  EXPECT_FALSE(caster.cast(Vector3d(5, 5, 10), Vector3d(0, 0, -1), 100.0));
  EXPECT_FALSE(caster.cast(Vector3d(10, 0, 0), Vector3d(1, 0, 0), 100.0));
}

TEST(Raycaster, MaxRangeCutsRays) {
  const Raycaster caster(grid_mesh(-5, -5, 10, 4, [](double, double) { return 0.0; }));
  EXPECT_FALSE(caster.cast(Vector3d(0, 0, 10), Vector3d(0, 0, -1), 9.5));
  EXPECT_TRUE(caster.cast(Vector3d(0, 0, 10), Vector3d(0, 0, -1), 10.5));
}

TEST(Raycaster, GeoreferencedOffsetsKeepMillimetres) {
  // UTM-like coordinates: floats alone would be good to ~6 cm at 1e6 m.
  const double e0 = 512345.0, n0 = 9612345.0, z0 = -4012.25;
  const Raycaster caster(grid_mesh(e0, n0, 100, 10, [&](double x, double) { return z0 + 0.1 * (x - e0); }));
  const Vector3d origin(e0 + 37.123, n0 + 61.987, z0 + 50.0);
  const auto hit = caster.cast(origin, Vector3d(0, 0, -1), 200.0);
  ASSERT_TRUE(hit);
  const double expected_z = z0 + 0.1 * 37.123;
  EXPECT_NEAR(hit->point.z(), expected_z, 1e-3);
  EXPECT_NEAR(hit->point.x(), origin.x(), 1e-9);
}

TEST(Raycaster, SharedEdgesNeverLeak) {
  // Rays through the interior vertices, edges and diagonals of the grid must
  // all hit (the mesh's own outer boundary is left undefined).
  const Raycaster caster(grid_mesh(0, 0, 10, 10, [](double, double) { return 0.0; }));
  for (int i = 1; i < 20; ++i)
    for (int j = 1; j < 20; ++j) {
      const auto hit = caster.cast(Vector3d(0.5 * i, 0.5 * j, 5.0), Vector3d(0, 0, -1), 100.0);
      ASSERT_TRUE(hit) << i << "," << j;
      EXPECT_NEAR(hit->distance, 5.0, 1e-9);
    }
}

TEST(Raycaster, CastManyMatchesCastInOrder) {
  const Raycaster caster(grid_mesh(-10, -10, 20, 32, [](double x, double y) { return std::sin(x) * std::cos(y); }));
  std::vector<Vector3d> origins, dirs;
  for (int k = 0; k < 500; ++k) {
    origins.emplace_back(0.01 * k - 2.5, 0.02 * k - 5, 6.0);
    dirs.push_back(Vector3d(std::sin(0.1 * k) * 0.5, std::cos(0.07 * k) * 0.5, -1.0));
  }
  dirs[17] = Vector3d(0, 0, 1);  // a miss in the middle keeps its slot
  const auto many = caster.cast_many(origins, dirs, 50.0);
  ASSERT_EQ(many.size(), dirs.size());
  for (std::size_t k = 0; k < dirs.size(); ++k) {
    const auto one = caster.cast(origins[k], dirs[k], 50.0);
    ASSERT_EQ(bool(one), bool(many[k])) << k;
    if (one) {
      EXPECT_EQ(one->distance, many[k]->distance);
      EXPECT_EQ(one->face, many[k]->face);
    }
  }
  EXPECT_FALSE(many[17]);
  // One origin shared by every direction.
  const auto fan = caster.cast_many({Vector3d(0, 0, 6)}, dirs, 50.0);
  ASSERT_EQ(fan.size(), dirs.size());
  EXPECT_TRUE(fan[0]);
}

TEST(Raycaster, RejectsBadInput) {
  TriangleMesh bad;
  bad.vertices = {Vector3d(0, 0, 0), Vector3d(1, 0, 0), Vector3d(0, 1, 0)};
  bad.faces = {Eigen::Vector3i(0, 1, 3)};
  EXPECT_THROW(Raycaster{bad}, auvsurvey::Error);
  bad.faces = {Eigen::Vector3i(0, 1, 2)};
  bad.vertices[1].x() = std::nan("");
  EXPECT_THROW(Raycaster{bad}, auvsurvey::Error);

  const Raycaster caster(grid_mesh(0, 0, 1, 1, [](double, double) { return 0.0; }));
  EXPECT_THROW(caster.cast(Vector3d(0, 0, 1), Vector3d(0, 0, 0), 10.0), auvsurvey::Error);
  EXPECT_THROW(caster.cast(Vector3d(0, std::nan(""), 1), Vector3d(0, 0, -1), 10.0), auvsurvey::Error);
  EXPECT_THROW(caster.cast_many({Vector3d(0, 0, 1), Vector3d(0, 0, 1)}, {Vector3d(0, 0, -1)}, 10.0),
               auvsurvey::Error);
}

TEST(Raycaster, EmptyMeshMissesEverything) {
  const Raycaster caster(TriangleMesh{});
  EXPECT_FALSE(caster.cast(Vector3d(0, 0, 1), Vector3d(0, 0, -1), 10.0));
}

TEST(Raycaster, RaysAndMeshesOutOfEmbreesReachAreErrors) {
  // Embree asserts (aborts the process) on float origins past ~1.8e18; a pose
  // at 1e308 or 2^63 m did that to cam-sim (issue 11).
  const Raycaster caster(grid_mesh(-5, -5, 10, 4, [](double, double) { return 0.0; }));
  for (const double far : {1e308, 9223372036854775808.0, 2e7})
    EXPECT_THROW(caster.cast(Vector3d(far, 0, 3), Vector3d(0, 0, -1), 100.0), auvsurvey::Error) << far;
  EXPECT_TRUE(caster.cast(Vector3d(1, 1, 3), Vector3d(0, 0, -1), 100.0).has_value());
  // A finite but absurd height (a byte-flipped DEM) is refused when the scene is built.
  TriangleMesh tall = grid_mesh(-5, -5, 10, 2, [](double, double) { return 0.0; });
  tall.vertices[4].z() = 3e38;
  EXPECT_THROW(Raycaster{tall}, auvsurvey::Error);
}
