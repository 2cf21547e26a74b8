#include "auvsurvey/survey/checkpoint.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/io/file.hpp"
#include "auvsurvey/io/path.hpp"
#include "binary.hpp"

namespace auvsurvey::survey {

namespace fs = std::filesystem;
using detail::ByteReader;
using detail::Bytes;

namespace {

constexpr const char* kMagic = "auvsurvey-checkpoint 1\n";
constexpr const char* kStateFile = "checkpoint";
// A checkpoint holds a map, the score's tiles and the log: bounded as the
// tools bound a map they read, so a wrong file is refused, not read forever.
constexpr std::uint64_t kMaxBytes = std::uint64_t{16} << 30;

std::string numbered(const char* stem, std::size_t index, const char* ext) {
  char name[64];
  std::snprintf(name, sizeof name, "%s-%06zu.%s", stem, index, ext);
  return name;
}

std::string join(const std::string& folder, const std::string& name) { return (fs::path(folder) / name).string(); }

void put_mesh(Bytes& out, const io::TriangleMesh& mesh) {
  out.put(static_cast<std::uint64_t>(mesh.vertices.size()));
  for (const auto& v : mesh.vertices) out.put(v);
  out.put(static_cast<std::uint64_t>(mesh.faces.size()));
  for (const auto& f : mesh.faces) out.put(f);
}

io::TriangleMesh get_mesh(ByteReader& in) {
  io::TriangleMesh mesh;
  mesh.vertices.resize(in.count(3 * sizeof(double)));
  for (auto& v : mesh.vertices) {
    in.get(v);
    if (!v.allFinite()) throw Error(in.what() + ": a vertex of the last reconstruction is not finite");
  }
  mesh.faces.resize(in.count(3 * sizeof(int)));
  for (auto& f : mesh.faces) {
    in.get(f);
    for (int c = 0; c < 3; ++c)
      if (f[c] < 0 || static_cast<std::size_t>(f[c]) >= mesh.vertices.size())
        throw Error(in.what() + ": a face of the last reconstruction names a vertex it lacks");
  }
  return mesh;
}

// One of the files beside the state: its name, size and checksum.
struct Part {
  std::string name;
  std::uint64_t size = 0, sum = 0;
};

void put_part(Bytes& out, const Part& p) {
  out.put_string(p.name);
  out.put(p.size);
  out.put(p.sum);
}

Part get_part(ByteReader& in) {
  Part p;
  p.name = in.get_string();
  p.size = in.get<std::uint64_t>();
  p.sum = in.get<std::uint64_t>();
  // A bare name inside the folder: nothing the state names lies elsewhere.
  if (p.name.empty() || p.name.find('/') != std::string::npos || p.name[0] == '.')
    throw Error(in.what() + ": names a file outside its folder");
  return p;
}

Part part_of(const std::string& folder, const std::string& name) {
  const std::string bytes = io::read_regular_file(join(folder, name), kMaxBytes);
  return {name, bytes.size(), detail::fingerprint(bytes)};
}

// The bytes of a part, checked against what the state says of them.
std::string read_part(const std::string& folder, const Part& p) {
  const std::string path = join(folder, p.name);
  if (!fs::exists(path)) throw Error(path, "missing: the checkpoint names it");
  std::string bytes = io::read_regular_file(path, kMaxBytes);
  if (bytes.size() != p.size || detail::fingerprint(bytes) != p.sum)
    throw Error(path, "damaged: its size or checksum is not the checkpoint's");
  return bytes;
}

void put_state(Bytes& out, const SurveyState& s) {
  for (double v : {s.path_m, s.next_frame_m, s.next_score_m, s.next_snapshot_m, s.next_checkpoint_m}) out.put(v);
  for (std::size_t v : {s.frames, s.failed_frames, s.rows, s.snapshots}) out.put(static_cast<std::uint64_t>(v));
  out.put(static_cast<std::uint8_t>(s.scored_now));
  out.put(s.vehicle.position);
  out.put(s.vehicle.yaw);
  out.put(s.transit_m);
  out.put(s.first_observed_m2);
  out.put_string(std::string(s.seen.begin(), s.seen.end()));
  const StageTimes& t = s.times;
  for (double v : {t.sonar_s, t.plan_s, t.sense_s, t.insert_s, t.score_s, s.wall_s}) out.put(v);
  out.put_string(s.progress_text);
  out.put_string(s.planner);
  out.put_string(s.scorer);
}

SurveyState get_state(ByteReader& in) {
  SurveyState s;
  for (double* v : {&s.path_m, &s.next_frame_m, &s.next_score_m, &s.next_snapshot_m, &s.next_checkpoint_m}) {
    *v = in.get<double>();
    if (!(*v >= 0.0) || !std::isfinite(*v)) throw Error(in.what() + ": a path length is negative or not finite");
  }
  for (std::size_t* v : {&s.frames, &s.failed_frames, &s.rows, &s.snapshots})
    *v = static_cast<std::size_t>(in.get<std::uint64_t>());
  const auto scored = in.get<std::uint8_t>();
  if (scored > 1) throw Error(in.what() + ": not a checkpoint of this version");
  s.scored_now = scored != 0;
  in.get(s.vehicle.position);
  s.vehicle.yaw = in.get<double>();
  s.transit_m = in.get<double>();
  s.first_observed_m2 = in.get<double>();
  if (!s.vehicle.position.allFinite() || !std::isfinite(s.vehicle.yaw) || !std::isfinite(s.transit_m) ||
      !std::isfinite(s.first_observed_m2))
    throw Error(in.what() + ": the vehicle's pose or the log's sums are not finite");
  const std::string seen = in.get_string();
  s.seen.assign(seen.begin(), seen.end());
  StageTimes& t = s.times;
  for (double* v : {&t.sonar_s, &t.plan_s, &t.sense_s, &t.insert_s, &t.score_s, &s.wall_s}) *v = in.get<double>();
  s.progress_text = in.get_string();
  s.planner = in.get_string();
  s.scorer = in.get_string();
  return s;
}

// Files a checkpoint of another index left, or a write killed half way.
bool stale(const std::string& name, std::size_t index) {
  if (name.find(".tmp.") != std::string::npos && name[0] == '.') {
    const std::string base = name.substr(1);
    return base.rfind("map-", 0) == 0 || base.rfind("path-", 0) == 0 || base.rfind(kStateFile, 0) == 0;
  }
  for (const char* stem : {"map-", "path-"})
    if (name.rfind(stem, 0) == 0)
      return name != numbered("map", index, "ot") && name != numbered("map", index, "frame") &&
             name != numbered("path", index, "csv");
  return false;
}

Checkpoint parse_state(const std::string& file, const std::string& name, Part& map_part, Part& path_part,
                       std::uint64_t& waypoints) {
  const std::string magic = kMagic;
  if (file.compare(0, magic.size(), magic) != 0)
    throw Error(name, "not a survey checkpoint of this version (no '" + magic.substr(0, magic.size() - 1) + "' line)");
  if (file.size() < magic.size() + 8) throw Error(name, "truncated");
  const std::string bytes = file.substr(0, file.size() - 8);
  std::uint64_t stored;
  std::memcpy(&stored, file.data() + bytes.size(), sizeof stored);
  if (detail::fingerprint(bytes) != stored) throw Error(name, "damaged (its checksum does not match its content)");
  ByteReader in(bytes, magic.size(), name);
  Checkpoint c;
  c.index = static_cast<std::size_t>(in.get<std::uint64_t>());
  c.version = in.get_string();
  c.directory = in.get_string();
  c.arguments.resize(in.count(8));
  for (auto& a : c.arguments) a = in.get_string();
  c.terrain = in.get<std::uint64_t>();
  map_part = get_part(in);
  path_part = get_part(in);
  waypoints = in.get<std::uint64_t>();
  c.log = in.get_string();
  c.mesh = get_mesh(in);
  c.state = get_state(in);
  if (!in.done()) throw Error(name, "bytes after the checkpoint's end");
  return c;
}

Checkpoint read_state(const std::string& folder, Part& map_part, Part& path_part, std::uint64_t& waypoints) {
  const std::string name = join(folder, kStateFile);
  if (!fs::exists(name)) throw Error(folder, "holds no checkpoint (no " + std::string(kStateFile) + " file)");
  return parse_state(io::read_regular_file(name, kMaxBytes), name, map_part, path_part, waypoints);
}

}  // namespace

void write_checkpoint(const std::string& folder, Checkpoint c, const map::OccupancyMap& map,
                      const Path& path) {
  fs::create_directories(folder);
  // The run's outputs wait for its end (io::CommitGroup); a checkpoint must
  // be in place the moment it is written.
  const io::CommitNow now;
  const std::string map_name = numbered("map", c.index, "ot"), path_name = numbered("path", c.index, "csv");
  map.write(join(folder, map_name));
  const Part map_part = part_of(folder, map_name);
  std::ostringstream table;
  io::write_path(table, path);
  io::write_file_atomically(join(folder, path_name), table.str());
  const Part path_part{path_name, table.str().size(), detail::fingerprint(table.str())};

  Bytes out;
  out.text() = kMagic;
  out.put(static_cast<std::uint64_t>(c.index));
  out.put_string(c.version);
  out.put_string(c.directory);
  out.put(static_cast<std::uint64_t>(c.arguments.size()));
  for (const auto& a : c.arguments) out.put_string(a);
  out.put(c.terrain);
  put_part(out, map_part);
  put_part(out, path_part);
  out.put(static_cast<std::uint64_t>(path.size()));
  out.put_string(c.log);
  put_mesh(out, c.mesh);
  put_state(out, c.state);
  out.put(detail::fingerprint(out.text()));
  io::write_file_atomically(join(folder, kStateFile), out.text());

  // Only now is the old checkpoint's map and path no longer needed.
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    const std::string name = entry.path().filename().string();
    if (stale(name, c.index)) fs::remove(entry.path(), ec);
  }
}

