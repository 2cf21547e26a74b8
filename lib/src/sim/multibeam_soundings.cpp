#include "auvsurvey/sim/multibeam_soundings.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <fstream>
#include <functional>
#include <string>
#include <string_view>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/core/parallel.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/io/gsf.hpp"
#include "auvsurvey/sim/mblist_soundings.hpp"

namespace auvsurvey::sim {

namespace {

void write_sounding_rows(io::CsvWriter& csv, const std::vector<SonarPing>& pings) {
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

}  // namespace

void write_soundings(std::ostream& out, const std::vector<SonarPing>& pings) {
  io::CsvWriter csv(out, kSoundingColumns);
  write_sounding_rows(csv, pings);
}

void write_soundings_file(const std::string& target, const std::vector<SonarPing>& pings) {
  SoundingsWriter writer(target);
  writer.write(pings);
  writer.commit();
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
    // Past 1e9 m (any planet) no map frame keeps the map's resolution.
    if (!(sensor.cwiseAbs().maxCoeff() <= 1e9) || !(point.cwiseAbs().maxCoeff() <= 1e9))
      throw Error(table.name(), table.line_of(r), "a coordinate is larger than 1e9 m");
    const double distance = (point - sensor).norm();
    if (!(distance <= max_distance))
      throw Error(table.name(), table.line_of(r),
                  "sounding lies " + human_number(distance) + " m from its sensor (more than " +
                      human_number(max_distance) + " m)");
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

namespace {

constexpr double kDeg = M_PI / 180.0;
// Voxels the footprints of one ping may touch before the resolution is
// called absurd for the footprint (a 601-beam ping at 10 m and 0.1 m
// touches about 15 000).
constexpr double kMaxFootprintVoxelsPerPing = 2e7;
// Beams flatter than this are footprinted as at this angle (the level-floor
// ellipse grows without bound toward the horizontal).
constexpr double kMaxFootprintAngle = 80.0 * kDeg;

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<long>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace

Footprint parse_footprint(const std::string& text) {
  if (text == "cone") return Footprint::cone;
  if (text == "axis") return Footprint::axis;
  throw UsageError("unknown footprint '" + text + "' (cone or axis)");
}

FootprintAcross parse_footprint_across(const std::string& text) {
  if (text == "cone") return FootprintAcross::cone;
  if (text == "neighbours") return FootprintAcross::neighbours;
  throw UsageError("unknown footprint-across '" + text + "' (cone or neighbours)");
}

void FootprintOptions::validate() const {
  if (!(beam_width_deg > 0.0 && beam_width_deg < 90.0)) throw UsageError("beam width must be between 0 and 90 degrees");
}

std::vector<Eigen::Vector3d> footprint_voxels(const map::OccupancyMap& map, const SonarPing& ping,
                                              const FootprintOptions& footprint) {
  const double res = map.resolution();
  const Eigen::Vector3d o = map.frame().origin;
  const double t = std::tan(0.5 * footprint.beam_width_deg * kDeg);
  // The across-track axis: the horizontal line through the ping's fan (first
  // to last sounding); a single beam gets a circle.
  Eigen::Vector2d across(1.0, 0.0);
  bool has_axis = false;
  if (ping.soundings.size() >= 2) {
    const Eigen::Vector2d d = (ping.soundings.back() - ping.soundings.front()).head<2>();
    if (d.norm() > 1e-9) {
      across = d.normalized();
      has_axis = true;
    }
  }
  const Eigen::Vector2d along(-across.y(), across.x());
  double estimate = 0.0;
  for (const auto& s : ping.soundings) {
    const double range = (s - ping.origin).norm(), a = range * t;
    estimate += (2.0 * a / res + 1.0) * (2.0 * a / std::cos(kMaxFootprintAngle) / res + 1.0);
  }
  if (estimate > kMaxFootprintVoxelsPerPing)
    throw UsageError("the beams' footprints would cover about " + std::to_string(static_cast<long long>(estimate)) +
                     " voxels a ping at " + human_number(res) +
                     " m; use a coarser resolution or the axis footprint");

  // Voxel indices in the local frame, packed 21 bits each, for one sort.
  constexpr long long kBias = 1LL << 20;
  auto pack = [](long long i, long long j, long long k) {
    return static_cast<std::uint64_t>(((i + kBias) << 42) | ((j + kBias) << 21) | (k + kBias));
  };
  std::vector<std::uint64_t> keys;
  const std::size_t n = ping.soundings.size();
  for (std::size_t q = 0; q < n; ++q) {
    const Eigen::Vector3d& s = ping.soundings[q];
    const Eigen::Vector3d d = s - ping.origin;
    const double range = d.norm();
    const double cos_theta = std::max(std::cos(kMaxFootprintAngle), range > 0.0 ? std::abs(d.z()) / range : 1.0);
    const double a = range * t;
    double b = has_axis ? a / cos_theta : a;
    if (has_axis && footprint.across == FootprintAcross::neighbours) {
      // Across the track the fan's own beams tile the footprint: reach
      // halfway to the farther neighbour, at least half a voxel.
      double gap = 0.0;
      if (q > 0) gap = std::max(gap, (s - ping.soundings[q - 1]).head<2>().norm());
      if (q + 1 < n) gap = std::max(gap, (s - ping.soundings[q + 1]).head<2>().norm());
      b = std::min(b, std::max(0.5 * res, 0.5 * gap));
    }
    const Eigen::Vector3d local = s - o;
    const long long k = static_cast<long long>(std::floor(local.z() / res));
    const double reach = std::max(a, b);
    const long long i0 = static_cast<long long>(std::floor((local.x() - reach) / res)),
                    i1 = static_cast<long long>(std::floor((local.x() + reach) / res));
    const long long j0 = static_cast<long long>(std::floor((local.y() - reach) / res)),
                    j1 = static_cast<long long>(std::floor((local.y() + reach) / res));
    // The sounding's own voxel always, then the columns whose centres lie in the ellipse.
    keys.push_back(pack(static_cast<long long>(std::floor(local.x() / res)),
                        static_cast<long long>(std::floor(local.y() / res)), k));
    for (long long j = j0; j <= j1; ++j)
      for (long long i = i0; i <= i1; ++i) {
        const Eigen::Vector2d c((static_cast<double>(i) + 0.5) * res - local.x(),
                                (static_cast<double>(j) + 0.5) * res - local.y());
        const double u = c.dot(along) / a, v = c.dot(across) / b;
        if (u * u + v * v <= 1.0) keys.push_back(pack(i, j, k));
      }
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  std::vector<Eigen::Vector3d> points;
  points.reserve(keys.size());
  const std::uint64_t mask = (1ULL << 21) - 1;
  for (std::uint64_t key : keys) {
    const auto i = static_cast<long long>(key >> 42) - kBias, j = static_cast<long long>((key >> 21) & mask) - kBias,
               k = static_cast<long long>(key & mask) - kBias;
    const Eigen::Vector3d p =
        o + Eigen::Vector3d(static_cast<double>(i) + 0.5, static_cast<double>(j) + 0.5, static_cast<double>(k) + 0.5) *
                res;
    // Footprints reaching past the addressable cube lose those voxels, not the ping.
    if (map.addressable(p)) points.push_back(p);
  }
  return points;
}

SoundingInsertReport insert_pings(std::optional<map::OccupancyMap>& map, const std::vector<SonarPing>& pings,
                                  const map::SensorModel& model, const map::NewMapOptions& new_map,
                                  const ProgressFn& progress) {
  return insert_pings(map, pings, model, new_map, FootprintOptions{}, progress);
}

namespace {

// The ping loop of insert_pings, for one map or a map set: `frame_map` gives
// the frame the footprints are computed in (null: no ping has soundings),
// `insert` takes each ping's scan.
using InsertFn = std::function<void(const std::vector<Eigen::Vector3d>&, const Eigen::Vector3d&)>;
// What the report needs of every ping, across the pieces of a file read in
// pieces: the medians are taken at the end.
struct PingTally {
  SoundingInsertReport report;
  std::vector<double> spacings, footprints;
  bool has_previous = false;
  Eigen::Vector3d previous = Eigen::Vector3d::Zero();  // the last ping with soundings
};
void insert_ping_scans(const map::OccupancyMap* frame_map, const std::vector<SonarPing>& pings,
                       const FootprintOptions& footprint, const InsertFn& insert, const ProgressFn& progress,
                       PingTally& tally) {
  SoundingInsertReport& report = tally.report;
  const double t = std::tan(0.5 * footprint.beam_width_deg * kDeg);
  // A ping's footprint depends on the map's frame only, not on what earlier
  // pings inserted, so a chunk of pings gets its footprints in parallel; the
  // insertion stays in ping order, and a ping whose footprint failed throws
  // when its turn comes, as it would in a serial loop.
  constexpr std::size_t kChunk = 64;
  std::vector<std::vector<Eigen::Vector3d>> chunk_voxels(kChunk);
  std::vector<std::exception_ptr> chunk_failed(kChunk);
  for (std::size_t i = 0; i < pings.size(); ++i) {
    const SonarPing& ping = pings[i];
    if (i % 16 == 0) report_progress(progress, "inserting pings", i, pings.size());
    if (footprint.model == Footprint::cone && frame_map && i % kChunk == 0)
      parallel_for(std::min(kChunk, pings.size() - i), [&](std::size_t k) {
        chunk_voxels[k].clear();
        chunk_failed[k] = nullptr;
        try {
          if (!pings[i + k].soundings.empty()) chunk_voxels[k] = footprint_voxels(*frame_map, pings[i + k], footprint);
        } catch (...) {
          chunk_failed[k] = std::current_exception();
        }
      });
    if (ping.soundings.empty()) continue;
    if (footprint.model == Footprint::cone) {
      if (chunk_failed[i % kChunk]) std::rethrow_exception(chunk_failed[i % kChunk]);
      const std::vector<Eigen::Vector3d>& voxels = chunk_voxels[i % kChunk];
      insert(voxels, ping.origin);
      report.footprint_voxels += voxels.size();
    } else {
      insert(ping.soundings, ping.origin);
      report.footprint_voxels += ping.soundings.size();
    }
    double nadir_range = 0.0, steepest = -1.0;
    for (const auto& p : ping.soundings) {
      const Eigen::Vector3d d = p - ping.origin;
      const double r = d.norm(), c = r > 0.0 ? std::abs(d.z()) / r : 0.0;
      if (c > steepest) {
        steepest = c;
        nadir_range = r;
      }
    }
    tally.footprints.push_back(2.0 * nadir_range * t);
    if (tally.has_previous) tally.spacings.push_back((ping.origin - tally.previous).head<2>().norm());
    tally.previous = ping.origin;
    tally.has_previous = true;
    for (const auto& p : ping.soundings) {
      report.min = report.soundings == 0 ? p : report.min.cwiseMin(p);
      report.max = report.soundings == 0 ? p : report.max.cwiseMax(p);
      ++report.soundings;
    }
    ++report.pings;
  }
  report_progress(progress, "inserting pings", pings.size(), pings.size());
}

SoundingInsertReport finish_tally(PingTally& tally) {
  tally.report.ping_spacing_m = median(tally.spacings);
  tally.report.footprint_m = median(tally.footprints);
  return tally.report;
}

// OctoMap reads only a negative max range as "no limit" (0 would cut every
// ray at the sensor); SensorModel documents <= 0 as no limit.
map::SensorModel scan_model_of(const map::SensorModel& model) {
  map::SensorModel scan_model = model;
  if (scan_model.max_range <= 0.0) scan_model.max_range = -1.0;
  return scan_model;
}

// The frame of a new map: from the first ping with soundings unless given.
map::MapFrame new_frame(const std::vector<SonarPing>& pings, const map::NewMapOptions& new_map) {
  map::MapFrame frame;
  frame.crs = new_map.crs;
  const auto first = std::find_if(pings.begin(), pings.end(), [](const SonarPing& p) { return !p.soundings.empty(); });
  if (new_map.frame_origin)
    frame.origin = *new_map.frame_origin;
  else if (first != pings.end())
    frame.origin = map::choose_frame_origin(first->soundings, first->origin, new_map.resolution);
  return frame;
}

// A new map set in `dir`, its frame as new_frame gives a new map's.
map::MapSet create_set(const std::string& dir, const std::vector<SonarPing>& pings, const map::NewMapOptions& new_map,
                       double tile_edge, double margin, bool join) {
  map::MapSetIndex index;
  index.resolution = new_map.resolution;
  index.tile_edge = tile_edge;
  index.margin = margin;
  index.frame = new_frame(pings, new_map);
  return join ? map::MapSet::join(dir, index) : map::MapSet::create(dir, index);
}

}  // namespace

SoundingInsertReport insert_pings(std::optional<map::OccupancyMap>& map, const std::vector<SonarPing>& pings,
                                  const map::SensorModel& model, const map::NewMapOptions& new_map,
                                  const FootprintOptions& footprint, const ProgressFn& progress) {
  model.validate();
  footprint.validate();
  const map::SensorModel scan_model = scan_model_of(model);
  if (!map) map.emplace(new_map.resolution, new_frame(pings, new_map));
  PingTally tally;
  insert_ping_scans(&*map, pings, footprint,
                    [&](const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& origin) {
                      map->insert_scan(points, origin, scan_model);
                    },
                    progress, tally);
  return finish_tally(tally);
}

SoundingInsertReport insert_pings_tiled(std::optional<map::MapSet>& set, const std::string& dir,
                                        const std::vector<SonarPing>& pings, const map::SensorModel& model,
                                        const map::NewMapOptions& new_map, double tile_edge, double margin,
                                        const FootprintOptions& footprint, const ProgressFn& progress,
                                        std::optional<int> tile_row) {
  model.validate();
  footprint.validate();
  const map::SensorModel scan_model = scan_model_of(model);
  const bool update = set.has_value();
  if (!set) {
    set = create_set(dir, pings, new_map, tile_edge, margin, tile_row.has_value());
  }
  const map::OccupancyMap frame_map = set->empty_map();
  map::TiledInserter inserter(*set, update, tile_row);
  PingTally tally;
  insert_ping_scans(
      &frame_map, pings, footprint,
      [&](const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& origin) {
        inserter.add(map::Scan{origin, points, {}, scan_model, 0.0}, "ping");
      },
      progress, tally);
  SoundingInsertReport report = finish_tally(tally);
  report.tiles_written = inserter.finish(progress).tiles_written;
  return report;
}

bool is_soundings_table_file(const std::string& path) {
  if (path == "-") return false;
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::string head(1 << 16, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  return !head.empty() && !io::looks_like_gsf(head) && !looks_like_mblist(head);
}

void for_each_soundings_piece(const std::string& path, double max_distance, std::size_t piece_bytes,
                              const std::function<void(std::vector<SonarPing>&&)>& each) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, "cannot open the soundings table");
  std::string header;
  if (!std::getline(in, header)) throw Error(path, "soundings table has no rows");
  // The ping_id column, to cut pieces only where a new ping starts.
  std::size_t c_ping = 0;
  {
    const io::CsvTable probe = io::CsvTable::parse(header + "\n", path);
    c_ping = probe.column("ping_id");
  }
  auto ping_field = [&](const std::string& line) {
    std::size_t at = 0;
    for (std::size_t c = 0; c < c_ping && at != std::string::npos; ++c) {
      at = line.find(',', at);
      if (at != std::string::npos) ++at;
    }
    if (at == std::string::npos) return std::string();
    std::string field = line.substr(at, line.find(',', at) - at);
    if (!field.empty() && field.back() == '\r') field.pop_back();
    return field;
  };
  long first_line = 2;  // the file line of the piece's first row
  std::size_t rows = 0;
  // The piece's buffer is kept from one piece to the next: a new one each
  // time would fault in its pages again (most of a row job's time, which
  // parses the whole table).
  std::string piece, line, carried;
  piece.reserve(piece_bytes + (std::size_t{1} << 16));
  bool have_carried = false;
  while (true) {
    piece.assign(header);
    piece += '\n';
    long lines = 0;
    if (have_carried) {
      piece += carried;
      piece += '\n';
      ++lines;
      have_carried = false;
    }
    bool more = true;
    // At least one row a piece, however small the pieces asked for.
    while ((lines == 0 || piece.size() < piece_bytes) && (more = static_cast<bool>(std::getline(in, line)))) {
      piece += line;
      piece += '\n';
      ++lines;
    }
    // Up to the end of the last ping: a ping is never split between pieces.
    if (more && lines > 0) {
      const std::string_view rows_text(piece.data(), piece.size() - 1);
      const std::string id = ping_field(std::string(rows_text.substr(rows_text.rfind('\n') + 1)));
      while ((more = static_cast<bool>(std::getline(in, line)))) {
        if (ping_field(line) != id) {
          carried = line;
          have_carried = true;
          break;
        }
        piece += line;
        piece += '\n';
        ++lines;
      }
    }
    if (lines > 0) {
      std::vector<SonarPing> pings;
      try {
        pings = read_soundings(io::CsvTable::parse(piece, path), max_distance);
      } catch (const Error& e) {
        // The piece's lines are the file's, past its first.
        if (e.line() > 1) throw Error(e.file(), e.line() + first_line - 2, e.message());
        throw;
      }
      rows += static_cast<std::size_t>(lines);
      first_line += lines;
      each(std::move(pings));
    }
    if (!more && !have_carried) break;
  }
  if (rows == 0) throw Error(path, "soundings table has no rows");
}

SoundingInsertReport insert_ping_pieces_tiled(
    std::optional<map::MapSet>& set, const std::string& dir,
    const std::function<void(const std::function<void(std::vector<SonarPing>&&)>&)>& produce,
    const map::SensorModel& model, const map::NewMapOptions& new_map, double tile_edge, double margin,
    const FootprintOptions& footprint, const ProgressFn& progress, std::optional<int> tile_row) {
  model.validate();
  footprint.validate();
  const map::SensorModel scan_model = scan_model_of(model);
  const bool update = set.has_value();
  std::optional<map::OccupancyMap> frame_map;
  std::unique_ptr<map::TiledInserter> inserter;
  PingTally tally;
  auto start = [&](const std::vector<SonarPing>& pings) {
    if (!set) set = create_set(dir, pings, new_map, tile_edge, margin, tile_row.has_value());
    if (!inserter) {
      frame_map.emplace(set->empty_map());
      inserter = std::make_unique<map::TiledInserter>(*set, update, tile_row);
    }
  };
  produce([&](std::vector<SonarPing>&& pings) {
    if (!set) {
      // A new set's frame from the first ping with soundings, as one map's.
      const auto first = std::find_if(pings.begin(), pings.end(), [](const SonarPing& p) { return !p.soundings.empty(); });
      if (first == pings.end() && !new_map.frame_origin) return;
    }
    start(pings);
    insert_ping_scans(
        &*frame_map, pings, footprint,
        [&](const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& origin) {
          inserter->add(map::Scan{origin, points, {}, scan_model, 0.0}, "ping");
        },
        progress, tally);
  });
  // A row's job writes the index even where no ping reaches its row.
  if (tile_row && !inserter && (set || new_map.frame_origin)) start({});
  SoundingInsertReport report = finish_tally(tally);
  if (inserter) report.tiles_written = inserter->finish(progress).tiles_written;
  return report;
}

SoundingInsertReport insert_soundings_file_tiled(std::optional<map::MapSet>& set, const std::string& dir,
                                                 const std::string& path, double max_distance,
                                                 const map::SensorModel& model, const map::NewMapOptions& new_map,
                                                 double tile_edge, double margin, const FootprintOptions& footprint,
                                                 const ProgressFn& progress, std::size_t piece_bytes,
                                                 std::optional<int> tile_row) {
  return insert_ping_pieces_tiled(
      set, dir,
      [&](const std::function<void(std::vector<SonarPing>&&)>& each) {
        for_each_soundings_piece(path, max_distance, piece_bytes, each);
      },
      model, new_map, tile_edge, margin, footprint, progress, tile_row);
}

StreamedPassReport simulate_pass_into_map_set(std::optional<map::MapSet>& set, const std::string& dir,
                                              const terrain::Terrain& terrain, const std::string& mesh_path,
                                              const std::vector<TrackPoint>& track, const MultibeamOptions& beams,
                                              const TiledRaycasterOptions& chunks,
                                              const std::string& soundings_out, const map::SensorModel& model,
                                              const map::NewMapOptions& new_map, double tile_edge, double margin,
                                              const FootprintOptions& footprint, const ProgressFn& progress,
                                              std::size_t piece_pings, std::optional<int> tile_row) {
  if (tile_row && !soundings_out.empty())
    throw UsageError("--soundings-out needs the whole pass; a job of one tile row simulates only the pings that reach it");
  const TiledRaycaster caster(mesh_path, chunks);
  const GroundHeights ground = [&](const std::vector<Eigen::Vector2d>& points) {
    return terrain::dem_heights_at(mesh_path, points);
  };
  StreamedPassReport report;
  PingFilter keep;
  map::NewMapOptions frame_options = new_map;
  if (tile_row) {
    // The sequential run's frame: from the first ping with soundings.
    const std::optional<SonarPing> first = first_ping_with_soundings(terrain, ground, caster, track, beams);
    report.any_soundings = first.has_value();
    if (!first) return report;
    if (!set && !frame_options.frame_origin) frame_options.frame_origin = new_frame({*first}, new_map).origin;
    // The row's band of y, widened by the footprint and two voxels (the
    // inserter routes a ray to the tiles of its voxels' box, a voxel wider).
    const map::MapSetIndex& index = set ? set->index() : map::MapSetIndex{};
    const double edge = set ? index.tile_edge : tile_edge, res = set ? index.resolution : new_map.resolution;
    const double y0 = (set ? index.frame.origin : *frame_options.frame_origin).y();
    const double lo = y0 + static_cast<double>(*tile_row) * edge, hi = lo + edge;
    const double t = std::tan(0.5 * footprint.beam_width_deg * kDeg);
    const double spread = footprint.model == Footprint::cone ? t / std::cos(kMaxFootprintAngle) : 0.0;
    Eigen::Vector3d mesh_lo, mesh_hi;
    caster.bounds(mesh_lo, mesh_hi);
    keep = [=](const SonarPing& pose, double yaw) {
      const PingReach reach = ping_reach(pose, yaw, beams, mesh_lo.z());
      const double wide = reach.range * spread + 2.0 * res;
      return reach.max.y() + wide >= lo && reach.min.y() - wide <= hi;
    };
  }
  std::optional<SoundingsWriter> writer;
  if (!soundings_out.empty()) writer.emplace(soundings_out);
  report.inserted = insert_ping_pieces_tiled(
      set, dir,
      [&](const std::function<void(std::vector<SonarPing>&&)>& each) {
        report.simulated = simulate_multibeam_pieces(
            terrain, ground, caster, track, beams, piece_pings,
            [&](std::vector<SonarPing>&& piece) {
              if (writer) writer->write(piece);
              each(std::move(piece));
            },
            progress, keep);
      },
      model, frame_options, tile_edge, margin, footprint, progress, tile_row);
  if (!tile_row) report.any_soundings = report.inserted.soundings > 0;
  if (writer) writer->commit();
  report.faces = caster.face_count();
  report.chunks = caster.chunk_count();
  report.chunk_builds = caster.chunks_built();
  report.chunk_edge = caster.chunk_edge();
  return report;
}

SoundingsWriter::SoundingsWriter(const std::string& target)
    : output_(std::make_unique<io::AtomicOutput>(target)),
      csv_(std::make_unique<io::CsvWriter>(output_->stream(), kSoundingColumns)) {}

SoundingsWriter::~SoundingsWriter() = default;

void SoundingsWriter::write(const std::vector<SonarPing>& pings) { write_sounding_rows(*csv_, pings); }

void SoundingsWriter::commit() { output_->commit(); }

}  // namespace auvsurvey::sim
