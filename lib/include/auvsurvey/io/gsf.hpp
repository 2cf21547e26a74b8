#pragma once
// GSF (Generic Sensor Format, version 3.x; Leidos doc 98-16, "Generic Sensor
// Format Specification"), read natively from the public specification: the
// swath bathymetry pings (their header's navigation and attitude, and the
// beam arrays of depth, across-track and along-track distance, two-way
// travel time, beam angle and beam flags, each scaled by the ping's scale
// factors) and the attitude records. Other records (comments, history,
// processing parameters, sound velocity profiles, summaries, sensor-specific
// subrecords) are skipped by their sizes.
//
// A GSF file is a sequence of big-endian records, each
//   uint32 data size, uint32 id (bits 0-21 the record type, bit 31 set when a
//   uint32 checksum follows), [uint32 checksum], data (padded to 4 bytes),
// whose first record is the header, the text "GSF-v03.nn". A ping's arrays
// are subrecords, each a uint32 of id (bits 24-31) and size (bits 0-23)
// followed by one value per beam, decoded as value / multiplier - offset
// with the multiplier and offset of the latest scale factor subrecord (a
// file gives them on its first ping and again only when they change).

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace auvsurvey::io {

// Ping flags bit 0 and beam flags bit 0: the ping or beam is to be ignored
// (rejected by the sonar or an editor); the other bits give reasons.
inline constexpr unsigned kGsfIgnorePing = 0x0001;
inline constexpr unsigned kGsfIgnoreBeam = 0x01;

struct GsfPing {
  std::size_t record = 0;  // 1-based record number in the file (the header is record 1)
  double time = 0.0;       // POSIX seconds, UTC
  double longitude_deg = 0.0, latitude_deg = 0.0;  // of the ship's reference point, WGS 84
  double heading_deg = 0.0;                        // clockwise from true north
  double pitch_deg = 0.0, roll_deg = 0.0;          // as GSF gives them: pitch positive bow up, roll positive port up
  double heave_m = 0.0, course_deg = 0.0, speed_knots = 0.0;
  double tide_corrector_m = 0.0, depth_corrector_m = 0.0;
  double height_m = 0.0, separation_m = 0.0, gps_tide_corrector_m = 0.0;
  int center_beam = 0;
  unsigned ping_flags = 0;
  std::size_t beams = 0;
  // One value a beam, in metres, seconds and degrees; empty when the ping
  // has no such array. depth is positive down; across_track positive to
  // starboard, along_track positive forward, both from the reference point
  // in the ship's level frame (the sonar's attitude already applied).
  std::vector<double> depth, across_track, along_track, travel_time, beam_angle;
  std::vector<std::uint8_t> beam_flags;

  bool ignored() const { return (ping_flags & kGsfIgnorePing) != 0; }
  // A beam with a depth, not flagged to be ignored, in a ping not ignored.
  bool beam_valid(std::size_t beam) const;
};

struct GsfAttitude {
  double time = 0.0;  // POSIX seconds
  double pitch_deg = 0.0, roll_deg = 0.0, heave_m = 0.0, heading_deg = 0.0;
};

struct GsfFile {
  std::string version;  // "GSF-v03.06"
  std::vector<GsfPing> pings;
  std::vector<GsfAttitude> attitude;  // every measurement of every attitude record, in file order
  std::size_t records = 0;            // records in the file, the header included
  std::size_t unknown_records = 0;    // records of a type this reader does not know, skipped
};

// True when `bytes` begins as a GSF file does: a header record whose text
// starts "GSF-v". The content decides, whatever the file is called (.gsf,
// MB-System's .gsf.mb121).
bool looks_like_gsf(std::string_view bytes);

// Decodes a whole GSF file held in memory; `name` is used in messages.
// Throws Error("name", "record N (type at byte B): what is wrong") on a
// truncated record, an array whose size is not one value a beam, an array
// with no scale factor, a zero multiplier, a version other than 3.x or a
// number out of its range, so that nothing unbounded is allocated.
GsfFile parse_gsf(std::string_view bytes, const std::string& name);
// The same from a file ("-": the standard input).
GsfFile read_gsf(const std::string& path);

// The attitude at `time`, linearly interpolated between the measurements
// around it (heading across north the short way); false when `time` lies
// outside the measurements or more than `max_gap_s` from both neighbours.
bool gsf_attitude_at(const std::vector<GsfAttitude>& attitude, double time, GsfAttitude& out, double max_gap_s = 1.0);

}  // namespace auvsurvey::io
