#include "auvsurvey/sim/multibeam_soundings.hpp"

#include <cmath>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/file.hpp"

namespace auvsurvey::sim {

void write_soundings(std::ostream& out, const std::vector<SonarPing>& pings) {
  io::CsvWriter csv(out, kSoundingColumns);
  for (const auto& ping : pings)
    for (std::size_t k = 0; k < ping.soundings.size(); ++k) {
      const Eigen::Vector3d& p = ping.soundings[k];
      csv << ping.id << ping.time << ping.origin.x() << ping.origin.y() << ping.origin.z() << p.x() << p.y() << p.z();
      if (k < ping.beams.size())
        csv << static_cast<long long>(ping.beams[k]);
      else
        csv.empty();
      csv.end_row();
    }
}

void write_soundings_file(const std::string& target, const std::vector<SonarPing>& pings) {
  io::AtomicOutput output(target);
  write_soundings(output.stream(), pings);
  output.commit();
}

std::vector<SonarPing> read_soundings(const io::CsvTable& table, double max_distance) {
  if (table.rows() == 0) throw Error(table.name(), "soundings table has no rows");
  const std::size_t c_ping = table.column("ping_id");
  const auto c_time = table.find_column("time_s");
  const auto c_beam = table.find_column("beam");
  const std::size_t c_sx = table.column("sensor_x_m"), c_sy = table.column("sensor_y_m"),
                    c_sz = table.column("sensor_z_m");
  const std::size_t c_x = table.column("x_m"), c_y = table.column("y_m"), c_z = table.column("z_m");

  std::vector<SonarPing> pings;
  for (std::size_t r = 0; r < table.rows(); ++r) {
    const long long id = table.integer(r, c_ping);
    const Eigen::Vector3d sensor(table.number(r, c_sx), table.number(r, c_sy), table.number(r, c_sz));
    const Eigen::Vector3d point(table.number(r, c_x), table.number(r, c_y), table.number(r, c_z));
    const double distance = (point - sensor).norm();
    if (!(distance <= max_distance))
      throw Error(table.name(), table.line_of(r),
                  "sounding lies " + io::format_double(distance) + " m from its sensor (more than " +
                      io::format_double(max_distance) + " m)");
    const double time = c_time ? table.optional_number(r, *c_time).value_or(0.0) : 0.0;
    if (pings.empty() || pings.back().id != id || pings.back().origin != sensor) {
      SonarPing ping;
      ping.id = id;
      ping.time = time;
      ping.origin = sensor;
      pings.push_back(std::move(ping));
    }
    pings.back().soundings.push_back(point);
    if (c_beam) {
      const auto beam = table.optional_number(r, *c_beam);
      pings.back().beams.push_back(beam ? static_cast<int>(*beam) : -1);
    }
  }
  return pings;
}

std::vector<SonarPing> read_soundings_file(const std::string& path, double max_distance) {
  return read_soundings(io::CsvTable::read(path), max_distance);
}

SoundingInsertReport insert_pings(std::optional<map::OccupancyMap>& map, const std::vector<SonarPing>& pings,
                                  const map::SensorModel& model, const map::NewMapOptions& new_map,
                                  const ProgressFn& progress) {
  model.validate();
  // OctoMap reads only a negative max range as "no limit" (0 would cut every
  // ray at the sensor); SensorModel documents <= 0 as no limit.
  map::SensorModel scan_model = model;
  if (scan_model.max_range <= 0.0) scan_model.max_range = -1.0;
  SoundingInsertReport report;
  for (std::size_t i = 0; i < pings.size(); ++i) {
    const SonarPing& ping = pings[i];
    if (i % 16 == 0) report_progress(progress, "inserting pings", i, pings.size());
    if (ping.soundings.empty()) continue;
    if (!map) {
      map::MapFrame frame;
      frame.crs = new_map.crs;
      frame.origin = new_map.frame_origin ? *new_map.frame_origin
                                          : map::choose_frame_origin(ping.soundings, ping.origin, new_map.resolution);
      map.emplace(new_map.resolution, frame);
    }
    map->insert_scan(ping.soundings, ping.origin, scan_model);
    for (const auto& p : ping.soundings) {
      report.min = report.soundings == 0 ? p : report.min.cwiseMin(p);
      report.max = report.soundings == 0 ? p : report.max.cwiseMax(p);
      ++report.soundings;
    }
    ++report.pings;
  }
  report_progress(progress, "inserting pings", pings.size(), pings.size());
  if (!map) {
    map::MapFrame frame;
    frame.crs = new_map.crs;
    if (new_map.frame_origin) frame.origin = *new_map.frame_origin;
    map.emplace(new_map.resolution, frame);
  }
  return report;
}

}  // namespace auvsurvey::sim
