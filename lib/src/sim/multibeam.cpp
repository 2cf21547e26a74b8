#include "auvsurvey/sim/multibeam.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <string>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/core/parallel.hpp"
#include "auvsurvey/io/csv.hpp"

namespace auvsurvey::sim {

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kMaxPings = 2e7;
constexpr double kMaxRaysPerPing = 1e7;

bool positive(double v) { return v > 0.0 && std::isfinite(v); }

std::string xy(const Eigen::Vector3d& p) { return "(" + human_number(p.x()) + ", " + human_number(p.y()) + ")"; }

// Position and heading at arc length s, interpolated between track points.
TrackPoint track_at(const std::vector<TrackPoint>& track, double s) {
  auto after = std::upper_bound(track.begin(), track.end(), s, [](double v, const TrackPoint& p) { return v < p.s; });
  if (after == track.begin()) return track.front();
  if (after == track.end()) return track.back();
  const TrackPoint& b = *after;
  const TrackPoint& a = *(after - 1);
  const double span = b.s - a.s;
  const double t = span > 0.0 ? (s - a.s) / span : 0.0;
  TrackPoint p;
  p.s = s;
  p.position = a.position + t * (b.position - a.position);
  p.yaw = a.yaw + t * std::remainder(b.yaw - a.yaw, 2.0 * M_PI);
  return p;
}

}  // namespace

BeamDetection parse_beam_detection(const std::string& text) {
  if (text == "mean") return BeamDetection::mean;
  if (text == "median") return BeamDetection::median;
  if (text == "min") return BeamDetection::minimum;
  if (text == "phase") return BeamDetection::phase;
  if (text == "auto") return BeamDetection::automatic;
  throw UsageError("unknown detection '" + text + "' (mean, median, min, phase or auto)");
}

void MultibeamOptions::validate() const {
  if (!(swath_deg > 0.0 && swath_deg < 180.0)) throw UsageError("swath must be between 0 and 180 degrees");
  if (!positive(beam_spacing_deg) || beam_spacing_deg > swath_deg)
    throw UsageError("beam spacing must be positive and at most the swath");
  if (!(beam_width_deg > 0.0 && beam_width_deg < 90.0)) throw UsageError("beam width must be between 0 and 90 degrees");
  if (rays_per_beam < 1 || rays_per_beam > 10000) throw UsageError("rays per beam must be between 1 and 10000");
  if (!(phase_switch_deg >= 0.0 && phase_switch_deg <= 90.0))
    throw UsageError("phase switch angle must be between 0 and 90 degrees");
  if (!positive(altitude)) throw UsageError("altitude must be positive");
  if (!(range_noise >= 0.0) || !std::isfinite(range_noise)) throw UsageError("range noise must be zero or positive");
  if (!positive(ping_rate_hz)) throw UsageError("ping rate must be positive");
  if (!positive(speed)) throw UsageError("speed must be positive");
  if (!positive(max_range)) throw UsageError("maximum range must be positive");
  if (static_cast<double>(beams()) * rays_per_beam > kMaxRaysPerPing)
    throw UsageError("a ping would cast " + std::to_string(beams() * static_cast<std::size_t>(rays_per_beam)) +
                     " rays; use fewer beams or rays per beam");
}

std::size_t MultibeamOptions::beams() const {
  return static_cast<std::size_t>(std::floor(swath_deg / beam_spacing_deg + 1e-9)) + 1;
}

namespace {

// A beam's ray directions relative to its axis: the cosines and sines of
// each ray's angles, the same for every beam of a pass, so that a ping's
// 601 beams of 16 rays take 16 sine-cosine pairs, not 9616.
struct BeamPattern {
  std::vector<double> cos_a, sin_a, cos_b, sin_b;
};

// The disc: ray j at angle rho from the axis and azimuth phi around it.
BeamPattern disc_pattern(double beam_width_deg, int rays) {
  BeamPattern p;
  const double half = 0.5 * beam_width_deg * kDeg;
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int j = 0; j < rays; ++j) {
    // Radius by the square root of the index: equal area per ray, so the mean
    // over rays is the mean over the footprint.
    const double rho = half * std::sqrt((j + 0.5) / rays);
    const double phi = golden * j;
    p.cos_a.push_back(std::cos(rho));
    p.sin_a.push_back(std::sin(rho));
    p.cos_b.push_back(std::cos(phi));
    p.sin_b.push_back(std::sin(phi));
  }
  return p;
}

