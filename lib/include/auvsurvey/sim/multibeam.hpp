#pragma once
// The multibeam sonar half of the simulator: pings along a track over a
// terrain, each a fan of beams across the track, each beam's range taken from
// the terrain inside its cone rather than from one thin ray.
//
// Geometry. A ping fans `swath_deg` across the track, beams every
// `beam_spacing_deg`, from port (negative angles) to starboard, in the plane
// spanned by straight down and the vehicle's starboard axis (the vehicle is
// level: roll and pitch zero). A beam is a cone of full angle
// `beam_width_deg` around its axis, sampled by `rays_per_beam` rays in a
// sunflower pattern (even area density over the cone's disc). Its range is
// read from the sampled rays' ranges as a multibeam's bottom detection
// reads it: their mean near nadir, the line of the beam's axis plane beyond
// (see BeamDetection; or their mean, median or minimum everywhere; a phase-detected beam samples the line of its axis plane
// instead), plus seeded Gaussian range noise; its sounding lies on the
// beam axis at that range, as a real sonar reports range and angle. A beam of
// which fewer than half the rays meet the terrain within max_range has no
// return.
//
// Pings come every speed / ping_rate metres along the track (ping i at
// s = i * speed / ping_rate, time s / speed). With hold_altitude the sensor
// flies `altitude` above the terrain straight below it (as a DVL-controlled
// vehicle does); where the terrain has no height below (the turns of a
// pattern planned to the terrain's edge) the last held z is kept.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "auvsurvey/core/defaults.hpp"
#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/io/raster.hpp"
#include "auvsurvey/map/occupancy_map.hpp"
#include "auvsurvey/sim/raycaster.hpp"
#include "auvsurvey/terrain/terrain.hpp"

namespace auvsurvey::sim {

// How a beam's range is read from the ranges inside its cone:
//   mean    the echo's centre of mass over the whole footprint, as amplitude
//           detection estimates it (each ray weighs the same: a top-hat beam
//           over ground of one backscatter strength); a step is smoothed over
//           the footprint, as a real beam smooths it;
//   median  robust to a few rays that hit an outlier, keeps edges sharper;
//   minimum the leading edge of the echo (least depth, the hydrographer's
//           safe choice), which dilates peaks by the footprint;
//   phase   interferometric (split-aperture) detection: the range at which
//           the echo arrives from the beam's own across-track angle, the
//           zero crossing of the phase difference between the receiver's
//           two halves. The ground it sees is the line where the beam's
//           axis plane (across-track angle fixed) meets the seafloor, over
//           the transmit beam's along-track width: the beam's rays are laid
//           along the track on that line, not over the disc, and their
//           ranges averaged. Near nadir a real sonar cannot use it (the
//           echo there comes from the whole footprint at once and the
//           phase ramp is flat); it is offered everywhere for comparison;
//   automatic  what a multibeam's bottom detection does: amplitude (mean)
//           for beams within phase_switch_deg of nadir, phase beyond, where
//           the echo is long and its centre of mass poorly defined (Lurton,
//           An Introduction to Underwater Acoustics, 2nd ed. 2010, sec.
//           8.3.4, bottom detection; Kongsberg EM series: amplitude near
//           nadir, phase elsewhere, chosen per beam).
enum class BeamDetection { mean, median, minimum, phase, automatic };
// "mean", "median", "min", "phase" or "auto" (sonar2oct --detection);
// UsageError otherwise.
BeamDetection parse_beam_detection(const std::string& text);

struct MultibeamOptions {
  double swath_deg = 60.0;
  double beam_spacing_deg = 0.1;
  // 3 degrees: a 0.52 m footprint at 10 m altitude, the 0.5 m resolution on
  // the seafloor that Li and Johnson-Roberson report for their sonar.
  double beam_width_deg = 3.0;
  int rays_per_beam = 16;
  // automatic by default: a multibeam's own bottom detection (sonar2oct(1)
  // gives the figures against mean, the previous default).
  BeamDetection detection = BeamDetection::automatic;
  // automatic: beams steered at most this far from nadir use amplitude
  // detection, the rest phase. Three widths of the 3-degree beam: there a
  // flat floor's echo spans about R w tan(theta) = 0.08 m of range, a 100 us
  // pulse, beyond which the echo is longer than the pulse.
  double phase_switch_deg = 9.0;
  double altitude = 10.0;      // metres above the terrain, with hold_altitude
  bool hold_altitude = true;   // false: fly the track's own z
  double range_noise = 0.02;   // standard deviation, metres
  double ping_rate_hz = defaults::kPingRateHz;  // a ping every 0.1 m at 1 m/s: every voxel row of a 0.1 m map
  double speed = defaults::kSpeedMps;           // metres per second along the track
  double max_range = 200.0;    // metres
  std::uint64_t seed = 1;

