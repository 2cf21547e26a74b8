#pragma once
// Soundings tables (see auvsurvey-formats(5)) and their insertion into an
// occupancy map: one row a beam, with the sensor position of its ping,
//   ping_id, time_s, sensor_x_m, sensor_y_m, sensor_z_m, x_m, y_m, z_m [, beam]
// Real soundings (exported from MB-System's mblist) and simulated ones
// (sim/multibeam.hpp) take the same road into the map.

#include <functional>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/map/insert.hpp"
#include "auvsurvey/map/map_set.hpp"
#include "auvsurvey/map/occupancy_map.hpp"
#include "auvsurvey/sim/multibeam.hpp"
#include "auvsurvey/sim/tiled_raycaster.hpp"

namespace auvsurvey::sim {

inline const std::vector<std::string> kSoundingColumns = {"ping_id", "time_s",  "sensor_x_m", "sensor_y_m",
                                                          "sensor_z_m", "x_m", "y_m", "z_m", "beam"};

// Writes one row per sounding, pings in order.
void write_soundings(std::ostream& out, const std::vector<SonarPing>& pings);
void write_soundings_file(const std::string& target, const std::vector<SonarPing>& pings);
// A soundings table written a piece of pings at a time, atomically: nothing
// is in place until commit() ('-': stdout).
class SoundingsWriter {
 public:
  explicit SoundingsWriter(const std::string& target);
  ~SoundingsWriter();
  SoundingsWriter(const SoundingsWriter&) = delete;
  SoundingsWriter& operator=(const SoundingsWriter&) = delete;
  void write(const std::vector<SonarPing>& pings);
  void commit();