bool has_checkpoint(const std::string& folder) {
  std::error_code ec;
  return fs::exists(join(folder, kStateFile), ec);
}

StoredCheckpoint read_checkpoint(const std::string& folder) {
  StoredCheckpoint s;
  Part map_part, path_part;
  std::uint64_t waypoints = 0;
  s.checkpoint = read_state(folder, map_part, path_part, waypoints);
  s.map = map::read_map_bytes(read_part(folder, map_part), join(folder, map_part.name));
  const std::string table = read_part(folder, path_part);
  if (waypoints > 0) s.path = io::read_path(io::CsvTable::parse(table, join(folder, path_part.name)));
  if (s.path.size() != waypoints)
    throw Error(join(folder, path_part.name), "holds " + std::to_string(s.path.size()) + " waypoints, the checkpoint " +
                                                  std::to_string(waypoints));
  return s;
}

Checkpoint read_checkpoint_options(const std::string& folder) {
  Part map_part, path_part;
  std::uint64_t waypoints = 0;
  return read_state(folder, map_part, path_part, waypoints);
}

CheckpointLock::CheckpointLock(const std::string& folder) {
  fs::create_directories(folder);
  const std::string name = join(folder, ".lock");
  fd_ = ::open(name.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd_ < 0) throw Error(name, std::string("cannot open the checkpoint's lock: ") + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    if (e == EWOULDBLOCK) throw Error(folder, "another run holds this checkpoint folder (its .lock)");
    throw Error(name, std::string("cannot lock: ") + std::strerror(e));
  }
}

