// Issue 28: the terrain's mesh cast against in chunks built on demand gives
// the hits of one scene of the whole mesh, and the multibeam simulated in
// pieces over it gives the pings simulated whole.
#include "auvsurvey/sim/tiled_raycaster.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>

#include "../scratch_dir.hpp"
#include "../synthetic_terrain.hpp"
#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/mesh.hpp"
#include "auvsurvey/sim/multibeam.hpp"
#include "auvsurvey/sim/raycaster.hpp"

using namespace auvsurvey;
using auvsurvey::test_support::ScratchDirTest;
using Eigen::Vector3d;

namespace {

// A grid of nx x ny cells from (x0, y0), `cell` wide, over rough relief with
// overhang-free cliffs (a step of 1.5 m along x = x0 + 7.3).
io::TriangleMesh rough_grid(double x0, double y0, int nx, int ny, double cell) {
  io::TriangleMesh mesh;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const double u = i * cell, v = j * cell;
      const double z = 0.4 * std::sin(1.7 * u) * std::cos(1.1 * v) + 0.05 * std::sin(9.0 * u + 4.0 * v) +
                       (u > 7.3 ? 1.5 : 0.0) - 3.0;
      mesh.vertices.emplace_back(x0 + u, y0 + v, z);
    }
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 1, d = c + 1;
      mesh.faces.emplace_back(a, b, d);
      mesh.faces.emplace_back(a, d, c);
    }
  return mesh;
}

struct Ray {
  Vector3d origin, direction;
  double range;
};

// Rays from above the grid and beside it, down at up to 85 degrees from
// nadir, some straight down on chunk edges, some up (misses), some cut short.
// None meets a vertex or edge of the grid exactly: there two triangles give
// the same float distance, and either scene may report either.
std::vector<Ray> rays(double x0, double y0, double wx, double wy, double edge) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Ray> out;
  for (int k = 0; k < 2500; ++k) {
    const Vector3d origin(x0 - 3.0 + (wx + 6.0) * u(rng), y0 - 3.0 + (wy + 6.0) * u(rng), 2.0 + 8.0 * u(rng));
    const double tilt = (k % 7 == 0 ? 95.0 + 60.0 * u(rng) : k % 3 == 0 ? 85.0 * u(rng) : 50.0 * u(rng)) * M_PI / 180.0;
    const double azimuth = 2.0 * M_PI * u(rng);
    const Vector3d d(std::sin(tilt) * std::cos(azimuth), std::sin(tilt) * std::sin(azimuth), -std::cos(tilt));
    out.push_back({origin, d, k % 5 == 0 ? 0.0 : k % 5 == 1 ? 9.0 : 200.0});
  }
  for (int i = 1; i < 6; ++i)
    for (int j = 1; j < 6; ++j) {
      out.push_back({Vector3d(x0 + i * edge, y0 + j * edge + 0.0371, 5.0), Vector3d(0, 0, -1), 0.0});
      out.push_back({Vector3d(x0 + i * edge + 0.0213, y0 + j * edge, 5.0), Vector3d(0, 0, -1), 0.0});
    }
  // Along a chunk edge, and axis-aligned across chunks.
  out.push_back({Vector3d(x0 + edge, y0 - 2.0, 4.0), Vector3d(0, 1, -0.2), 0.0});
  out.push_back({Vector3d(x0 - 2.0, y0 + 2.537, 4.0), Vector3d(1, 0, -0.25), 0.0});
  // West to east, as a survey's pings come: chunks are dropped and built again, not every ray.
  std::stable_sort(out.begin(), out.end(), [](const Ray& a, const Ray& b) { return a.origin.x() < b.origin.x(); });
  return out;
}

