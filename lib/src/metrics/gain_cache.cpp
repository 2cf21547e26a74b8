#include "auvsurvey/metrics/gain_cache.hpp"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/core/parallel.hpp"
#include "auvsurvey/core/pose.hpp"
#include "auvsurvey/io/cache_file.hpp"
#include "auvsurvey/io/file.hpp"

namespace auvsurvey::metrics {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
// The cache's framing is io/cache_file.hpp's: "# auvsurvey gain cache 2",
// the body, the checksum line. Version 1 had no checksum: such a cache, as
// any of another version, is recomputed and written anew.
constexpr int kVersion = 2;
// A cache of 2^22 cells and a large site's bricks is a few hundred MB.
constexpr std::uint64_t kMaxCacheBytes = std::uint64_t{1} << 31;

std::string exact(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// What a cached gain depends on besides the map, in the words of the file.
std::string options_line(const Lattice& l, const InfoGainOptions& o) {
  std::ostringstream s;
  s << "lattice " << exact(l.x_min) << ' ' << exact(l.y_min) << ' ' << exact(l.cell) << ' ' << l.nx << ' ' << l.ny
    << "\ncamera " << o.camera.width << ' ' << o.camera.height << ' ' << exact(o.camera.fx) << ' ' << exact(o.camera.fy)
    << ' ' << exact(o.camera.cx) << ' ' << exact(o.camera.cy) << "\nviews " << o.stride << ' ' << exact(o.max_range)
    << ' ' << exact(o.altitude) << ' ' << exact(o.surface_radius) << ' ' << exact(o.yaw) << ' '
    << gain_method_name(o.method);
  return s.str();
}

}  // namespace

GainCache::GainCache(const Lattice& lattice, const InfoGainOptions& options)
    : lattice_(lattice), options_(options), cells_(lattice.size()) {
  options_.validate();
  rays_ = view_rays(options_.camera, options_.stride);
  const Eigen::Matrix3d r = downward_camera_pose(Eigen::Vector3d::Zero(), options_.yaw).orientation.toRotationMatrix();
  for (const auto& ray : rays_) {
    const Eigen::Vector3d d = r * ray;
    for (int i = 0; i < 2; ++i) {
      // A ray that does not go down could reach anything in range.
      const double slope = d.z() < 0.0 ? d[i] / -d.z() : (d[i] < 0.0 ? -kInf : kInf);
      slope_lo_[i] = std::min(slope_lo_[i], slope);
      slope_hi_[i] = std::max(slope_hi_[i], slope);
    }
  }
}

void GainCache::invalidate(const map::Brick& brick, double lowest_z) {
  const double res = resolution_ > 0.0 ? resolution_ : 0.0;
  const double half = 0.5 * lattice_.cell;
  const double z_low = std::isnan(lowest_z) ? brick.min.z() : lowest_z;
  // A view at depth d below its camera covers offsets d * [slope_lo_, slope_hi_]
  // (the frustum's rectangle, in world axes); the margin is for the float
  // directions the walk uses.
  auto covers = [&](double camera, double drop, int axis, double lo, double hi) {
    const double margin = res + 1e-6 * drop;
    return hi >= camera + std::min(0.0, drop * slope_lo_[axis]) - margin &&
           lo <= camera + std::max(0.0, drop * slope_hi_[axis]) + margin;
  };
  // Cells whose camera could see the brick, or whose surface window meets it.
  const double window = options_.surface_radius + res;  // columns() snaps the window to the voxel lattice
  const double deepest = surfaces_ ? std::max(0.0, highest_ + options_.altitude - z_low) : kInf;
  double reach[2];
  for (int i = 0; i < 2; ++i)
    reach[i] = std::max(std::min(options_.max_range, deepest * std::max(-slope_lo_[i], slope_hi_[i]) + res), window) + half;
  auto index_range = [&](double lo, double hi, double origin, std::size_t n, std::size_t& first, std::size_t& last) {
    const double a = std::floor((lo - origin) / lattice_.cell), b = std::floor((hi - origin) / lattice_.cell);
    if (b < 0 || a >= static_cast<double>(n)) return false;
    first = static_cast<std::size_t>(std::max(0.0, a));
    last = static_cast<std::size_t>(std::min(static_cast<double>(n) - 1, b));
    return true;
  };
  std::size_t i0, i1, j0, j1;
  if (!index_range(brick.min.x() - reach[0], brick.max.x() + reach[0], lattice_.x_min, lattice_.nx, i0, i1)) return;
  if (!index_range(brick.min.y() - reach[1], brick.max.y() + reach[1], lattice_.y_min, lattice_.ny, j0, j1)) return;
  for (std::size_t j = j0; j <= j1; ++j)
    for (std::size_t i = i0; i <= i1; ++i) {
      Cell& c = cells_[j * lattice_.nx + i];
      if (c.state == State::none) continue;
      const double x = lattice_.x_of(i), y = lattice_.y_of(j);
      const double dx = std::max({0.0, brick.min.x() - x, x - brick.max.x()});
      const double dy = std::max({0.0, brick.min.y() - y, y - brick.max.y()});
      if (dx <= window && dy <= window) {
        if (c.state == State::gain) ++stats_.invalidated;
        c.state = State::none;
        continue;
      }
      if (c.state != State::gain) continue;
      const double drop = c.camera_z - z_low;
      if (drop > 0.0 && std::hypot(dx, dy) <= options_.max_range && covers(x, drop, 0, brick.min.x(), brick.max.x()) &&
          covers(y, drop, 1, brick.min.y(), brick.max.y())) {
        c.state = State::surface;
        ++stats_.invalidated;
      }
    }
}

std::size_t GainCache::update(const map::OccupancyMap& map) {
  // Nothing changed in the map it followed last (map::ChangeCursor); else the
  // occupied bricks' fingerprints tell what changed for the views.
  const auto changed = changes_.changes(map);
  if (changed && changed->empty() && bricks_known_) return 0;
  const std::size_t before = stats_.invalidated;
  const bool same_lattice = resolution_ == map.resolution() && frame_origin_ == map.frame().origin;
  std::vector<map::Brick> now = map.occupied_bricks();
  if (!bricks_known_ || !same_lattice) {
    // Nothing to compare with: start afresh.
    for (auto& c : cells_) {
      if (c.state == State::gain) ++stats_.invalidated;
      c = Cell{};
    }
    surfaces_ = false;
  } else {
    std::size_t a = 0, b = 0;
    // What changed lies no lower than the lowest occupied voxel of the brick
    // before or after.
    auto changed = [&](std::uint64_t id, double lowest_z) {
      ++stats_.changed_bricks;
      invalidate(map.brick(id), lowest_z);
    };
    while (a < bricks_.size() || b < now.size()) {
      if (b == now.size() || (a < bricks_.size() && bricks_[a].id < now[b].id)) {
        changed(bricks_[a].id, bricks_[a].lowest_z);
        ++a;
      } else if (a == bricks_.size() || now[b].id < bricks_[a].id) {
        changed(now[b].id, now[b].lowest_z);
        ++b;
      } else {
        if (bricks_[a].hash != now[b].hash)
          changed(now[b].id, std::isnan(bricks_[a].lowest_z) ? kNaN : std::min(bricks_[a].lowest_z, now[b].lowest_z));
        ++a, ++b;
      }
    }
  }
  bricks_.clear();
  bricks_.reserve(now.size());
  for (const auto& b : now) bricks_.push_back(KnownBrick{b.id, b.hash, b.lowest_z});
  bricks_known_ = true;
  resolution_ = map.resolution();
  frame_origin_ = map.frame().origin;
  if (surfaces_ && options_.method == GainMethod::exact) {
    // Surfaces dropped above are read again.
    surfaces_ = false;
    ensure_surfaces(map);
  }
  return stats_.invalidated - before;
}

void GainCache::ensure_surfaces(const map::OccupancyMap& map) {
  if (surfaces_) return;
  parallel_for(
      cells_.size(),
      [&](std::size_t k) {
        Cell& c = cells_[k];
        if (c.state != State::none) return;
        const std::optional<double> z =
            local_surface_z(map, lattice_.x_of(k % lattice_.nx), lattice_.y_of(k / lattice_.nx), options_.surface_radius);
        c.fallback = !z;
        c.surface = z ? *z : 0.0;
        c.state = State::surface;
      },
      options_.threads, 64);
  double highest = kNaN;
  if (options_.hold_z) {
    highest = *options_.hold_z;  // given (a row job's, computed once for the whole grid)
  } else {
    for (const auto& c : cells_)
      if (!c.fallback && !(c.surface <= highest)) highest = c.surface;
  }
  if (std::isnan(highest))
    throw Error("the map has no occupied voxel under the grid, so no seafloor to hold the altitude above");
  highest_ = highest;
  // A camera that moved (a new highest moves every fallback camera) needs its view again.
  for (auto& c : cells_) {
    const double z = camera_z(c);
    if (c.state == State::gain && z != c.camera_z) {
      c.state = State::surface;
      ++stats_.invalidated;
    }
    c.camera_z = z;
  }
  surfaces_ = true;
}

double GainCache::hold_z(const map::OccupancyMap& map) {
  ensure_surfaces(map);
  return highest_;
}

Eigen::Vector3d GainCache::camera(const map::OccupancyMap& map, std::size_t i, std::size_t j) {
  if (options_.method == GainMethod::footprint) {
    compute(map, {j * lattice_.nx + i});
    return Eigen::Vector3d(lattice_.x_of(i), lattice_.y_of(j), cells_[j * lattice_.nx + i].camera_z);
  }
  update(map);
  ensure_surfaces(map);
  return Eigen::Vector3d(lattice_.x_of(i), lattice_.y_of(j), cells_[j * lattice_.nx + i].camera_z);
}

void GainCache::compute(const map::OccupancyMap& map, const std::vector<std::size_t>& cells, const ProgressFn& progress) {
  update(map);
  if (options_.method == GainMethod::footprint) {
    // The whole lattice at once: milliseconds, so a cell the map's changes
    // reached brings every cell up to date.
    bool stale = false;
    for (std::size_t k : cells) {
      if (k >= cells_.size()) throw UsageError("gain cache: cell index outside the lattice");
      stale = stale || cells_[k].state != State::gain;
    }
    if (!stale) {
      stats_.reused += cells.size();
      return;
    }
    const FootprintGain f = footprint_gains(map, lattice_, options_);
    for (std::size_t k = 0; k < cells_.size(); ++k) {
      Cell& c = cells_[k];
      c.gain = f.gains[k];
      c.camera_z = f.camera_z[k];
      c.surface = c.camera_z - options_.altitude;
      c.fallback = false;
      c.state = State::gain;
    }
    stats_.computed += cells_.size();
    report_progress(progress, "information gain", cells_.size(), cells_.size());
    return;
  }
  ensure_surfaces(map);
  std::vector<std::size_t> todo;
  for (std::size_t k : cells) {
    if (k >= cells_.size()) throw UsageError("gain cache: cell index outside the lattice");
    if (cells_[k].state == State::gain) ++stats_.reused;
    else todo.push_back(k);
  }
  std::sort(todo.begin(), todo.end());
  todo.erase(std::unique(todo.begin(), todo.end()), todo.end());
  for (std::size_t k : todo) {
    const Eigen::Vector3d p(lattice_.x_of(k % lattice_.nx), lattice_.y_of(k / lattice_.nx), cells_[k].camera_z);
    if (!map.addressable(p))
      throw Error("camera position " + human_number(p.x()) + "," + human_number(p.y()) + "," +
                  human_number(p.z()) + " lies outside the map's addressable cube");
  }
  parallel_for(
      todo.size(),
      [&](std::size_t n) {
        Cell& c = cells_[todo[n]];
        const Eigen::Vector3d p(lattice_.x_of(todo[n] % lattice_.nx), lattice_.y_of(todo[n] / lattice_.nx), c.camera_z);
        c.gain = view_gain(map, downward_camera_pose(p, options_.yaw), rays_, options_.max_range);
        c.state = State::gain;
      },
      options_.threads, 1, [&](std::size_t done) { report_progress(progress, "information gain", done, todo.size()); });
  stats_.computed += todo.size();
}

ViewGain GainCache::gain(const map::OccupancyMap& map, std::size_t i, std::size_t j) {
  if (i >= lattice_.nx || j >= lattice_.ny) throw UsageError("gain cache: cell outside the lattice");
  compute(map, {j * lattice_.nx + i});
  return cells_[j * lattice_.nx + i].gain;
}

Grid GainCache::grid(const map::OccupancyMap& map, const ProgressFn& progress) {
  std::vector<std::size_t> all(cells_.size());
  for (std::size_t k = 0; k < all.size(); ++k) all[k] = k;
  compute(map, all, progress);
  Grid grid;
  grid.lattice = lattice_;
  grid.crs = map.frame().crs;
  grid.layers.reserve(3);
  Layer& gain = grid.add_layer("gain_nats");
  Layer& fraction = grid.add_layer("gain_fraction");
  Layer& camera_z = grid.add_layer("camera_z_m");
  fraction.unit = "fraction of the maximum";
  const double ln2 = std::log(2.0);
  for (std::size_t k = 0; k < cells_.size(); ++k) {
    const ViewGain& g = cells_[k].gain;
    gain.values[k] = g.gain_nats;
    fraction.values[k] = g.rays ? g.gain_nats / (g.rays * ln2) : kNaN;
    camera_z.values[k] = cells_[k].camera_z;
  }
  return grid;
}

void GainCache::save(const std::string& path) const {
  std::ostringstream s;
  s << options_line(lattice_, options_) << '\n';
  s << "map " << exact(resolution_) << ' ' << exact(frame_origin_.x()) << ' ' << exact(frame_origin_.y()) << ' '
    << exact(frame_origin_.z()) << '\n';
  s << "bricks " << (bricks_known_ ? bricks_.size() : 0) << '\n';
  char buf[64];
  if (bricks_known_)
    for (const KnownBrick& b : bricks_) {
      // Without the lowest voxel: a cache read back invalidates from the brick's bottom.
      std::snprintf(buf, sizeof buf, "%" PRIx64 " %" PRIx64 "\n", b.id, b.hash);
      s << buf;
    }
  std::size_t n = 0;
  for (const auto& c : cells_) n += c.state == State::gain;
  s << "cells " << n << '\n';
  for (std::size_t k = 0; k < cells_.size(); ++k) {
    const Cell& c = cells_[k];
    if (c.state != State::gain) continue;
    s << k % lattice_.nx << ' ' << k / lattice_.nx << ' ' << (c.fallback ? "fallback" : exact(c.surface).c_str())
      << ' ' << exact(c.camera_z) << ' ' << exact(c.gain.gain_nats) << ' ' << c.gain.rays << ' ' << c.gain.rays_hit
      << '\n';
  }
  s << "end\n";
  io::write_file_atomically(path, io::frame_cache("gain", kVersion, s.str()));
}

GainCache GainCache::load(const std::string& path, const Lattice& lattice, const InfoGainOptions& options) {
  GainCache cache(lattice, options);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec) && !io::is_special_file(path)) return cache;  // no cache yet
  // Bounded, and never a FIFO or a device (a link to /dev/zero reads forever).
  const std::string bytes = io::read_regular_file(path, kMaxCacheBytes);
  long lines = 0;
  for (char c : bytes) lines += c == '\n';
  const std::optional<std::string> body = io::cache_body(bytes, "gain", kVersion, path);
  if (!body) return cache;  // another version: recomputed
  std::istringstream in(*body);
  std::string line;
  long number = 1;  // the first line, checked
  auto next = [&]() -> std::istringstream {
    if (!std::getline(in, line)) throw Error(path, number + 1, "truncated gain cache");
    ++number;
    return std::istringstream(line);
  };
  auto bad = [&](const std::string& what) { return Error(path, number, what); };
  std::string expected = options_line(lattice, cache.options_), got;
  for (int k = 0; k < 3; ++k) got += (k ? "\n" : "") + next().str();
  if (got != expected) return GainCache(lattice, options);  // made for other views
  GainCache loaded(lattice, options);
  {
    std::istringstream s = next();
    std::string tag;
    if (!(s >> tag >> loaded.resolution_ >> loaded.frame_origin_.x() >> loaded.frame_origin_.y() >>
          loaded.frame_origin_.z()) ||
        tag != "map" || !(loaded.resolution_ > 0.0) || !loaded.frame_origin_.allFinite())
      throw bad("expected 'map RESOLUTION X Y Z' (a positive resolution, a finite origin)");
  }
  std::size_t bricks = 0, cells = 0;
  {
    std::istringstream s = next();
    std::string tag;
    if (!(s >> tag >> bricks) || tag != "bricks") throw bad("expected 'bricks COUNT'");
    if (bricks > static_cast<std::size_t>(lines)) throw bad("more bricks than the file has lines");
  }
  loaded.bricks_.reserve(bricks);
  for (std::size_t b = 0; b < bricks; ++b) {
    std::istringstream s = next();
    std::uint64_t id, hash;
    if (!(s >> std::hex >> id >> hash)) throw bad("expected a brick 'ID HASH' in hexadecimal");
    if (!loaded.bricks_.empty() && id <= loaded.bricks_.back().id) throw bad("bricks must be in increasing id order");
    loaded.bricks_.push_back(KnownBrick{id, hash});
  }
  loaded.bricks_known_ = bricks > 0;
  {
    std::istringstream s = next();
    std::string tag;
    if (!(s >> tag >> cells) || tag != "cells") throw bad("expected 'cells COUNT'");
    if (cells > lattice.size()) throw bad("more cells than the lattice has");
  }
  // What a view of these options can give: its rays, and a gain between 0 and
  // ln 2 a ray.
  const double rays_per_view = static_cast<double>(cache.rays_.size());
  const double most = rays_per_view * std::log(2.0) * (1.0 + 1e-12);
  for (std::size_t k = 0; k < cells; ++k) {
    std::istringstream s = next();
    long long i, j, rays, hit;
    std::string surface;
    Cell c;
    if (!(s >> i >> j >> surface >> c.camera_z >> c.gain.gain_nats >> rays >> hit))
      throw bad("expected a cell 'I J SURFACE_Z CAMERA_Z GAIN RAYS RAYS_HIT'");
    if (i < 0 || j < 0 || static_cast<std::size_t>(i) >= lattice.nx || static_cast<std::size_t>(j) >= lattice.ny)
      throw bad("cell outside the lattice");
    if (static_cast<double>(rays) != rays_per_view)
      throw bad("a view of " + std::to_string(rays) + " rays, where these options cast " +
                std::to_string(cache.rays_.size()));
    if (hit < 0 || hit > rays) throw bad("rays_hit must lie between 0 and rays");
    if (!std::isfinite(c.camera_z)) throw bad("camera z must be finite");
    if (!(c.gain.gain_nats >= 0.0 && c.gain.gain_nats <= most))
      throw bad("gain must lie between 0 and rays x ln 2 nats");
    c.gain.rays = static_cast<std::size_t>(rays);
    c.gain.rays_hit = static_cast<std::size_t>(hit);
    c.fallback = surface == "fallback";
    if (!c.fallback) {
      try {
        std::size_t used = 0;
        c.surface = std::stod(surface, &used);
        if (used != surface.size() || !std::isfinite(c.surface)) throw std::invalid_argument(surface);
      } catch (const std::exception&) {
        throw bad("surface must be a finite number or 'fallback'");
      }
    }
    c.state = State::gain;
    Cell& slot = loaded.cells_[static_cast<std::size_t>(j) * lattice.nx + static_cast<std::size_t>(i)];
    if (slot.state == State::gain) throw bad("cell given twice");
    slot = c;
  }
  if (next().str() != "end") throw bad("expected 'end'");
  return loaded;
}

Grid cached_infogain_grid(const map::OccupancyMap& map, const Area& area, double step, const InfoGainOptions& options,
                          const std::string& cache_path, const ProgressFn& progress) {
  options.validate();
  GainCache cache = GainCache::load(cache_path, lattice_over(area, step, std::size_t{1} << 22), options);
  Grid grid = cache.grid(map, progress);
  cache.save(cache_path);
  return grid;
}

}  // namespace auvsurvey::metrics
