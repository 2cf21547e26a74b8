#pragma once
// Soundings tables (see auvsurvey-formats(5)) and their insertion into an
// occupancy map: one row a beam, with the sensor position of its ping,
//   ping_id, time_s, sensor_x_m, sensor_y_m, sensor_z_m, x_m, y_m, z_m [, beam]
// Real soundings (exported from MB-System's mblist) and simulated ones
// (sim/multibeam.hpp) take the same road into the map.

#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/map/insert.hpp"
#include "auvsurvey/map/occupancy_map.hpp"
#include "auvsurvey/sim/multibeam.hpp"

namespace auvsurvey::sim {

inline const std::vector<std::string> kSoundingColumns = {"ping_id", "time_s",  "sensor_x_m", "sensor_y_m",
                                                          "sensor_z_m", "x_m", "y_m", "z_m", "beam"};

// Writes one row per sounding, pings in order.
void write_soundings(std::ostream& out, const std::vector<SonarPing>& pings);
void write_soundings_file(const std::string& target, const std::vector<SonarPing>& pings);

// Groups rows into pings: a ping is a run of consecutive rows with the same
// ping_id and the same sensor position (a sensor that moves within a ping
// starts a new scan, so every ray keeps its own origin). time_s and beam are
// optional. Throws Error (file:line) on an empty table, a missing column, a
// non-finite number or a sounding farther than `max_distance` metres from its
// sensor (absurd values), so that nothing unbounded reaches the map.
std::vector<SonarPing> read_soundings(const io::CsvTable& table, double max_distance = 20000.0);
std::vector<SonarPing> read_soundings_file(const std::string& path, double max_distance = 20000.0);

struct SoundingInsertReport {
  std::size_t pings = 0;
  std::size_t soundings = 0;
  // Bounding box of the soundings inserted (world metres); zero when none.
  Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Zero();
};

// Inserts each ping as one scan from its sensor position (OctoMap's update:
// each voxel at most once per ping, hits win over misses). When `map` is
// empty it is made from `new_map`, its frame origin chosen from the first
// ping unless given.
SoundingInsertReport insert_pings(std::optional<map::OccupancyMap>& map, const std::vector<SonarPing>& pings,
                                  const map::SensorModel& model, const map::NewMapOptions& new_map,
                                  const ProgressFn& progress = {});

}  // namespace auvsurvey::sim
