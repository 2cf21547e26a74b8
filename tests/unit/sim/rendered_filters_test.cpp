// The rendered stereo chain (cam-sim's pairs, SGBM, the cloud's filters) on
// a view that looks past the terrain's edge into blank water, as survey's
// lanes along a site's border do: SGBM carries the seafloor's disparity into
// the blank part and mismatches there, and without the filters some of those
// points float above the seafloor inside the site.
#include <gtest/gtest.h>

#include <auvsurvey/sensors/stereo.hpp>
#include <auvsurvey/sensors/stereo_calibration.hpp>
#include <auvsurvey/sim/camera_sim.hpp>
#include <auvsurvey/terrain/synthetic.hpp>

#include <algorithm>
#include <cmath>

#include "../synthetic_terrain.hpp"

using namespace auvsurvey;

namespace {

terrain::Terrain small_reef() { return unit::small_terrain({terrain::SeafloorKind::uneven, 6.0, 0.05, 0.1, 0.05, 3}); }

struct Heights {
  std::size_t inside = 0, outside = 0;  // points over the terrain, beyond it
  std::size_t above_30cm = 0;           // over the terrain, more than 0.3 m above it
  double max_above = -1e9;
};

Heights heights_above(const terrain::Terrain& t, const io::PointCloud& cloud) {
  Heights h;
  for (const auto& p : cloud.points) {
    const double ground = t.height_at(p.x(), p.y());
    if (!std::isfinite(ground)) {
      ++h.outside;
      continue;
    }
    ++h.inside;
    h.max_above = std::max(h.max_above, p.z() - ground);
    h.above_30cm += p.z() - ground > 0.3;
  }
  return h;
}

struct Chain {
  sim::RenderedPair pair;
  sensors::StereoCalibration calibration;
  Pose pose;
};

// The paper's camera (1024 x 768, SGBM's 96 disparities) at 3 m, 1 m in from
// the western edge: the left fifth of the view sees no seafloor. (At 320 x
// 240 SGBM's blobs in the blank water stay within 0.45 m of the seafloor.)
Chain edge_view(const terrain::Terrain& t, double x, double y, double yaw) {
  sim::CameraSimOptions o;
  o.camera = sensors::CameraModel::from_fov(1024, 768, 60.0 * M_PI / 180.0);
  const sim::CameraSimulator simulator(t, o);
  const Pose pose = downward_camera_pose(Eigen::Vector3d(x, y, t.height_at(x, y) + 3.0), yaw);
  return {simulator.render(pose, 1), sensors::ideal_calibration(o.camera), pose};
}

sensors::MatcherOptions small_matcher() {
  sensors::MatcherOptions m;
  return m;
}

}  // namespace

TEST(RenderedFilters, BlankWaterPastTheEdgeFloatsAboveTheSeafloorUnlessFiltered) {
  const terrain::Terrain t = small_reef();
  std::size_t raw_bad = 0, filtered_bad = 0, raw_inside = 0, filtered_inside = 0, outliers = 0;
  double raw_max = -1e9, filtered_max = -1e9;
  for (const double y : {1.5, 3.0}) {
    const Chain c = edge_view(t, 1.0, y, M_PI / 2);  // heading north: the image's left is west
    // survey --camera rendered before the filters: stereo2cloud's matcher, no gate.
    sensors::CloudOptions plain;
    plain.voxel = 0.05;
    plain.color = false;
    const auto raw = sensors::stereo_to_cloud(c.pair.left, c.pair.right, c.calibration, c.pose,
                                              sensors::MatcherOptions{}, plain, "raw");
    // ... and with survey's defaults now (survey.hpp, survey(1)).
    sensors::MatcherOptions strict;
    strict.uniqueness = 30;
    strict.speckle_window = 1000;
    strict.speckle_range = 1;
    sensors::CloudOptions filtered = plain;
    filtered.expected_depth = 3.0;
    filtered.gate_width = 1.5;
    filtered.outlier_neighbours = 8;
    const auto kept = sensors::stereo_to_cloud(c.pair.left, c.pair.right, c.calibration, c.pose, strict, filtered, "kept");
    const Heights hr = heights_above(t, raw.cloud), hk = heights_above(t, kept.cloud);
    raw_bad += hr.above_30cm;
    filtered_bad += hk.above_30cm;
    raw_inside += hr.inside;
    filtered_inside += hk.inside;
    raw_max = std::max(raw_max, hr.max_above);
    filtered_max = std::max(filtered_max, hk.max_above);
    outliers += kept.outlier_points;
  }
  // Before: a blob of mismatches 1.6 m above the reef, inside the site.
  EXPECT_GT(raw_max, 1.0);
  EXPECT_GT(raw_bad, 0u);
  // After: nothing more than 0.3 m above it (the rest lie within 0.25 m:
  // SGBM's continuation of the seafloor over the last 10 cm of the edge).
  EXPECT_EQ(filtered_bad, 0u);
  EXPECT_LT(filtered_max, 0.3);
  // ... and the seafloor kept: 88 % of the points over the terrain.
  EXPECT_GT(filtered_inside, raw_inside * 85 / 100);
  EXPECT_GT(outliers, 0u);
}
