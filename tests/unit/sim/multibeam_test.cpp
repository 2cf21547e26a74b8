#include "auvsurvey/sim/multibeam.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/sim/multibeam_soundings.hpp"
#include "auvsurvey/terrain/grid.hpp"

using namespace auvsurvey;
using Eigen::Vector3d;

namespace {

// A terrain of size x size metres from (x0, y0), DEM cells `cell` wide.
template <typename Height>
terrain::Terrain make_terrain(double x0, double y0, double size, double cell, Height height) {
  terrain::Terrain t;
  io::Raster& dem = t.dem;
  dem.cols = dem.rows = static_cast<std::size_t>(std::lround(size / cell));
  dem.x_min = x0;
  dem.y_max = y0 + size;
  dem.dx = dem.dy = cell;
  dem.band_names = {"height_m"};
  dem.bands.assign(1, std::vector<float>(dem.cols * dem.rows));
  for (std::size_t r = 0; r < dem.rows; ++r)
    for (std::size_t c = 0; c < dem.cols; ++c)
      dem.bands[0][r * dem.cols + c] = static_cast<float>(height(dem.x_of(c), dem.y_of(r)));
  t.mesh = terrain::mesh_from_dem(dem);
  return t;
}

// A straight track heading north along x = x, from y0 to y1.
std::vector<sim::TrackPoint> north_track(double x, double y0, double y1, double z = 0.0) {
  sim::TrackPoint a, b;
  a.position = Vector3d(x, y0, z);
  b.position = Vector3d(x, y1, z);
  a.yaw = b.yaw = M_PI / 2;
  b.s = y1 - y0;
  return {a, b};
}

sim::MultibeamOptions quiet_options() {
  sim::MultibeamOptions o;
  o.range_noise = 0.0;
  return o;
}

}  // namespace

TEST(Multibeam, BeamRaysFillTheCone) {
  const Vector3d axis(0, 0, -1), forward(1, 0, 0);
  const auto rays = sim::beam_rays(axis, forward, 3.0, 64);
  ASSERT_EQ(rays.size(), 64u);
  double widest = 0.0;
  Vector3d mean = Vector3d::Zero();
  for (const auto& r : rays) {
    EXPECT_NEAR(r.norm(), 1.0, 1e-12);
    widest = std::max(widest, std::acos(std::clamp(r.dot(axis), -1.0, 1.0)));
    mean += r;
  }
  EXPECT_LE(widest, 1.5 * M_PI / 180 + 1e-12);
  EXPECT_GE(widest, 1.3 * M_PI / 180);
  // Centred on the axis (the sunflower is balanced).
  EXPECT_GT((mean / 64.0).normalized().dot(axis), std::cos(0.05 * M_PI / 180));
}

