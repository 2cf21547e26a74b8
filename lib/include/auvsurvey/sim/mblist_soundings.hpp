#pragma once
// MB-System's mblist listing of beams as soundings in a projected CRS:
//   mblist -I survey.mb121 -MA -G, -ONM_X_Y,DXYz
// prints one beam a line, 8 numbers between commas, tabs or spaces: ping
// number, POSIX time, sensor longitude, sensor latitude, sensor depth, beam
// longitude, beam latitude, beam depth (degrees, metres positive down).
// mblist leaves flagged beams out by default.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "auvsurvey/sim/multibeam.hpp"

namespace auvsurvey::sim {

// True when the first line that is neither empty nor a '#' comment holds
// exactly 8 numbers (a soundings table begins with its header instead).
bool looks_like_mblist(std::string_view text);

struct MblistOptions {
  std::string crs;  // projected; empty: the WGS 84 UTM zone of the first beam's sensor
  double max_distance = 20000.0;  // metres from sensor to beam, as for a soundings table
};

struct MblistReport {
  std::string crs;
  std::size_t beams = 0, pings = 0;
};

// Consecutive lines with the same ping number and sensor position are one
// ping. Positions are projected into the CRS (PROJ), depths negated into z.
// Throws Error (name:line) on a line that is not 8 numbers, a latitude or
// longitude out of range, a non-integer ping number, a beam farther than
// max_distance from its sensor, or a listing without beams.
std::vector<SonarPing> mblist_soundings(std::string_view text, const std::string& name, const MblistOptions& options,
                                        MblistReport* report = nullptr);

}  // namespace auvsurvey::sim