void expect_same_hits(const sim::Raycaster& whole, const sim::TiledRaycaster& tiled, const std::vector<Ray>& rays) {
  std::size_t hits = 0;
  for (std::size_t k = 0; k < rays.size(); ++k) {
    const auto a = whole.cast(rays[k].origin, rays[k].direction, rays[k].range);
    const auto b = tiled.cast(rays[k].origin, rays[k].direction, rays[k].range);
    ASSERT_EQ(a.has_value(), b.has_value()) << "ray " << k;
    if (!a) continue;
    ++hits;
    EXPECT_EQ(a->face, b->face) << "ray " << k;
    EXPECT_EQ(a->distance, b->distance) << "ray " << k;
    EXPECT_EQ(a->point, b->point) << "ray " << k;
    EXPECT_EQ(a->normal, b->normal) << "ray " << k;
  }
  // Many rays meet the ground (the rest start beside it or point up): the comparison is not of misses.
  EXPECT_GT(hits, rays.size() / 4);
}

class TiledRaycasterTest : public ScratchDirTest {};

}  // namespace

TEST_F(TiledRaycasterTest, HitsEqualOneSceneFromFileAndMemory) {
  // Georeferenced (UTM-sized coordinates), 0.1 m cells, 1.33 m chunks, 12 of the 130 held.
  const double x0 = 512345.0, y0 = 8012345.0;
  const io::TriangleMesh mesh = rough_grid(x0, y0, 160, 120, 0.1);
  const sim::Raycaster whole(mesh);
  sim::TiledRaycasterOptions options;
  options.chunk_edge = 1.33;
  options.cached_chunks = 12;
  options.spill_dir = dir_.string();
  const std::vector<Ray> all = rays(x0, y0, 16.0, 12.0, 1.33);

  const std::string binary = path("mesh.ply");
  io::write_ply(binary, mesh);
  const sim::TiledRaycaster from_file(binary, options);
  EXPECT_TRUE(from_file.streamed());
  EXPECT_EQ(from_file.face_count(), mesh.faces.size());
  EXPECT_EQ(from_file.chunk_count(), 13u * 10u);  // ceil(16 / 1.33) x ceil(12 / 1.33)
  expect_same_hits(whole, from_file, all);
  // Twelve chunks held: rays that come back rebuild theirs.
  EXPECT_GT(from_file.chunks_built(), from_file.chunk_count());

  options.cached_chunks = 1000;
  const sim::TiledRaycaster from_memory(mesh, options);
  expect_same_hits(whole, from_memory, all);

  // An ASCII PLY is read whole, with the same chunks and hits.
  const std::string ascii = path("ascii.ply");
  io::write_ply(ascii, mesh, true);
  const sim::TiledRaycaster from_ascii(ascii, options);
  EXPECT_FALSE(from_ascii.streamed());
  expect_same_hits(sim::Raycaster(io::read_mesh(ascii)), from_ascii, all);

  // The default chunks: about 2^17 triangles, so one here.
  const sim::TiledRaycaster one(binary);
  EXPECT_EQ(one.chunk_count(), 1u);
  expect_same_hits(whole, one, all);
}

