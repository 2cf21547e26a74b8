#include "auvsurvey/sim/mblist_soundings.hpp"

#include <cmath>
#include <memory>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/io/geodetic.hpp"
#include "auvsurvey/io/raster.hpp"

namespace auvsurvey::sim {
namespace {

constexpr std::size_t kFields = 8;

// The fields of one line, split at commas, tabs and spaces (mblist -G sets
// the delimiter; runs of blanks are one).
std::vector<std::string_view> fields_of(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    if (i >= line.size()) break;
    std::size_t j = i;
    while (j < line.size() && line[j] != ',' && line[j] != ' ' && line[j] != '\t') ++j;
    out.push_back(line.substr(i, j - i));
    while (j < line.size() && (line[j] == ' ' || line[j] == '\t')) ++j;
    if (j < line.size() && line[j] == ',') {
      ++j;
      if (j == line.size()) out.emplace_back();  // a trailing comma: an empty last field
    }
    i = j;
  }
  return out;
}

// Calls visit(line_number, line) for each line that is not empty or a comment.
template <class Visit>
void for_each_data_line(std::string_view text, Visit visit) {
  long number = 0;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    ++number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const std::size_t first = line.find_first_not_of(" \t");
    if (first != std::string_view::npos && line[first] != '#')
      if (!visit(number, line)) return;
    if (end == text.size()) break;
    start = end + 1;
  }
}

}  // namespace

bool looks_like_mblist(std::string_view text) {
  bool result = false;
  for_each_data_line(text, [&](long, std::string_view line) {
    const auto f = fields_of(line);
    result = f.size() == kFields;
    for (const auto& field : f) result = result && io::parse_double(field).has_value();
    return false;  // the first data line decides
  });
  return result;
}

std::vector<SonarPing> mblist_soundings(std::string_view text, const std::string& name, const MblistOptions& options,
                                        MblistReport* report) {
  struct Row {
    long line;
    long long ping;
    double time;
    double v[6];  // sensor lon, lat, depth, beam lon, lat, depth
  };
  std::vector<Row> rows;
  for_each_data_line(text, [&](long number, std::string_view line) {
    const auto f = fields_of(line);
    if (f.size() != kFields)
      throw Error(name, number, "an mblist line has " + std::to_string(f.size()) + " fields, not 8");
    double v[kFields];
    for (std::size_t k = 0; k < kFields; ++k) {
      const auto x = io::parse_double(f[k]);
      if (!x || !std::isfinite(*x))
        throw Error(name, number, "field " + std::to_string(k + 1) + " '" + std::string(f[k].substr(0, 40)) +
                                      "' is not a finite number");
      v[k] = *x;
    }
    if (v[0] != std::floor(v[0]) || std::abs(v[0]) > 9e15)
      throw Error(name, number, "ping number " + std::string(f[0].substr(0, 40)) + " is not an integer");
    for (const int k : {2, 5})
      if (!(std::abs(v[k]) <= 360.0) || !(std::abs(v[k + 1]) <= 90.0))
        throw Error(name, number, "longitude " + human_number(v[k]) + ", latitude " + human_number(v[k + 1]) +
                                      " is not a position on the Earth");
    for (const int k : {4, 7})
      if (!(std::abs(v[k]) <= 1e5)) throw Error(name, number, "depth " + human_number(v[k]) + " m is absurd");
    rows.push_back(Row{number, static_cast<long long>(v[0]), v[1], {v[2], v[3], v[4], v[5], v[6], v[7]}});
    return true;
  });
  if (rows.empty()) throw Error(name, "the mblist listing has no beams");

  MblistReport r;
  r.crs = options.crs.empty() ? io::utm_crs_for(rows.front().v[0], rows.front().v[1]) : options.crs;
  const io::LonLatProjector projector(r.crs);
  std::vector<double> x, y;
  x.reserve(2 * rows.size());
  y.reserve(2 * rows.size());
  for (const Row& row : rows) {
    // Longitudes beyond 180 (MB-System may list 0 to 360) are the same meridians.
    x.push_back(std::remainder(row.v[0], 360.0)), y.push_back(row.v[1]);
    x.push_back(std::remainder(row.v[3], 360.0)), y.push_back(row.v[4]);
  }
  try {
    projector.project(x, y);
  } catch (const Error& e) {
    throw Error(name, e.message());
  }
  std::vector<SonarPing> pings;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Row& row = rows[i];
    const Eigen::Vector3d sensor(x[2 * i], y[2 * i], -row.v[2]);
    const Eigen::Vector3d beam(x[2 * i + 1], y[2 * i + 1], -row.v[5]);
    const double distance = (beam - sensor).norm();
    if (!(distance <= options.max_distance))
      throw Error(name, row.line, "beam lies " + human_number(distance) + " m from its sensor (more than " +
                                      human_number(options.max_distance) + " m)");
    if (pings.empty() || pings.back().id != row.ping || pings.back().origin != sensor) {
      SonarPing ping;
      ping.id = row.ping;
      ping.time = row.time;
      ping.origin = sensor;
      pings.push_back(std::move(ping));
    }
    pings.back().soundings.push_back(beam);
  }
  r.beams = rows.size();
  r.pings = pings.size();
  if (report) *report = r;
  return pings;
}

}  // namespace auvsurvey::sim