  // Throws UsageError naming the bad parameter.
  void validate() const;
  std::size_t beams() const;
};

// One point of the track the vehicle follows (a path table row).
struct TrackPoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double yaw = 0.0;  // radians counter-clockwise from +x
  double s = 0.0;    // metres along the track, non-decreasing
};

// One ping: where the sensor was and where its beams met the seafloor.
struct SonarPing {
  long long id = 0;
  double time = 0.0;  // seconds
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> soundings;
  std::vector<int> beams;  // beam index of each sounding, 0 at port (empty when unknown)
};

struct MultibeamReport {
  std::size_t pings = 0;          // pings with at least one sounding
  std::size_t pings_empty = 0;    // pings whose every beam missed the terrain
  std::size_t soundings = 0;
  std::size_t beams_missed = 0;
  std::size_t pings_left_out = 0;  // not simulated: a PingFilter left them out
};

// The ping poses along the track: origins (z held above the terrain when the
// options say so) and headings. Throws Error when the track never passes
// over the terrain, UsageError on an absurd number of pings.
std::vector<SonarPing> ping_poses(const terrain::Terrain& terrain, const std::vector<TrackPoint>& track,
                                  const MultibeamOptions& options, std::vector<double>* yaws = nullptr);
// The heights of the ground under points (NaN off it), as Terrain::height_at
// gives them however the DEM is read (terrain::dem_heights_at: in bands).
using GroundHeights = std::function<std::vector<double>(const std::vector<Eigen::Vector2d>&)>;
// ping_poses with the heights from `ground`, asked once for every ping;
// `terrain` gives only the extent the error names (its DEM's bands may be empty).
std::vector<SonarPing> ping_poses(const terrain::Terrain& terrain, const GroundHeights& ground,
                                  const std::vector<TrackPoint>& track, const MultibeamOptions& options,
                                  std::vector<double>* yaws = nullptr);

std::vector<SonarPing> simulate_multibeam(const terrain::Terrain& terrain, const RayTracer& caster,
                                          const std::vector<TrackPoint>& track, const MultibeamOptions& options,
                                          MultibeamReport* report = nullptr, const ProgressFn& progress = {});
// simulate_multibeam in pieces: the track's pings in runs of at most
// `piece_pings`, each run simulated, handed to `each` in track order and
// dropped. The pings are simulate_multibeam's whatever the pieces (a ping's
// noise depends on its id alone), so memory holds a piece, not the survey.
// Only the terrain's DEM is read (ping_poses): its mesh may be left empty
// when the caster holds it (TiledRaycaster).
MultibeamReport simulate_multibeam_pieces(const terrain::Terrain& terrain, const RayTracer& caster,
                                          const std::vector<TrackPoint>& track, const MultibeamOptions& options,
                                          std::size_t piece_pings,
                                          const std::function<void(std::vector<SonarPing>&&)>& each,
                                          const ProgressFn& progress = {});