TEST_F(TiledRaycasterTest, RaysThroughSharedEdgesAndVerticesTakeTheLowestFace) {
  // Rays exactly through the grid's vertices, edge midpoints and diagonals'
  // midpoints (where two or six triangles may meet the ray at the same float
  // distance), many on the seams of the chunks, straight down and slanted.
  // With one tie rule the chunked scenes report the one scene's face, bit for
  // bit, and that face is the lowest of those the ray meets there.
  // A power-of-two cell and heights on a 1/4096 m grid: every vertex, edge
  // midpoint and the mesh's centre are exact in float, so rays straight down
  // pass exactly through them.
  const double cell = 0.125;
  io::TriangleMesh mesh = rough_grid(-2.0, -1.5, 32, 24, cell);
  for (auto& v : mesh.vertices) v.z() = std::round(v.z() * 4096.0) / 4096.0;
  const sim::Raycaster whole(mesh);
  std::vector<Ray> through;
  for (int j = 0; j <= 24; ++j)
    for (int i = 0; i <= 32; ++i) {
      const Vector3d vertex(-2.0 + i * cell, -1.5 + j * cell, 0.0);
      const std::vector<Vector3d> points = {vertex, vertex + Vector3d(0.5 * cell, 0, 0),
                                            vertex + Vector3d(0, 0.5 * cell, 0),
                                            vertex + Vector3d(0.5 * cell, 0.5 * cell, 0)};
      for (std::size_t p = 0; p < points.size(); ++p) {
        const Vector3d& at = points[p];
        // Straight down through a diagonal's middle. (Not through a vertex or
        // an axis-aligned edge: a ray along a plane x = const or y = const
        // that holds a vertex lies on a face of the boxes of Embree's tree,
        // which its box test may pass or cull depending on how the tree
        // groups the triangles; no tie rule over the triangles Embree
        // reports can mend a triangle it culled.)
        if (p == 3) through.push_back({at + Vector3d(0, 0, 4.0), Vector3d(0, 0, -1), 0.0});
        // Slanted, aimed at the point on the surface below it (within the
        // float rounding of the direction): the two or six triangles there
        // meet the ray at distances that round to the same float.
        const auto down = whole.cast(at + Vector3d(0, 0, 4.0), Vector3d(0, 0, -1), 0.0);
        if (!down) continue;
        through.push_back({down->point + Vector3d(-0.75, 0.5, 2.0), Vector3d(0.75, -0.5, -2.0), 0.0});
        through.push_back({down->point + Vector3d(0.25, 0.125, 3.0), Vector3d(-0.25, -0.125, -3.0), 0.0});
      }
    }
  for (const double edge : {0.8, 0.25, 3.0 * cell}) {
    sim::TiledRaycasterOptions options;
    options.chunk_edge = edge;
    options.cached_chunks = 6;
    const sim::TiledRaycaster tiled(mesh, options);
    EXPECT_GT(tiled.chunk_count(), 8u);
    expect_same_hits(whole, tiled, through);
  }
  // Where a ray meets two triangles at the same float distance, the lower
  // face is reported. A ray straight down through the middle of a cell's
  // diagonal meets both of its triangles (faces 2k and 2k + 1); each
  // triangle alone, in a scene with the whole mesh's centre (so the same
  // floats), tells whether they tie.
  Vector3d lo = mesh.vertices[0], hi = mesh.vertices[0];
  for (const auto& v : mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  std::size_t ties = 0;
  for (int j = 0; j < 24; ++j)
    for (int i = 0; i < 32; ++i) {
      const int k = j * 32 + i;
      const Vector3d origin(-2.0 + (i + 0.5) * cell, -1.5 + (j + 0.5) * cell, 4.0);
      std::optional<sim::Hit> alone[2];
      for (int t = 0; t < 2; ++t) {
        io::TriangleMesh one;
        one.vertices = mesh.vertices;
        one.faces = {mesh.faces[static_cast<std::size_t>(2 * k + t)]};
        alone[t] = sim::Raycaster(one, 0.5 * (lo + hi)).cast(origin, Vector3d(0, 0, -1), 0.0);
      }
      const auto hit = whole.cast(origin, Vector3d(0, 0, -1), 0.0);
      ASSERT_TRUE(hit);
      if (alone[0] && alone[1] && alone[0]->traced_distance == alone[1]->traced_distance) {
        ++ties;
        EXPECT_EQ(hit->face, 2 * k) << "cell " << k;
      }
    }
  EXPECT_GT(ties, 100u);
}

TEST_F(TiledRaycasterTest, ManyRaysAndErrorsAsOneScene) {
  const io::TriangleMesh mesh = rough_grid(-4.0, -3.0, 80, 60, 0.1);
  const sim::Raycaster whole(mesh);
  sim::TiledRaycasterOptions options;
  options.chunk_edge = 0.7;
  const sim::TiledRaycaster tiled(mesh, options);
  const std::vector<Vector3d> directions = {Vector3d(0, 0, -1), Vector3d(0.5, 0.1, -1), Vector3d(-3, 2, -1),
                                            Vector3d(0, 0, 1)};
  const auto a = whole.cast_many({Vector3d(0.2137, 0.3171, 2.0)}, directions, 0.0);
  const auto b = tiled.cast_many({Vector3d(0.2137, 0.3171, 2.0)}, directions, 0.0);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].has_value(), b[k].has_value());
    if (a[k]) EXPECT_EQ(a[k]->distance, b[k]->distance);
  }
  EXPECT_FALSE(b[3]);
  EXPECT_THROW(tiled.cast(Vector3d(0, 0, NAN), Vector3d(0, 0, -1), 0.0), Error);
  EXPECT_THROW(tiled.cast(Vector3d(0, 0, 1), Vector3d(0, 0, 0), 0.0), Error);
  EXPECT_THROW(tiled.cast(Vector3d(2e7, 0, 1), Vector3d(0, 0, -1), 0.0), Error);
  EXPECT_THROW(tiled.cast_many({Vector3d(0, 0, 1), Vector3d(0, 0, 1)}, directions, 0.0), Error);
}