TEST(Multibeam, FlatTerrainGivesSoundingsAtItsDepth) {
  const auto t = make_terrain(0, 0, 10, 0.1, [](double, double) { return -1.97; });
  const sim::Raycaster caster(t.mesh);
  auto o = quiet_options();
  o.altitude = 3.0;  // a 3.5 m swath stays on the 10 m terrain
  sim::MultibeamReport report;
  const auto pings = sim::simulate_multibeam(t, caster, north_track(5, 1, 9), o, &report);
  ASSERT_EQ(pings.size(), 81u);  // every 0.1 m over 8 m: the default 10 Hz at 1 m/s
  EXPECT_EQ(report.beams_missed, 0u);
  EXPECT_EQ(report.soundings, 81u * 601u);
  for (const auto& ping : pings) {
    EXPECT_NEAR(ping.origin.z(), -1.97 + 3.0, 1e-6);
    ASSERT_EQ(ping.soundings.size(), 601u);
    for (const auto& s : ping.soundings) EXPECT_NEAR(s.z(), -1.97, 2e-3);
    // Port beam first: the track heads north, so port is west.
    EXPECT_NEAR(ping.soundings.front().x(), 5.0 - 3.0 * std::tan(M_PI / 6), 2e-3);
    EXPECT_NEAR(ping.soundings.back().x(), 5.0 + 3.0 * std::tan(M_PI / 6), 2e-3);
  }

  // Into a map: every observed column's top occupied voxel is the one that
  // holds z = -1.97 (centre -1.95 at 0.1 m). Pings every 0.1 m so that every
  // row of 0.1 m columns is hit.
  o.ping_rate_hz = 10.0;
  const auto dense = sim::simulate_multibeam(t, caster, north_track(5, 1.03, 9.03), o);  // off the voxel faces
  std::optional<map::OccupancyMap> occupancy;
  map::NewMapOptions fresh;
  fresh.resolution = 0.1;
  const auto inserted = sim::insert_pings(occupancy, dense, map::SensorModel::sonar(), fresh);
  EXPECT_EQ(inserted.pings, 81u);
  ASSERT_TRUE(occupancy);
  const auto grid = occupancy->columns({3.5, 1.5}, {6.5, 8.5});
  std::size_t occupied_columns = 0;
  for (const auto& cell : grid.cells)
    if (!std::isnan(cell.top_occupied_z)) {
      ++occupied_columns;
      EXPECT_NEAR(cell.top_occupied_z, -1.95, 1e-6);  // OctoMap's float centres
    }
  EXPECT_GT(occupied_columns, grid.cells.size() * 9 / 10);

  // The comparison the tool reports: top voxel centre -1.95 against -1.97.
  const auto agreement = sim::compare_top_surface(*occupancy, t);
  EXPECT_EQ(agreement.columns, 100u * 100u);
  EXPECT_GT(agreement.compared, 30u * 70u);
  EXPECT_NEAR(agreement.mean_error, 0.02, 1e-5);
  EXPECT_NEAR(agreement.mean_abs_error, 0.02, 1e-5);
  EXPECT_NEAR(agreement.p95_abs_error, 0.02, 1e-5);
  ASSERT_EQ(agreement.grid.bands.size(), 3u);
  EXPECT_EQ(agreement.grid.cols * agreement.grid.rows, agreement.grid.bands[2].size());
}

namespace {

// Across-track width (m) over which the soundings climb a 1 m step: from
// the first to the last sounding between 0.1 and 0.9 m high.
double step_width(const std::vector<sim::SonarPing>& pings) {
  double lo = 1e9, hi = -1e9;
  for (const auto& ping : pings)
    for (const auto& s : ping.soundings)
      if (s.z() > 0.1 && s.z() < 0.9) {
        lo = std::min(lo, s.x());
        hi = std::max(hi, s.x());
      }
  return hi > lo ? hi - lo : 0.0;
}

}  // namespace

TEST(Multibeam, FootprintSmoothsAStep) {
  // A 1 m step at x = 5: the mean detection spreads the step over about the
  // footprint (2 * 10 * tan(1.5 deg) = 0.52 m); a thin beam keeps it sharp.
  const auto t = make_terrain(0, 0, 10, 0.05, [](double x, double) { return x < 5.0 ? 0.0 : 1.0; });
  const sim::Raycaster caster(t.mesh);
  auto transition_width = [&](double beam_width, sim::BeamDetection detection) {
    auto o = quiet_options();
    o.beam_width_deg = beam_width;
    o.rays_per_beam = 64;
    o.detection = detection;
    o.hold_altitude = false;
    return step_width(sim::simulate_multibeam(t, caster, north_track(5.0, 4.0, 6.0, 10.5), o));
  };
  const double wide = transition_width(3.0, sim::BeamDetection::mean);
  const double thin = transition_width(0.05, sim::BeamDetection::mean);
  const double median = transition_width(3.0, sim::BeamDetection::median);
  EXPECT_GT(wide, 0.3);
  EXPECT_LT(wide, 0.8);
  EXPECT_LT(thin, 0.1);
  EXPECT_LT(median, wide);
}

