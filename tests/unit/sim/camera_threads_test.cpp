#include <gtest/gtest.h>

#include <auvsurvey/core/parallel.hpp>
#include <auvsurvey/sim/camera_sim.hpp>
#include <auvsurvey/terrain/synthetic.hpp>

#include <cmath>
#include <cstring>

#include "../synthetic_terrain.hpp"

using namespace auvsurvey;

namespace {

terrain::Terrain small_reef() { return unit::small_terrain({terrain::SeafloorKind::uneven, 6.0, 0.05, 0.1, 0.05, 3}); }

struct Outputs {
  sim::RenderedPair pair;
  io::PointCloud cloud;
};

Outputs simulate(const terrain::Terrain& t, unsigned threads) {
  set_default_threads(threads);
  sim::CameraSimOptions o;
  o.camera = sensors::CameraModel::from_fov(160, 120, 60.0 * M_PI / 180.0);
  const sim::CameraSimulator simulator(t, o);
  const Pose pose = downward_camera_pose(Eigen::Vector3d(3.0, 3.0, t.height_at(3.0, 3.0) + 2.5), 0.3);
  Outputs out{simulator.render(pose, 4), simulator.fast_cloud(pose, 4, sim::FastCloudOptions{})};
  set_default_threads(0);
  return out;
}

}  // namespace

// The camera's rays run on the shared pool; images and clouds must be the
// same bytes whatever the thread count.
TEST(CameraSimThreads, SameBytesForAnyThreadCount) {
  const terrain::Terrain t = small_reef();
  const Outputs one = simulate(t, 1);
  ASSERT_GT(one.pair.hits, 0u);
  ASSERT_GT(one.cloud.points.size(), 1000u);
  for (unsigned threads : {2u, 5u}) {
    const Outputs many = simulate(t, threads);
    EXPECT_EQ(one.pair.left.pixels, many.pair.left.pixels) << threads;
    EXPECT_EQ(one.pair.right.pixels, many.pair.right.pixels) << threads;
    EXPECT_EQ(one.pair.hits, many.pair.hits) << threads;
    ASSERT_EQ(one.cloud.points.size(), many.cloud.points.size()) << threads;
    EXPECT_EQ(0, std::memcmp(one.cloud.points.data(), many.cloud.points.data(),
                             one.cloud.points.size() * sizeof(Eigen::Vector3d)))
        << threads;
  }
}