CheckpointLock::~CheckpointLock() {
  if (fd_ >= 0) ::close(fd_);
}

std::uint64_t terrain_fingerprint(const terrain::Terrain& terrain) {
  detail::Fingerprint f;
  const auto& m = terrain.mesh;
  f.add_points(m.vertices);
  f.add(m.faces.size());
  if (!m.faces.empty()) f.bytes(m.faces.data(), m.faces.size() * sizeof(m.faces[0]));
  const auto& d = terrain.dem;
  for (double v : {d.x_min, d.y_max, d.dx, d.dy}) f.add(v);
  f.add(d.cols);
  f.add(d.rows);
  for (const auto& band : d.bands) {
    f.add(band.size());
    if (!band.empty()) f.bytes(band.data(), band.size() * sizeof(float));
  }
  return f.value();
}

namespace {

// -q, --quiet; -j N, -jN, --threads N, --threads=N; --resume DIR, --resume=DIR.
// Returns how many tokens the option at `i` spans (0: another option), and
// whether it is one that stays this call's own (not the run's).
std::size_t own_option(const std::vector<std::string>& a, std::size_t i, bool& resume) {
  const std::string& t = a[i];
  resume = false;
  if (t == "-q" || t == "--quiet") return 1;
  if ((t == "-j" || t == "--threads") && i + 1 < a.size()) return 2;
  if ((t.rfind("-j", 0) == 0 && t.size() > 2) || t.rfind("--threads=", 0) == 0) return 1;
  if (t == "--resume" && i + 1 < a.size()) return resume = true, 2;
  if (t.rfind("--resume=", 0) == 0) return resume = true, 1;
  return 0;
}

}  // namespace

std::vector<std::string> stored_arguments(const std::vector<std::string>& arguments) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < arguments.size();) {
    bool resume = false;
    const std::size_t n = own_option(arguments, i, resume);
    if (n == 0) out.push_back(arguments[i++]);
    i += n;
  }
  return out;
}

std::optional<std::string> resume_folder(const std::vector<std::string>& arguments) {
  for (std::size_t i = 0; i < arguments.size(); ++i) {
    if (arguments[i] == "--") break;
    bool resume = false;
    const std::size_t n = own_option(arguments, i, resume);
    if (resume) return n == 2 ? arguments[i + 1] : arguments[i].substr(std::string("--resume=").size());
    if (n > 1) ++i;
  }
  return std::nullopt;
}

std::vector<std::string> resume_arguments(const std::vector<std::string>& given, const std::vector<std::string>& stored) {
  std::vector<std::string> own, rest;
  std::string folder;
  for (std::size_t i = 0; i < given.size();) {
    bool resume = false;
    const std::size_t n = own_option(given, i, resume);
    if (n == 0) {
      rest.push_back(given[i++]);
      continue;
    }
    if (resume)
      folder = n == 2 ? given[i + 1] : given[i].substr(std::string("--resume=").size());
    else
      own.insert(own.end(), given.begin() + static_cast<std::ptrdiff_t>(i),
                 given.begin() + static_cast<std::ptrdiff_t>(i + n));
    i += n;
  }
  const std::vector<std::string> run = stored_arguments(stored);
  if (!rest.empty() && rest != run) {
    std::size_t k = 0;
    while (k < rest.size() && k < run.size() && rest[k] == run[k]) ++k;
    const std::string at = k < rest.size() ? "'" + rest[k] + "'" : "a missing '" + run[k] + "'";
    throw UsageError("--resume takes the run's options from its checkpoint; give none but -q and -j, or the run's "
                     "own unchanged (" + at + " differs from the checkpoint's)");
  }
  std::vector<std::string> out = run;
  out.insert(out.end(), own.begin(), own.end());
  out.push_back("--resume");
  out.push_back(folder);
  return out;
}

}  // namespace auvsurvey::survey
