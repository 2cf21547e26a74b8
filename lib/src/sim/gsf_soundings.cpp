#include "auvsurvey/sim/gsf_soundings.hpp"

#include <cmath>
#include <memory>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/core/warning.hpp"
#include "auvsurvey/io/geodetic.hpp"
#include "auvsurvey/io/raster.hpp"

namespace auvsurvey::sim {

std::vector<SonarPing> gsf_soundings(const io::GsfFile& file, const std::string& name,
                                     const GsfSoundingOptions& options, GsfSoundingReport* report) {
  GsfSoundingReport r;
  r.version = file.version;
  r.records = file.records;
  r.unknown_records = file.unknown_records;
  r.attitude_records = file.attitude.size();
  r.crs = options.crs;
  constexpr double deg = M_PI / 180.0;

  std::vector<SonarPing> pings;
  std::unique_ptr<io::LonLatProjector> projector;
  for (std::size_t i = 0; i < file.pings.size(); ++i) {
    const io::GsfPing& g = file.pings[i];
    auto fail = [&](const std::string& what) {
      throw Error(name, "record " + std::to_string(g.record) + " (ping " + std::to_string(i) + "): " + what);
    };
    std::vector<std::size_t> valid;
    for (std::size_t k = 0; k < g.beams; ++k) {
      if (g.beam_valid(k)) valid.push_back(k);
      else if (!g.ignored()) ++r.beams_flagged;
    }
    if (valid.empty()) {
      ++r.pings_ignored;
      continue;
    }
    if (g.across_track.size() != g.beams || g.along_track.size() != g.beams)
      fail("a ping with depths needs its across-track and along-track arrays");
    if (!projector) {
      if (r.crs.empty()) r.crs = io::utm_crs_for(g.longitude_deg, g.latitude_deg);
      projector = std::make_unique<io::LonLatProjector>(r.crs);
    }
    // Level offsets turned from the ship's frame (forward, starboard) to
    // true east and north by the heading, then moved along the geodesic.
    const double h = g.heading_deg * deg;
    std::vector<double> x{g.longitude_deg}, y{g.latitude_deg};
    for (const std::size_t k : valid) {
      const double along = g.along_track[k], across = g.across_track[k], depth = g.depth[k];
      const double horizontal = std::hypot(along, across);
      if (!std::isfinite(horizontal) || !(std::hypot(horizontal, depth) <= options.max_distance))
        fail("beam " + std::to_string(k) + " lies " + human_number(std::hypot(horizontal, depth)) +
             " m from its ship (more than " + human_number(options.max_distance) + " m)");
      const double east = along * std::sin(h) + across * std::cos(h);
      const double north = along * std::cos(h) - across * std::sin(h);
      double lon, lat;
      io::offset_lonlat(g.longitude_deg, g.latitude_deg, east, north, lon, lat);
      x.push_back(lon);
      y.push_back(lat);
    }
    try {
      projector->project(x, y);
    } catch (const Error& e) {
      fail(e.message());
    }
    SonarPing ping;
    ping.id = static_cast<long long>(i);
    ping.time = g.time;
    ping.origin = Eigen::Vector3d(x[0], y[0], 0.0);
    for (std::size_t j = 0; j < valid.size(); ++j) {
      ping.soundings.emplace_back(x[j + 1], y[j + 1], -g.depth[valid[j]]);
      ping.beams.push_back(static_cast<int>(valid[j]));
    }
    r.beams += valid.size();
    pings.push_back(std::move(ping));
  }
  r.pings = pings.size();
  if (r.unknown_records)
    warn(display_name(name) + ": skipped " + std::to_string(r.unknown_records) + " GSF record" +
         (r.unknown_records == 1 ? "" : "s") + " of unknown type");
  if (report) *report = r;
  return pings;
}

}  // namespace auvsurvey::sim