TEST(Multibeam, PhaseDetectionLocatesAnOffNadirStep) {
  // A 1 m step along the track, 4 m to starboard of it (beams at about 21
  // degrees, beyond the 9 degree switch). Amplitude detection averages the
  // 2-D footprint and spreads the step over it across the track; phase
  // detection sees the line of the beam's axis plane, so the soundings stay
  // on the ground or on the step's face.
  const auto t = make_terrain(0, 0, 10, 0.05, [](double x, double) { return x < 9.0 ? 0.0 : 1.0; });
  const sim::Raycaster caster(t.mesh);
  auto soundings = [&](sim::BeamDetection detection) {
    auto o = quiet_options();
    o.rays_per_beam = 64;
    o.detection = detection;
    o.hold_altitude = false;
    return sim::simulate_multibeam(t, caster, north_track(5.0, 4.0, 6.0, 10.5), o);
  };
  const auto mean = soundings(sim::BeamDetection::mean), phase = soundings(sim::BeamDetection::phase),
             automatic = soundings(sim::BeamDetection::automatic);
  const double wide = step_width(mean), sharp = step_width(phase);
  EXPECT_GT(wide, 0.15) << "phase " << sharp;
  EXPECT_LT(sharp, wide / 3) << "mean " << wide;
  EXPECT_EQ(step_width(automatic), sharp);
  // Within 9 degrees of nadir (beams 210 to 390 of 601) auto is amplitude
  // detection: the same rays and noise give the same soundings as mean.
  ASSERT_EQ(mean.size(), automatic.size());
  for (std::size_t i = 0; i < mean.size(); ++i) {
    ASSERT_EQ(mean[i].beams, automatic[i].beams);
    for (std::size_t k = 0; k < mean[i].beams.size(); ++k) {
      const int b = mean[i].beams[k];
      if (b >= 210 && b <= 390) EXPECT_EQ(mean[i].soundings[k], automatic[i].soundings[k]) << "beam " << b;
    }
  }
}

TEST(Multibeam, PhaseRaysLieOnTheAxisPlane) {
  const Vector3d axis(std::sin(0.4), 0, -std::cos(0.4)), forward(0, 1, 0);
  const auto rays = sim::beam_line_rays(axis, forward, 3.0, 16);
  ASSERT_EQ(rays.size(), 16u);
  double widest = 0.0;
  for (const auto& r : rays) {
    EXPECT_NEAR(r.norm(), 1.0, 1e-12);
    // The across-track angle is the axis's: no component off the plane of
    // the axis and the track.
    EXPECT_NEAR(r.dot(axis.cross(forward).normalized()), 0.0, 1e-12);
    widest = std::max(widest, std::acos(std::clamp(r.dot(axis), -1.0, 1.0)));
  }
  EXPECT_LE(widest, 1.5 * M_PI / 180 + 1e-12);
  EXPECT_GE(widest, 1.3 * M_PI / 180);
}

TEST(Multibeam, NoiseIsSeededAndHasTheRequestedSpread) {
  const auto t = make_terrain(0, 0, 10, 0.1, [](double, double) { return 0.0; });
  const sim::Raycaster caster(t.mesh);
  auto o = quiet_options();
  o.altitude = 3.0;
  o.range_noise = 0.05;
  o.seed = 11;
  const auto a = sim::simulate_multibeam(t, caster, north_track(5, 2, 8), o);
  const auto b = sim::simulate_multibeam(t, caster, north_track(5, 2, 8), o);
  o.seed = 12;
  const auto c = sim::simulate_multibeam(t, caster, north_track(5, 2, 8), o);
  std::ostringstream sa, sb, sc;
  sim::write_soundings(sa, a);
  sim::write_soundings(sb, b);
  sim::write_soundings(sc, c);
  EXPECT_EQ(sa.str(), sb.str());
  EXPECT_NE(sa.str(), sc.str());
  // Near nadir the depth error is the range error.
  double sum = 0, sum2 = 0;
  std::size_t n = 0;
  for (const auto& ping : a)
    for (std::size_t k = 250; k < 350; ++k) {
      const double e = ping.soundings[k].z();
      sum += e;
      sum2 += e * e;
      ++n;
    }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.01);
  EXPECT_NEAR(sd, 0.05, 0.005);
}