TEST_F(TiledRaycasterTest, BadMeshFilesAreErrors) {
  io::TriangleMesh mesh = rough_grid(0.0, 0.0, 4, 4, 0.5);
  const std::string good = path("good.ply");
  io::write_ply(good, mesh);
  std::string bytes;
  {
    std::ifstream in(good, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  // Cut inside the faces: an Error, not a crash.
  const std::string cut = file("cut.ply", bytes.substr(0, bytes.size() - 20));
  EXPECT_THROW(sim::TiledRaycaster{cut}, Error);
  // A face index past the vertices.
  std::string bad = bytes;
  const std::int32_t past = 1000;
  std::memcpy(&bad[bad.size() - 12], &past, 4);
  EXPECT_THROW(sim::TiledRaycaster{file("bad.ply", bad)}, Error);
  EXPECT_THROW(sim::TiledRaycaster{path("missing.ply")}, Error);
}

TEST(SimulatePieces, PingsInPiecesOverChunksAreThePingsSimulatedWhole) {
  unit::SmallTerrain small;
  small.side_m = 12.0;
  small.dem_m = small.mesh_m = small.texture_m = 0.1;
  const terrain::Terrain t = unit::small_terrain(small);
  const sim::Raycaster whole(t.mesh);
  sim::TiledRaycasterOptions options;
  options.chunk_edge = 1.1;
  options.cached_chunks = 4;
  const sim::TiledRaycaster tiled(t.mesh, options);
  sim::MultibeamOptions beams;
  beams.altitude = 4.0;
  beams.beam_spacing_deg = 0.5;
  beams.rays_per_beam = 8;
  std::vector<sim::TrackPoint> track = {{Vector3d(1.0, 2.0, 0.0), 0.0, 0.0}, {Vector3d(11.0, 2.0, 0.0), 0.0, 10.0},
                                        {Vector3d(11.0, 9.0, 0.0), M_PI / 2, 17.0},
                                        {Vector3d(-2.0, 9.0, 0.0), M_PI, 30.0}};
  sim::MultibeamReport one;
  const std::vector<sim::SonarPing> expected = sim::simulate_multibeam(t, whole, track, beams, &one);
  std::vector<sim::SonarPing> got;
  std::size_t pieces = 0;
  const sim::MultibeamReport parts = sim::simulate_multibeam_pieces(t, tiled, track, beams, 37,
                                                                    [&](std::vector<sim::SonarPing>&& piece) {
                                                                      EXPECT_LE(piece.size(), 37u);
                                                                      ++pieces;
                                                                      for (auto& p : piece) got.push_back(std::move(p));
                                                                    });
  EXPECT_EQ(pieces, (expected.size() + 36) / 37);
  ASSERT_EQ(got.size(), expected.size());
  std::size_t soundings = 0;
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].id, expected[i].id);
    EXPECT_EQ(got[i].time, expected[i].time);
    EXPECT_EQ(got[i].origin, expected[i].origin);
    EXPECT_EQ(got[i].beams, expected[i].beams);
    ASSERT_EQ(got[i].soundings.size(), expected[i].soundings.size()) << "ping " << i;
    for (std::size_t k = 0; k < got[i].soundings.size(); ++k) EXPECT_EQ(got[i].soundings[k], expected[i].soundings[k]);
    soundings += got[i].soundings.size();
  }
  EXPECT_GT(soundings, 1000u);
  EXPECT_EQ(parts.soundings, one.soundings);
  EXPECT_EQ(parts.pings, one.pings);
  EXPECT_EQ(parts.pings_empty, one.pings_empty);
  EXPECT_EQ(parts.beams_missed, one.beams_missed);
  EXPECT_GT(one.pings_empty + one.beams_missed, 0u);  // the last leg runs off the terrain
}