// The line: equal angular steps along the track, centred.
BeamPattern line_pattern(double beam_width_deg, int rays) {
  BeamPattern p;
  const double half = 0.5 * beam_width_deg * kDeg;
  for (int j = 0; j < rays; ++j) {
    const double along = half * (2.0 * (j + 0.5) / rays - 1.0);
    p.cos_a.push_back(std::cos(along));
    p.sin_a.push_back(std::sin(along));
  }
  return p;
}

void append_disc_rays(const Eigen::Vector3d& axis, const Eigen::Vector3d& forward, const BeamPattern& p,
                      std::vector<Eigen::Vector3d>& out) {
  const Eigen::Vector3d a = axis.normalized();
  const Eigen::Vector3d u = (forward - forward.dot(a) * a).normalized();
  const Eigen::Vector3d v = a.cross(u);
  if (p.cos_a.size() == 1) {
    out.push_back(a);
    return;
  }
  for (std::size_t j = 0; j < p.cos_a.size(); ++j)
    out.push_back((p.cos_a[j] * a + p.sin_a[j] * (p.cos_b[j] * u + p.sin_b[j] * v)).normalized());
}

void append_line_rays(const Eigen::Vector3d& axis, const Eigen::Vector3d& forward, const BeamPattern& p,
                      std::vector<Eigen::Vector3d>& out) {
  const Eigen::Vector3d a = axis.normalized();
  const Eigen::Vector3d u = (forward - forward.dot(a) * a).normalized();
  // The mean over rays is the mean over the transmit beam's along-track
  // width (a top-hat pattern, as the disc's).
  for (std::size_t j = 0; j < p.cos_a.size(); ++j) out.push_back((p.cos_a[j] * a + p.sin_a[j] * u).normalized());
}

}  // namespace

std::vector<Eigen::Vector3d> beam_rays(const Eigen::Vector3d& axis, const Eigen::Vector3d& forward,
                                       double beam_width_deg, int rays) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(static_cast<std::size_t>(std::max(rays, 0)));
  append_disc_rays(axis, forward, disc_pattern(beam_width_deg, rays), out);
  return out;
}

std::vector<Eigen::Vector3d> beam_line_rays(const Eigen::Vector3d& axis, const Eigen::Vector3d& forward,
                                            double beam_width_deg, int rays) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(static_cast<std::size_t>(std::max(rays, 0)));
  append_line_rays(axis, forward, line_pattern(beam_width_deg, rays), out);
  return out;
}

namespace {

// The ground under points from a terrain held whole: its bilinear DEM heights.
GroundHeights heights_of(const terrain::Terrain& terrain) {
  return [&terrain](const std::vector<Eigen::Vector2d>& points) {
    std::vector<double> heights(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) heights[i] = terrain.height_at(points[i].x(), points[i].y());
    return heights;
  };
}

}  // namespace

std::vector<SonarPing> ping_poses(const terrain::Terrain& terrain, const std::vector<TrackPoint>& track,
                                  const MultibeamOptions& options, std::vector<double>* yaws) {
  return ping_poses(
      terrain,
      heights_of(terrain),
      track, options, yaws);
}