TEST(Multibeam, TrackOffTheTerrainIsAnError) {
  const auto t = make_terrain(0, 0, 10, 0.1, [](double, double) { return 0.0; });
  const sim::Raycaster caster(t.mesh);
  EXPECT_THROW(sim::simulate_multibeam(t, caster, north_track(50, 0, 10), quiet_options()), Error);
  // Partly off it (the turns of a pattern): fine, z held from the terrain.
  const auto pings = sim::ping_poses(t, north_track(5, -5, 5), quiet_options());
  for (const auto& p : pings) EXPECT_NEAR(p.origin.z(), 10.0, 1e-9);
  auto o = quiet_options();
  o.beam_width_deg = 120;
  EXPECT_THROW(sim::ping_poses(t, north_track(5, 0, 10), o), UsageError);
  o = quiet_options();
  o.speed = 1e-9;
  EXPECT_THROW(sim::ping_poses(t, north_track(5, 0, 10), o), UsageError);
}

TEST(Soundings, TableRoundTripAndGrouping) {
  const std::string text =
      "ping_id,time_s,sensor_x_m,sensor_y_m,sensor_z_m,x_m,y_m,z_m,beam\n"
      "0,0,1,2,10,1,2,0,5\n"
      "0,0,1,2,10,2,2,0,6\n"
      "1,0.5,1,3,10,1,3,0,\n"
      "1,0.5,1,3.1,10,1,3,0,1\n";
  const auto pings = sim::read_soundings(io::CsvTable::parse(text, "s.csv"));
  ASSERT_EQ(pings.size(), 3u);  // the sensor moved within ping 1
  EXPECT_EQ(pings[0].soundings.size(), 2u);
  EXPECT_EQ(pings[0].beams[1], 6);
  EXPECT_EQ(pings[1].beams[0], -1);
  EXPECT_DOUBLE_EQ(pings[2].origin.y(), 3.1);
  EXPECT_DOUBLE_EQ(pings[1].time, 0.5);
  std::ostringstream out;
  sim::write_soundings(out, pings);
  const auto again = sim::read_soundings(io::CsvTable::parse(out.str(), "again.csv"));
  ASSERT_EQ(again.size(), 3u);
  EXPECT_EQ(again[0].soundings[1], pings[0].soundings[1]);
}

TEST(Soundings, BadTablesAreErrors) {
  const std::string header = "ping_id,time_s,sensor_x_m,sensor_y_m,sensor_z_m,x_m,y_m,z_m\n";
  EXPECT_THROW(sim::read_soundings(io::CsvTable::parse(header, "empty.csv")), Error);
  EXPECT_THROW(sim::read_soundings(io::CsvTable::parse(header + "0,0,0,0,0,nan,0,0\n", "nan.csv")), Error);
  EXPECT_THROW(sim::read_soundings(io::CsvTable::parse(header + "0,0,0,0,0,1e9,0,0\n", "far.csv")), Error);
  EXPECT_THROW(sim::read_soundings(io::CsvTable::parse("ping_id,x_m,y_m,z_m\n0,0,0,0\n", "cols.csv")), Error);
  EXPECT_THROW(sim::read_soundings(io::CsvTable::parse(header + "zero,0,0,0,0,1,0,0\n", "id.csv")), Error);
}

TEST(Soundings, GeoreferencedPingsGetAFrameOrigin) {
  // UTM-like soundings 4 km deep: the map takes a local frame near them.
  sim::SonarPing ping;
  ping.origin = Vector3d(772439.7, 963850.5, 0.0);
  for (int k = -20; k <= 20; ++k) ping.soundings.push_back(ping.origin + Vector3d(100.0 * k, 0.0, -4000.0 - k));
  std::optional<map::OccupancyMap> occupancy;
  map::NewMapOptions fresh;
  fresh.resolution = 10.0;
  auto model = map::SensorModel::sonar();
  model.max_range = -1.0;
  sim::insert_pings(occupancy, {ping}, model, fresh);
  ASSERT_TRUE(occupancy);
  EXPECT_GT(occupancy->frame().origin.norm(), 1e5);
  EXPECT_EQ(occupancy->label(ping.soundings[20]), map::Label::occupied);
  // One pass of the weak sonar model lowers the water column to p_miss.
  const auto water = occupancy->probability(ping.origin + Vector3d(0, 0, -2000));
  ASSERT_TRUE(water);
  EXPECT_NEAR(*water, 0.45, 1e-3);
}

