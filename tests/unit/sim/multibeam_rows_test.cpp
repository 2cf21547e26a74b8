// One job's share of a simulated pass (sonar2oct --tile-row; issue 28 item
// 5): ping_reach bounds where a ping's soundings can lie before it is
// simulated, and the pings a filter keeps are the whole pass's.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iterator>

#include "auvsurvey/sim/multibeam.hpp"
#include "auvsurvey/sim/raycaster.hpp"
#include "auvsurvey/terrain/grid.hpp"

using namespace auvsurvey;
using Eigen::Vector3d;

namespace {

// A rough 16 x 16 m terrain with a trench, DEM cells of 0.2 m.
terrain::Terrain rough_terrain() {
  terrain::Terrain t;
  io::Raster& dem = t.dem;
  dem.cols = dem.rows = 80;
  dem.x_min = 0.0;
  dem.y_max = 16.0;
  dem.dx = dem.dy = 0.2;
  dem.band_names = {"height_m"};
  dem.bands.assign(1, std::vector<float>(dem.cols * dem.rows));
  for (std::size_t r = 0; r < dem.rows; ++r)
    for (std::size_t c = 0; c < dem.cols; ++c) {
      const double x = dem.x_of(c), y = dem.y_of(r);
      dem.bands[0][r * dem.cols + c] =
          static_cast<float>(0.8 * std::sin(0.9 * x) * std::cos(0.6 * y) - (std::abs(x - 11.0) < 1.0 ? 3.0 : 0.0));
    }
  t.mesh = terrain::mesh_from_dem(dem);
  return t;
}

// A loop: east, north, west and back south, so pings head every way.
std::vector<sim::TrackPoint> loop_track() {
  const Vector3d corners[] = {{3, 3, 0}, {13, 3, 0}, {13, 13, 0}, {3, 13, 0}, {3, 4, 0}};
  std::vector<sim::TrackPoint> track;
  double s = 0.0;
  for (std::size_t i = 0; i < std::size(corners); ++i) {
    if (i > 0) s += (corners[i] - corners[i - 1]).norm();
    sim::TrackPoint p;
    p.position = corners[i];
    const Vector3d d = corners[std::min(i + 1, std::size(corners) - 1)] - corners[i == std::size(corners) - 1 ? i - 1 : i];
    p.yaw = std::atan2(d.y(), d.x());
    p.s = s;
    track.push_back(p);
  }
  return track;
}

sim::MultibeamOptions wide_options() {
  sim::MultibeamOptions o;
  o.swath_deg = 120.0;
  o.beam_spacing_deg = 2.0;
  o.rays_per_beam = 4;
  o.range_noise = 0.3;  // large draws: the reach must include them
  o.altitude = 3.0;
  o.ping_rate_hz = 4.0;
  return o;
}

}  // namespace

TEST(MultibeamRows, EverySoundingLiesInItsPingsReach) {
  const terrain::Terrain t = rough_terrain();
  const sim::Raycaster caster(t.mesh);
  for (const bool hold : {true, false}) {
    sim::MultibeamOptions o = wide_options();
    o.hold_altitude = hold;
    auto track = loop_track();
    if (!hold)  // the track's own z, 4 m above the datum
      for (auto& p : track) p.position.z() = 4.0;
    std::vector<double> yaws;
    const auto poses = sim::ping_poses(t, track, o, &yaws);
    const auto pings = sim::simulate_multibeam(t, caster, track, o);
    ASSERT_EQ(poses.size(), pings.size());
    double floor_z = 1e9;
    for (const auto& v : t.mesh.vertices) floor_z = std::min(floor_z, v.z());
    std::size_t soundings = 0, tight = 0;
    for (std::size_t i = 0; i < pings.size(); ++i) {
      const sim::PingReach reach = sim::ping_reach(poses[i], yaws[i], o, floor_z);
      for (const auto& s : pings[i].soundings) {
        ++soundings;
        EXPECT_GE(s.x(), reach.min.x() - 1e-9);
        EXPECT_LE(s.x(), reach.max.x() + 1e-9);
        EXPECT_GE(s.y(), reach.min.y() - 1e-9);
        EXPECT_LE(s.y(), reach.max.y() + 1e-9);
        EXPECT_LE((s - pings[i].origin).norm(), reach.range + 1e-9);
      }
      // Not the max range's disc: the drop to the floor bounds it.
      tight += reach.range < 0.1 * o.max_range;
    }
    EXPECT_GT(soundings, 1000u);
    EXPECT_EQ(tight, pings.size());
  }
}

TEST(MultibeamRows, KeptPingsAreTheWholePassesAndTheFirstWithSoundingsIsFound) {
  const terrain::Terrain t = rough_terrain();
  const sim::Raycaster caster(t.mesh);
  auto track = loop_track();
  // The track starts off the terrain: the first pings have no sounding.
  track.front().position.x() = -20.0;
  const sim::MultibeamOptions o = wide_options();
  const auto whole = sim::simulate_multibeam(t, caster, track, o);
  const sim::GroundHeights ground = [&](const std::vector<Eigen::Vector2d>& points) {
    std::vector<double> h;
    for (const auto& p : points) h.push_back(t.height_at(p.x(), p.y()));
    return h;
  };
  std::vector<sim::SonarPing> kept;
  const sim::MultibeamReport report = sim::simulate_multibeam_pieces(
      t, ground, caster, track, o, 7,
      [&](std::vector<sim::SonarPing>&& piece) {
        EXPECT_FALSE(piece.empty());
        EXPECT_LE(piece.size(), 7u);
        for (auto& p : piece) kept.push_back(std::move(p));
      },
      {}, [](const sim::SonarPing& pose, double) { return pose.id % 3 == 1; });
  std::size_t expected = 0;
  for (const auto& p : whole)
    if (p.id % 3 == 1) {
      ASSERT_LT(expected, kept.size());
      EXPECT_EQ(kept[expected].id, p.id);
      EXPECT_EQ(kept[expected].soundings, p.soundings);
      ++expected;
    }
  EXPECT_EQ(kept.size(), expected);
  EXPECT_EQ(report.pings_left_out, whole.size() - expected);
  EXPECT_EQ(report.pings + report.pings_empty, expected);

  const auto first = sim::first_ping_with_soundings(t, ground, caster, track, o, 5);
  ASSERT_TRUE(first.has_value());
  const auto want = std::find_if(whole.begin(), whole.end(), [](const sim::SonarPing& p) { return !p.soundings.empty(); });
  ASSERT_NE(want, whole.end());
  EXPECT_GT(want->id, 5);  // past the first batch
  EXPECT_EQ(first->id, want->id);
  EXPECT_EQ(first->soundings, want->soundings);
}
