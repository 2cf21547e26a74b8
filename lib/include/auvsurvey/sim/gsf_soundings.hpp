#pragma once
// GSF multibeam pings (io/gsf.hpp) as soundings in a projected CRS, to take
// the road real soundings tables take into the map (multibeam_soundings.hpp).

#include <cstddef>
#include <string>
#include <vector>

#include "auvsurvey/io/gsf.hpp"
#include "auvsurvey/sim/multibeam.hpp"

namespace auvsurvey::sim {

struct GsfSoundingOptions {
  // Projected CRS of the soundings; empty: the WGS 84 UTM zone of the first
  // ping that has a valid beam.
  std::string crs;
  // A beam farther than this from its ship (metres) is refused as absurd,
  // as in a soundings table.
  double max_distance = 20000.0;
};

struct GsfSoundingReport {
  std::string version;                // "GSF-v03.06"
  std::string crs;                    // the CRS the soundings are in
  std::size_t records = 0;            // records in the file
  std::size_t pings = 0;              // pings with a valid beam (the pings returned)
  std::size_t pings_ignored = 0;      // pings flagged to be ignored, or with no valid beam
  std::size_t beams = 0;              // valid beams (the soundings returned)
  std::size_t beams_flagged = 0;      // beams flagged to be ignored in the other pings
  std::size_t unknown_records = 0;    // records of unknown type, skipped
  std::size_t attitude_records = 0;   // attitude measurements read
};

// One SonarPing a GSF ping with a valid beam (io::GsfPing::beam_valid),
// id the ping's index in the file, time its time. The ship's reference
// point, projected, is the sensor origin at z = 0 (the sea surface; the
// transducer's draft is not in GSF's ping). Each beam lies at the ship's
// position moved along the geodesic by its along-track (forward, along
// the heading) and across-track (starboard) distances, projected, at
// z = -depth (z up). Records of unknown type are reported through warn()
// (core/warning.hpp). Throws Error ("name: record N: ...") on a beam with no
// across- or along-track distance, one farther than max_distance, or a
// position PROJ cannot project.
std::vector<SonarPing> gsf_soundings(const io::GsfFile& file, const std::string& name,
                                     const GsfSoundingOptions& options, GsfSoundingReport* report = nullptr);

}  // namespace auvsurvey::sim