// The footprint model (sim/multibeam_soundings.hpp) and the coverage a pass
// leaves, measured as the fraction of unknown columns in the swath's core.
namespace {

// Unknown columns over x in [x0, x1], y in [y0, y1], as a fraction.
double unknown_fraction(const map::OccupancyMap& m, double x0, double y0, double x1, double y1) {
  const auto grid = m.columns({x0, y0}, {x1, y1});
  std::size_t unknown = 0;
  for (const auto& c : grid.cells) unknown += (c.known_voxels == 0);
  return static_cast<double>(unknown) / static_cast<double>(grid.cells.size());
}

// A lane as plan-path writes it: waypoints every `step` metres heading north.
std::vector<sim::TrackPoint> lane(double x, double y0, double y1, double step) {
  std::vector<sim::TrackPoint> track;
  for (double y = y0; y <= y1 + 1e-9; y += step) {
    sim::TrackPoint p;
    p.position = Vector3d(x, y, 0.0);
    p.yaw = M_PI / 2;
    p.s = y - y0;
    track.push_back(p);
  }
  return track;
}

std::optional<map::OccupancyMap> pass(const terrain::Terrain& t, const sim::Raycaster& caster,
                                      const std::vector<sim::TrackPoint>& track, double rate, sim::Footprint model,
                                      sim::SoundingInsertReport* report = nullptr) {
  auto o = quiet_options();
  o.altitude = 10.0;
  o.ping_rate_hz = rate;
  o.rays_per_beam = 4;
  o.beam_spacing_deg = 0.5;  // a lighter ping; across-track the beams still land 9 cm apart at nadir
  const auto pings = sim::simulate_multibeam(t, caster, track, o);
  std::optional<map::OccupancyMap> m;
  map::NewMapOptions fresh;
  fresh.resolution = 0.1;
  sim::FootprintOptions f;
  f.model = model;
  const auto r = sim::insert_pings(m, pings, map::SensorModel::sonar(), fresh, f);
  if (report) *report = r;
  return m;
}

}  // namespace

TEST(Footprint, ANadirBeamHitsItsDiscAtItsDepth) {
  map::OccupancyMap m(0.1);
  sim::SonarPing ping;
  ping.origin = Vector3d(5.03, 5.03, 10.0);
  ping.soundings = {Vector3d(5.03, 5.03, 0.02)};
  sim::FootprintOptions f;  // 3 degrees: a disc of radius 9.98 tan(1.5 deg) = 0.261 m
  const auto voxels = sim::footprint_voxels(m, ping, f);
  // Columns of 0.1 m whose centres lie within 0.261 m: pi r^2 / res^2 = 21.4 on average.
  EXPECT_GE(voxels.size(), 17u);
  EXPECT_LE(voxels.size(), 29u);
  for (const auto& v : voxels) {
    EXPECT_NEAR(v.z(), 0.05, 1e-9);
    EXPECT_LE(std::hypot(v.x() - 5.03, v.y() - 5.03), 0.2611);
  }
  // Wider beams light more.
  f.beam_width_deg = 6.0;
  EXPECT_GT(sim::footprint_voxels(m, ping, f).size(), 3 * voxels.size());

  // A fan of beams 2 cm apart across x: "neighbours" keeps each footprint to
  // half a voxel across, the columns under the fan, five or six rows along
  // the track; the cone's reach past the fan's ends adds about 2 x 0.26 m.
  sim::SonarPing fan;
  fan.origin = Vector3d(5.03, 5.03, 10.0);
  for (int k = -25; k <= 25; ++k) fan.soundings.emplace_back(5.03 + 0.02 * k, 5.03, 0.02);
  sim::FootprintOptions wide, narrow;
  narrow.across = sim::FootprintAcross::neighbours;
  const auto w = sim::footprint_voxels(m, fan, wide), n = sim::footprint_voxels(m, fan, narrow);
  EXPECT_GE(n.size(), 11u * 5u);
  EXPECT_LE(n.size(), 11u * 6u);
  EXPECT_GE(w.size(), n.size() + 15u);
  for (const auto& v : n) EXPECT_LE(std::abs(v.y() - 5.03), 0.2611);
}