std::vector<SonarPing> ping_poses(const terrain::Terrain& terrain, const GroundHeights& ground,
                                  const std::vector<TrackPoint>& track, const MultibeamOptions& options,
                                  std::vector<double>* yaws) {
  options.validate();
  if (track.empty()) throw Error("the track has no points");
  for (std::size_t i = 0; i < track.size(); ++i) {
    const auto& p = track[i];
    if (!p.position.allFinite() || !std::isfinite(p.yaw) || !std::isfinite(p.s))
      throw Error("track point " + std::to_string(i) + " is not finite");
    if (i > 0 && p.s < track[i - 1].s) throw Error("track s decreases at point " + std::to_string(i));
  }
  const double spacing = options.speed / options.ping_rate_hz;
  const double length = track.back().s - track.front().s;
  const double count = std::floor(length / spacing + 1e-9) + 1.0;
  if (count > kMaxPings)
    throw UsageError("the track would need " + std::to_string(static_cast<long long>(count)) +
                     " pings; raise the speed or lower the ping rate");

  std::vector<SonarPing> pings(static_cast<std::size_t>(count));
  if (yaws) yaws->assign(pings.size(), 0.0);
  std::vector<double> held(pings.size(), std::numeric_limits<double>::quiet_NaN());
  bool over_terrain = false;
  std::vector<Eigen::Vector2d> under(pings.size());
  for (std::size_t i = 0; i < pings.size(); ++i) {
    const double s = track.front().s + static_cast<double>(i) * spacing;
    const TrackPoint p = track_at(track, s);
    pings[i].id = static_cast<long long>(i);
    pings[i].time = (s - track.front().s) / options.speed;
    pings[i].origin = p.position;
    if (yaws) (*yaws)[i] = p.yaw;
    under[i] = p.position.head<2>();
  }
  const std::vector<double> heights = ground(under);
  if (heights.size() != pings.size()) throw Error("ground heights: " + std::to_string(heights.size()) + " for " +
                                                  std::to_string(pings.size()) + " pings");
  for (std::size_t i = 0; i < pings.size(); ++i)
    if (std::isfinite(heights[i])) {
      over_terrain = true;
      held[i] = heights[i] + options.altitude;
    }
  if (!over_terrain) {
    throw Error("the track never passes over the terrain (track from " + xy(track.front().position) + " to " +
                xy(track.back().position) + ", terrain x " + human_number(terrain.x_min()) + ".." +
                human_number(terrain.x_max()) + ", y " + human_number(terrain.y_min()) + ".." +
                human_number(terrain.y_max()) + ")");
  }
  if (options.hold_altitude) {
    // Off the terrain, keep the last held z (the first one for a track that
    // starts off it), as a vehicle with no bottom lock keeps its depth.
    double last = *std::find_if(held.begin(), held.end(), [](double z) { return std::isfinite(z); });
    for (std::size_t i = 0; i < pings.size(); ++i) {
      if (std::isfinite(held[i])) last = held[i];
      pings[i].origin.z() = last;
    }
  }
  return pings;
}