 private:
  std::unique_ptr<io::AtomicOutput> output_;
  std::unique_ptr<io::CsvWriter> csv_;
};

// Groups rows into pings: a ping is a run of consecutive rows with the same
// ping_id and the same sensor position (a sensor that moves within a ping
// starts a new scan, so every ray keeps its own origin). time_s and beam are
// optional. Throws Error (file:line) on an empty table, a missing column, a
// non-finite number or a sounding farther than `max_distance` metres from its
// sensor (absurd values), so that nothing unbounded reaches the map.
std::vector<SonarPing> read_soundings(const io::CsvTable& table, double max_distance = 20000.0);
std::vector<SonarPing> read_soundings_file(const std::string& path, double max_distance = 20000.0);

// How a sounding updates the map.
//   axis (the default): one hit at the sounding and free space along its
//         ray, as a multibeam reports its sounding: one a beam, on the
//         beam's axis, at the range its bottom detection finds (the
//         footprint is already in that range: BeamDetection). Pings farther
//         apart than a voxel leave stripes of unseen rows.
//   cone: the beam's footprint. A beam reports one range, but its echo comes
//         from anywhere in its cone's footprint (about 0.5 m across for 3
//         degrees at 10 m), so the hit goes to every voxel of the footprint:
//         the cone's intersection with a level floor at the sounding's depth,
//         an ellipse R tan(w/2) along the track and R tan(w/2) / cos(theta)
//         across it (R the range, theta the beam's angle from straight
//         down), each map column whose centre lies inside it getting a hit
//         at the sounding's depth. Free space is carved along the ray to each
//         such voxel's centre (OctoMap's discretised insertion: one ray per
//         voxel hit). The evidence is uniform over the footprint (a top-hat
//         beam pattern). Pings closer than the footprint's along-track
//         length then leave no rows between them unseen. It is not how a
//         sounding forms: it spreads each beam's depth over ground the beam
//         averaged, at voxel-centre heights (no sub-voxel height), and on
//         the synthetic 20 x 30 m terrains at 10 Hz its top surface lay further from
//         the truth than the axis's (sonar2oct(1)).
enum class Footprint { cone, axis };
// "cone" or "axis" (sonar2oct --footprint); UsageError otherwise.
Footprint parse_footprint(const std::string& text);
// Across the track, a ping's neighbouring beams already sample one
// footprint many times (601 beams over 60 degrees land 2 cm apart at 10 m):
//   cone:       the cone's full width across the track too (smooths the
//               surface over the footprint in both directions, as the beam
//               does; lifts the top surface where footprints overlap rough
//               ground: on the 50 x 75 m reef at 10 Hz, bias +0.049 m against
//               +0.024 m, but the 5 m rugosity ranks the true one better,
//               Spearman 0.73 against 0.48);
//   neighbours: a sounding's footprint reaches across the track only halfway
//               to its farther neighbour in the ping (at least half a voxel,
//               at most the cone's width), so one beam's depth does not
//               spread over its neighbours' columns (the thin beam's surface
//               error, without its stripes).
enum class FootprintAcross { cone, neighbours };
// "cone" or "neighbours" (sonar2oct --footprint-across); UsageError otherwise.
FootprintAcross parse_footprint_across(const std::string& text);
struct FootprintOptions {
  Footprint model = Footprint::axis;
  FootprintAcross across = FootprintAcross::cone;
  double beam_width_deg = 3.0;  // full cone angle
  void validate() const;        // throws UsageError
};

struct SoundingInsertReport {
  std::size_t pings = 0;
  std::size_t soundings = 0;
  std::size_t footprint_voxels = 0;  // hits inserted (cone: voxels of the footprints, per ping)
  // Bounding box of the soundings inserted (world metres); zero when none.
  Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Zero();
  // Median distance between consecutive pings' sensor positions, and median
  // along-track length of a ping's nadir-most footprint, 2 R tan(w/2)
  // (metres; 0 when fewer than two pings). Spacing above footprint leaves
  // unseen rows between pings, whatever the footprint model.
  double ping_spacing_m = 0.0;
  double footprint_m = 0.0;
  std::size_t tiles_written = 0;  // insert_pings_tiled
};

// Inserts each ping as one scan from its sensor position (OctoMap's update:
// each voxel at most once per ping, hits win over misses), each sounding as
// the footprint says. When `map` is empty it is made from `new_map`, its
// frame origin chosen from the first ping unless given. Throws UsageError
// when a ping's footprints would cover an unbounded number of voxels (a
// resolution far finer than the footprint).
SoundingInsertReport insert_pings(std::optional<map::OccupancyMap>& map, const std::vector<SonarPing>& pings,
                                  const map::SensorModel& model, const map::NewMapOptions& new_map,
                                  const FootprintOptions& footprint, const ProgressFn& progress = {});
// insert_pings into a map set (map/map_set.hpp): each ping's scan goes to the
// tiles its rays cross, and each tile is made alone, as the one map would
// hold it. A new set (`set` empty) is made in `dir` with the frame a new map
// would get, `tile_edge` and `margin`; otherwise its tiles are updated.
//
// `tile_row`: one job's share of a run (sonar2oct --tile-row): every ping is
// read and routed, only the tiles of that row of the set's grid are made,
// and a new set is joined (map::MapSet::join), so the jobs' tiles together
// are the sequential run's, byte for byte. The report's counts are then the
// whole input's, tiles_written the row's.
SoundingInsertReport insert_pings_tiled(std::optional<map::MapSet>& set, const std::string& dir,
                                        const std::vector<SonarPing>& pings, const map::SensorModel& model,
                                        const map::NewMapOptions& new_map, double tile_edge, double margin,
                                        const FootprintOptions& footprint, const ProgressFn& progress = {},
                                        std::optional<int> tile_row = std::nullopt);
// Whether a file is a soundings table rather than GSF or an mblist listing
// (by its first 64 KiB; false for "-").
bool is_soundings_table_file(const std::string& path);
// Reads a soundings table file in pieces of about `piece_bytes`, each of
// whole pings (a piece ends where ping_id changes), and hands each piece's
// pings to `each` in file order: the pings read_soundings_file gives, with
// its errors (file:line), without holding the file. A quoted field may not
// hold a line break.
void for_each_soundings_piece(const std::string& path, double max_distance, std::size_t piece_bytes,
                              const std::function<void(std::vector<SonarPing>&&)>& each);
// insert_pings_tiled from pings made in pieces: `produce` hands each piece,
// in order, to the function it is given, and the pieces are inserted as
// they come (a new set's frame from the first ping with soundings). The
// tiles equal insert_pings_tiled's of all the pings at once. `tile_row` as
// insert_pings_tiled's; a new set with a given frame origin is joined even
// when no piece comes.
SoundingInsertReport insert_ping_pieces_tiled(
    std::optional<map::MapSet>& set, const std::string& dir,
    const std::function<void(const std::function<void(std::vector<SonarPing>&&)>&)>& produce,
    const map::SensorModel& model, const map::NewMapOptions& new_map, double tile_edge, double margin,
    const FootprintOptions& footprint, const ProgressFn& progress = {}, std::optional<int> tile_row = std::nullopt);
// The simulated multibeam pass into a map set, streamed (sonar2oct -t into a
// set): the mesh file is cast against in chunks (TiledRaycaster, `chunks`),
// the pings along `track` are simulated a piece of `piece_pings` at a time
// over the terrain's DEM beside the mesh, read in bands under the track
// (terrain::dem_heights_at; `terrain` gives its grid: terrain::dem_grid's
// will do, with no bands or mesh loaded), each piece written
// to `soundings_out` when that is not empty (a soundings table, atomically,
// '-': stdout) and inserted into the set as insert_ping_pieces_tiled does:
// memory for a few chunks, a piece and a tile. The tiles and soundings equal
// simulate_multibeam's over one Raycaster inserted by insert_pings_tiled.
//
// `tile_row`: one job's row of tiles (sonar2oct --tile-row). Only the pings
// whose swath can reach the row are simulated: those whose ping_reach over
// the mesh's lowest vertex, widened by the cone's footprint (with that
// model) and two voxels, meets the row's band of y; the rest are left out
// (simulated.pings_left_out). A new set's frame is the sequential run's:
// from the first ping with soundings, simulated first (unless
// new_map.frame_origin is given), and the set is joined. `soundings_out`
// must then be empty (a job has only some of the pings): UsageError.
struct StreamedPassReport {
  MultibeamReport simulated;
  SoundingInsertReport inserted;
  bool any_soundings = false;  // some ping of the whole pass has a sounding (with tile_row: the first was simulated)
  // The caster's chunks: the mesh's triangles, the chunks holding any, their
  // edge (metres) and how many scene builds the pass took.
  std::size_t faces = 0, chunks = 0, chunk_builds = 0;
  double chunk_edge = 0.0;
};
StreamedPassReport simulate_pass_into_map_set(std::optional<map::MapSet>& set, const std::string& dir,
                                              const terrain::Terrain& terrain, const std::string& mesh_path,
                                              const std::vector<TrackPoint>& track, const MultibeamOptions& beams,
                                              const TiledRaycasterOptions& chunks,
                                              const std::string& soundings_out, const map::SensorModel& model,
                                              const map::NewMapOptions& new_map, double tile_edge, double margin,
                                              const FootprintOptions& footprint, const ProgressFn& progress = {},
                                              std::size_t piece_pings = 4096,
                                              std::optional<int> tile_row = std::nullopt);
// insert_pings_tiled from a soundings table file read in pieces: memory for
// one piece and one tile, however long the survey.
SoundingInsertReport insert_soundings_file_tiled(std::optional<map::MapSet>& set, const std::string& dir,
                                                 const std::string& path, double max_distance,
                                                 const map::SensorModel& model, const map::NewMapOptions& new_map,
                                                 double tile_edge, double margin, const FootprintOptions& footprint,
                                                 const ProgressFn& progress = {},
                                                 std::size_t piece_bytes = std::size_t{64} << 20,
                                                 std::optional<int> tile_row = std::nullopt);
// The same with the default footprint (axis, 3 degrees).
SoundingInsertReport insert_pings(std::optional<map::OccupancyMap>& map, const std::vector<SonarPing>& pings,
                                  const map::SensorModel& model, const map::NewMapOptions& new_map,
                                  const ProgressFn& progress = {});

// The voxels one ping's footprints hit (cone model): voxel centres, world
// metres, each once, in a fixed order. Exposed for tests.
std::vector<Eigen::Vector3d> footprint_voxels(const map::OccupancyMap& map, const SonarPing& ping,
                                              const FootprintOptions& footprint);

}  // namespace auvsurvey::sim