TEST(Footprint, APassLeavesNoStripesAndNoFirstLaneRows) {
  // Flat ground at z = 0.02, 24 x 24 m; a lane from the lattice-aligned
  // y = 0 (as plan-path's first lane starts), waypoints every 0.5 m, at
  // x = 12.1667 (the main job's first lane sits at 29.1667).
  const auto t = make_terrain(0, 0, 24, 0.2, [](double, double) { return 0.02; });
  const sim::Raycaster caster(t.mesh);
  const auto track = lane(12.0 + 1.0 / 6.0, 0.0, 10.0, 0.5);
  // The swath's core: 2 m either side of the track, away from its ends.
  auto core = [](const map::OccupancyMap& m) { return unknown_fraction(m, 10.2, 1.0, 14.2, 9.0); };
  for (double rate : {2.0, 10.0}) {
    sim::SoundingInsertReport report;
    const auto cone = pass(t, caster, track, rate, sim::Footprint::cone, &report);
    EXPECT_EQ(core(*cone), 0.0) << rate << " Hz, cone footprint";
    EXPECT_NEAR(report.ping_spacing_m, 1.0 / rate, 1e-9);
    EXPECT_NEAR(report.footprint_m, 2 * 10.0 * std::tan(1.5 * M_PI / 180), 1e-3);
  }
  // The thin-beam model shows both faults: at 2 Hz stripes (four rows in
  // five unseen), at 10 Hz the rows lost where a ping's fan lies on a voxel
  // face and rounding puts it in the row below, so that one row is hit twice
  // and the next never.
  const auto thin2 = pass(t, caster, track, 2.0, sim::Footprint::axis);
  EXPECT_GT(core(*thin2), 0.7);
  const auto thin10 = pass(t, caster, track, 10.0, sim::Footprint::axis);
  EXPECT_GT(core(*thin10), 0.05);
}

TEST(Footprint, SpacingBeyondTheFootprintIsReported) {
  const auto t = make_terrain(0, 0, 24, 0.2, [](double, double) { return 0.02; });
  const sim::Raycaster caster(t.mesh);
  sim::SoundingInsertReport report;
  pass(t, caster, lane(12.0, 0.0, 10.0, 0.5), 1.0, sim::Footprint::cone, &report);
  EXPECT_GT(report.ping_spacing_m, report.footprint_m);  // 1 m against 0.52 m
}

TEST(Multibeam, OptionNamesParse) {
  EXPECT_EQ(sim::parse_beam_detection("mean"), sim::BeamDetection::mean);
  EXPECT_EQ(sim::parse_beam_detection("median"), sim::BeamDetection::median);
  EXPECT_EQ(sim::parse_beam_detection("min"), sim::BeamDetection::minimum);
  EXPECT_EQ(sim::parse_beam_detection("phase"), sim::BeamDetection::phase);
  EXPECT_EQ(sim::parse_beam_detection("auto"), sim::BeamDetection::automatic);
  EXPECT_THROW(sim::parse_beam_detection("minimum"), UsageError);
  EXPECT_THROW(sim::parse_beam_detection("automatic"), UsageError);
  EXPECT_EQ(sim::parse_footprint("cone"), sim::Footprint::cone);
  EXPECT_EQ(sim::parse_footprint("axis"), sim::Footprint::axis);
  EXPECT_THROW(sim::parse_footprint("beam"), UsageError);
  EXPECT_EQ(sim::parse_footprint_across("cone"), sim::FootprintAcross::cone);
  EXPECT_EQ(sim::parse_footprint_across("neighbours"), sim::FootprintAcross::neighbours);
  EXPECT_THROW(sim::parse_footprint_across("neighbors"), UsageError);
}