namespace {

// One ping's beams over the terrain: its soundings and beams filled in, the
// beams without a return counted.
std::size_t simulate_ping(SonarPing& ping, double yaw, const RayTracer& caster, const MultibeamOptions& options,
                          std::size_t beams, double first_angle, const BeamPattern& disc, const BeamPattern& line) {
  std::size_t missed = 0;
  // One generator per ping, seeded from the seed and the ping number: the
  // noise of a ping does not depend on how many beams earlier pings hit.
  std::mt19937_64 rng(options.seed * 0x9E3779B97F4A7C15ULL + static_cast<std::uint64_t>(ping.id));
  std::normal_distribution<double> noise(0.0, options.range_noise);
  const Eigen::Vector3d forward(std::cos(yaw), std::sin(yaw), 0.0);
  const Eigen::Vector3d starboard(std::sin(yaw), -std::cos(yaw), 0.0);
  const Eigen::Vector3d down(0.0, 0.0, -1.0);

  std::vector<Eigen::Vector3d> directions, axes(beams);
  directions.reserve(beams * static_cast<std::size_t>(options.rays_per_beam));
  std::vector<double> ranges;
  std::vector<char> by_phase(beams, 0);
  for (std::size_t b = 0; b < beams; ++b) {
    const double deg = first_angle + static_cast<double>(b) * options.beam_spacing_deg;
    const double angle = deg * kDeg;
    axes[b] = std::cos(angle) * down + std::sin(angle) * starboard;
    by_phase[b] = options.detection == BeamDetection::phase ||
                  (options.detection == BeamDetection::automatic && std::abs(deg) > options.phase_switch_deg);
    if (by_phase[b])
      append_line_rays(axes[b], forward, line, directions);
    else
      append_disc_rays(axes[b], forward, disc, directions);
  }
  const auto hits = caster.cast_many({ping.origin}, directions, options.max_range);
  const auto per_beam = static_cast<std::size_t>(options.rays_per_beam);
  for (std::size_t b = 0; b < beams; ++b) {
    ranges.clear();
    for (std::size_t r = 0; r < per_beam; ++r)
      if (const auto& h = hits[b * per_beam + r]) ranges.push_back(h->distance);
    const double draw = options.range_noise > 0.0 ? noise(rng) : 0.0;  // drawn for every beam: stable streams
    if (2 * ranges.size() < per_beam) {
      ++missed;
      continue;
    }
    double range = 0.0;
    // A phase-detected beam's rays lie on its axis plane: their mean is
    // the range at the phase's zero crossing, over the along-track width.
    const BeamDetection detection =
        options.detection == BeamDetection::automatic || by_phase[b] ? BeamDetection::mean : options.detection;
    switch (detection) {
      case BeamDetection::phase:
      case BeamDetection::automatic:
      case BeamDetection::mean:
        for (double r : ranges) range += r;
        range /= static_cast<double>(ranges.size());
        break;
      case BeamDetection::median: {
        const std::size_t mid = ranges.size() / 2;
        std::nth_element(ranges.begin(), ranges.begin() + static_cast<long>(mid), ranges.end());
        range = ranges[mid];
        if (ranges.size() % 2 == 0) {
          const double below = *std::max_element(ranges.begin(), ranges.begin() + static_cast<long>(mid));
          range = 0.5 * (range + below);
        }
        break;
      }
      case BeamDetection::minimum:
        range = *std::min_element(ranges.begin(), ranges.end());
        break;
    }
    range = std::max(0.0, range + draw);
    ping.soundings.push_back(ping.origin + range * axes[b]);
    ping.beams.push_back(static_cast<int>(b));
  }
  return missed;
}

}  // namespace

MultibeamReport simulate_multibeam_pieces(const terrain::Terrain& terrain, const RayTracer& caster,
                                          const std::vector<TrackPoint>& track, const MultibeamOptions& options,
                                          std::size_t piece_pings,
                                          const std::function<void(std::vector<SonarPing>&&)>& each,
                                          const ProgressFn& progress) {
  return simulate_multibeam_pieces(
      terrain,
      heights_of(terrain),
      caster, track, options, piece_pings, each, progress);
}

MultibeamReport simulate_multibeam_pieces(const terrain::Terrain& terrain, const GroundHeights& ground,
                                          const RayTracer& caster, const std::vector<TrackPoint>& track,
                                          const MultibeamOptions& options, std::size_t piece_pings,
                                          const std::function<void(std::vector<SonarPing>&&)>& each,
                                          const ProgressFn& progress, const PingFilter& keep) {
  std::vector<double> yaws;
  std::vector<SonarPing> poses = ping_poses(terrain, ground, track, options, &yaws);
  const std::size_t beams = options.beams();
  const double first_angle = -0.5 * static_cast<double>(beams - 1) * options.beam_spacing_deg;
  const std::size_t total = poses.size(), piece = std::max<std::size_t>(piece_pings, 1);
  const BeamPattern disc = disc_pattern(options.beam_width_deg, options.rays_per_beam),
                    line = line_pattern(options.beam_width_deg, options.rays_per_beam);
  MultibeamReport counts;
  std::vector<SonarPing> pings;
  std::vector<double> piece_yaws;
  for (std::size_t begin = 0; begin < total;) {
    // A piece of `piece` pings kept (all of them without a filter).
    pings.clear();
    piece_yaws.clear();
    std::size_t end = begin;
    for (; end < total && pings.size() < piece; ++end) {
      if (keep && !keep(poses[end], yaws[end])) {
        ++counts.pings_left_out;
        continue;
      }
      pings.push_back(std::move(poses[end]));
      piece_yaws.push_back(yaws[end]);
    }
    // Pings are simulated in parallel: each has its own generator and writes
    // only itself, so the output does not depend on the thread count or the pieces.
    std::vector<std::size_t> missed(pings.size(), 0);
    parallel_for(pings.size(), [&](std::size_t i) {
      missed[i] = simulate_ping(pings[i], piece_yaws[i], caster, options, beams, first_angle, disc, line);
    }, 0, 1, [&, reported = std::size_t{0}](std::size_t done) mutable {
      if (done < reported + 64) return;
      reported = done;
      report_progress(progress, "simulating pings", begin + done, total);
    });
    for (std::size_t i = 0; i < pings.size(); ++i) {
      counts.beams_missed += missed[i];
      if (pings[i].soundings.empty()) ++counts.pings_empty;
      counts.soundings += pings[i].soundings.size();
    }
    begin = end;
    if (!pings.empty()) each(std::move(pings));
  }
  report_progress(progress, "simulating pings", total, total);
  counts.pings = total - counts.pings_left_out - counts.pings_empty;
  return counts;
}