// Which pings of the track to simulate, from a ping's pose (its origin, z
// held, and heading) before it is simulated; the others are left out.
using PingFilter = std::function<bool(const SonarPing& pose, double yaw)>;
// The same with the ground's heights from `ground` (ping_poses above). With
// `keep`, only the pings it keeps are simulated, handed on and counted (one
// job's share of a pass: sonar2oct --tile-row); each is the ping
// simulate_multibeam gives.
MultibeamReport simulate_multibeam_pieces(const terrain::Terrain& terrain, const GroundHeights& ground,
                                          const RayTracer& caster, const std::vector<TrackPoint>& track,
                                          const MultibeamOptions& options, std::size_t piece_pings,
                                          const std::function<void(std::vector<SonarPing>&&)>& each,
                                          const ProgressFn& progress = {}, const PingFilter& keep = {});
// The first ping of the track with a sounding, as simulate_multibeam gives
// it, simulated from the track's start in batches of 1, 2, 4, ... up to
// `batch` pings; none when no ping has one.
std::optional<SonarPing> first_ping_with_soundings(const terrain::Terrain& terrain, const GroundHeights& ground,
                                                   const RayTracer& caster, const std::vector<TrackPoint>& track,
                                                   const MultibeamOptions& options, std::size_t batch = 64);
// Where a ping's soundings can lie, before it is simulated, over a mesh no
// lower than `floor_z`: every ray of a beam at `angle` from straight down
// points at least cos(|angle| + width / 2) downward, so its hit lies within
// (z - floor_z) / cos(|angle| + width / 2) of the sensor (and within
// max_range), and the sounding at most the ping's own noise draw (drawn as
// the simulation draws it) farther. `box` holds the origin's XY and every
// sounding's; `range` bounds every sounding's distance from the origin.
struct PingReach {
  Eigen::Vector2d min = Eigen::Vector2d::Zero(), max = Eigen::Vector2d::Zero();
  double range = 0.0;
};
PingReach ping_reach(const SonarPing& pose, double yaw, const MultibeamOptions& options, double floor_z);

// The unit directions of every sub-ray of one beam (exposed for tests): a
// sunflower over the cone's disc.
std::vector<Eigen::Vector3d> beam_rays(const Eigen::Vector3d& axis, const Eigen::Vector3d& forward,
                                       double beam_width_deg, int rays);
// The rays a phase-detected beam sees: `rays` directions evenly over the
// cone's width along `forward`, in the plane of the axis and `forward` (the
// beam's across-track angle).
std::vector<Eigen::Vector3d> beam_line_rays(const Eigen::Vector3d& axis, const Eigen::Vector3d& forward,
                                            double beam_width_deg, int rays);

// How well a map's top surface matches the terrain it was simulated over:
// for each XY column of the map (over the terrain's extent) that holds an
// occupied voxel, the highest occupied voxel centre minus the terrain height
// at the column centre.
struct SurfaceAgreement {
  std::size_t columns = 0;           // columns over the terrain (with a height)
  std::size_t compared = 0;          // of them, columns with an occupied voxel
  double mean_error = 0.0;           // signed, metres (map minus terrain)
  double mean_abs_error = 0.0;
  double p95_abs_error = 0.0;
  double max_abs_error = 0.0;
  // The same for the sub-voxel top (the mean height of the hits recorded
  // around the top occupied voxel, ColumnSummary::top_hit_z), over the
  // columns that have one: what a sounding's own height gives beyond the
  // voxel's quantisation.
  struct Heights {
    std::size_t compared = 0;
    double mean_error = 0.0, mean_abs_error = 0.0, p95_abs_error = 0.0, max_abs_error = 0.0;
  } subvoxel;
  // Bands "map_top_z_m", "terrain_z_m", "error_m" on the map's column lattice
  // (NaN where a column has no occupied voxel or no terrain).
  io::Raster grid;
};
SurfaceAgreement compare_top_surface(const map::OccupancyMap& map, const terrain::Terrain& terrain);

}  // namespace auvsurvey::sim