std::optional<SonarPing> first_ping_with_soundings(const terrain::Terrain& terrain, const GroundHeights& ground,
                                                   const RayTracer& caster, const std::vector<TrackPoint>& track,
                                                   const MultibeamOptions& options, std::size_t batch) {
  std::vector<double> yaws;
  std::vector<SonarPing> poses = ping_poses(terrain, ground, track, options, &yaws);
  const std::size_t beams = options.beams();
  const double first_angle = -0.5 * static_cast<double>(beams - 1) * options.beam_spacing_deg;
  const BeamPattern disc = disc_pattern(options.beam_width_deg, options.rays_per_beam),
                    line = line_pattern(options.beam_width_deg, options.rays_per_beam);
  // Batches of 1, 2, 4, ... up to `batch`: the first ping usually has soundings.
  batch = std::max<std::size_t>(batch, 1);
  for (std::size_t begin = 0, size = 1; begin < poses.size(); begin += size, size = std::min(2 * size, batch)) {
    const std::size_t n = std::min(size, poses.size() - begin);
    parallel_for(n, [&](std::size_t i) {
      simulate_ping(poses[begin + i], yaws[begin + i], caster, options, beams, first_angle, disc, line);
    });
    for (std::size_t i = begin; i < begin + n; ++i)
      if (!poses[i].soundings.empty()) return std::move(poses[i]);
  }
  return std::nullopt;
}

PingReach ping_reach(const SonarPing& pose, double yaw, const MultibeamOptions& options, double floor_z) {
  PingReach reach;
  reach.min = reach.max = pose.origin.head<2>();
  // The noise as simulate_ping draws it: one draw a beam, in beam order.
  std::mt19937_64 rng(options.seed * 0x9E3779B97F4A7C15ULL + static_cast<std::uint64_t>(pose.id));
  std::normal_distribution<double> noise(0.0, options.range_noise);
  const Eigen::Vector2d starboard(std::sin(yaw), -std::cos(yaw));
  // A metre in a million and a millimetre: the float hits Embree reports.
  const double drop = std::max(0.0, pose.origin.z() - floor_z) + 1e-3 + 1e-6 * std::abs(pose.origin.z());
  const std::size_t beams = options.beams();
  const double first_angle = -0.5 * static_cast<double>(beams - 1) * options.beam_spacing_deg;
  for (std::size_t b = 0; b < beams; ++b) {
    const double deg = first_angle + static_cast<double>(b) * options.beam_spacing_deg;
    const double draw = options.range_noise > 0.0 ? noise(rng) : 0.0;
    const double steepest = (std::abs(deg) + 0.5 * options.beam_width_deg) * kDeg;
    const double c = std::cos(steepest);
    double range = options.max_range;
    if (steepest < 0.5 * M_PI && c > 0.0) range = std::min(range, drop / c);
    range += std::max(draw, 0.0);
    reach.range = std::max(reach.range, range);
    const Eigen::Vector2d end = pose.origin.head<2>() + range * std::sin(deg * kDeg) * starboard;
    reach.min = reach.min.cwiseMin(end);
    reach.max = reach.max.cwiseMax(end);
  }
  return reach;
}

std::vector<SonarPing> simulate_multibeam(const terrain::Terrain& terrain, const RayTracer& caster,
                                          const std::vector<TrackPoint>& track, const MultibeamOptions& options,
                                          MultibeamReport* report, const ProgressFn& progress) {
  std::vector<SonarPing> pings;
  const MultibeamReport counts = simulate_multibeam_pieces(
      terrain, caster, track, options, std::numeric_limits<std::size_t>::max(),
      [&](std::vector<SonarPing>&& piece) { pings = std::move(piece); }, progress);
  if (report) *report = counts;
  return pings;
}

}  // namespace auvsurvey::sim

namespace auvsurvey::sim {

SurfaceAgreement compare_top_surface(const map::OccupancyMap& map, const terrain::Terrain& terrain) {
  const double res = map.resolution();
  const map::ColumnGrid columns =
      map.columns({terrain.x_min() + 0.5 * res, terrain.y_min() + 0.5 * res},
                  {terrain.x_max() - 0.5 * res, terrain.y_max() - 0.5 * res});
  SurfaceAgreement out;
  io::Raster& grid = out.grid;
  grid.cols = columns.nx;
  grid.rows = columns.ny;
  grid.dx = grid.dy = res;
  grid.x_min = columns.x0 - 0.5 * res;
  grid.y_max = columns.y0 + (static_cast<double>(columns.ny) - 0.5) * res;
  grid.band_names = {"map_top_z_m", "terrain_z_m", "error_m"};
  grid.band_long_names = {"centre of the column's highest occupied voxel (z up)", "terrain height at the column's centre",
                          "map top minus terrain height"};
  const float nan = std::numeric_limits<float>::quiet_NaN();
  grid.bands.assign(3, std::vector<float>(grid.cols * grid.rows, nan));
  std::vector<double> errors, hit_errors;
  double sum = 0.0, hit_sum = 0.0;
  for (std::size_t j = 0; j < columns.ny; ++j)
    for (std::size_t i = 0; i < columns.nx; ++i) {
      const double x = columns.x0 + static_cast<double>(i) * res, y = columns.y0 + static_cast<double>(j) * res;
      const double ground = terrain.height_at(x, y);
      if (!std::isfinite(ground)) continue;
      ++out.columns;
      // Raster rows run north to south, the column lattice south to north.
      const std::size_t cell = (columns.ny - 1 - j) * grid.cols + i;
      grid.bands[1][cell] = static_cast<float>(ground);
      const map::ColumnSummary& column = columns.at(i, j);
      if (std::isfinite(column.top_hit_z)) {
        hit_errors.push_back(std::abs(column.top_hit_z - ground));
        hit_sum += column.top_hit_z - ground;
      }
      const double top = column.top_occupied_z;
      if (!std::isfinite(top)) continue;
      grid.bands[0][cell] = static_cast<float>(top);
      grid.bands[2][cell] = static_cast<float>(top - ground);
      errors.push_back(std::abs(top - ground));
      sum += top - ground;
    }
  // Mean, mean |e|, 95th percentile and maximum of |e| (the list reordered).
  auto summarise = [](std::vector<double>& abs_errors, double signed_sum, double& mean, double& mean_abs, double& p95,
                      double& max) {
    if (abs_errors.empty()) return;
    double total = 0.0;
    for (double e : abs_errors) total += e;
    const auto n = static_cast<double>(abs_errors.size());
    mean_abs = total / n;
    mean = signed_sum / n;
    const auto rank = static_cast<std::size_t>(std::ceil(0.95 * n)) - 1;
    std::nth_element(abs_errors.begin(), abs_errors.begin() + static_cast<long>(rank), abs_errors.end());
    p95 = abs_errors[rank];
    max = *std::max_element(abs_errors.begin(), abs_errors.end());
  };
  out.compared = errors.size();
  summarise(errors, sum, out.mean_error, out.mean_abs_error, out.p95_abs_error, out.max_abs_error);
  out.subvoxel.compared = hit_errors.size();
  summarise(hit_errors, hit_sum, out.subvoxel.mean_error, out.subvoxel.mean_abs_error, out.subvoxel.p95_abs_error,
            out.subvoxel.max_abs_error);
  return out;
}

}  // namespace auvsurvey::sim
