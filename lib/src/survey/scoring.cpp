#include "auvsurvey/survey/scoring.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <type_traits>
#include <random>
#include <unordered_map>
#include <sstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/quantity_error.hpp"
#include "auvsurvey/core/format.hpp"
#include "auvsurvey/core/parallel.hpp"
#include "auvsurvey/eval/distance.hpp"
#include "auvsurvey/eval/geometry.hpp"
#include "auvsurvey/eval/reconstruct.hpp"
#include "auvsurvey/eval/rugosity.hpp"
#include "auvsurvey/io/csv.hpp"
#include "binary.hpp"
#include "score_tiles.hpp"

namespace auvsurvey::survey {

void ScoreOptions::validate() const {
  if (!evaluation.area) throw UsageError("scoring needs the survey area");
  eval::validate_area(*evaluation.area);
  if (!(tile_m >= 0.0) || !std::isfinite(tile_m)) throw QuantityError("tile", " must be 0 or a positive length");
  if (!(margin_m >= 0.0) || !std::isfinite(margin_m)) throw QuantityError("tile margin", " must be 0 or a positive length");
  if (!(occupied > 0.0 && occupied < 1.0)) throw QuantityError("occupied", " must lie in (0, 1)");
  if (tile_m > 0.0)
    for (double s : evaluation.window_sizes) {
      const double k = tile_m / s;
      if (!(s > 0.0) || std::abs(k - std::round(k)) > 1e-9 || std::round(k) < 1.0)
        throw QuantityError("tile", " " + human_number(tile_m) + " must be a multiple of every rugosity window (" +
                         human_number(s) + " m is not a divisor)");
    }
}

namespace {


using detail::Fingerprint;
using detail::Sums;
using detail::Tile;


bool overlaps(const Area& a, const Eigen::Vector2d& min, const Eigen::Vector2d& max) {
  return !(max.x() < a.min.x() || min.x() > a.max.x() || max.y() < a.min.y() || min.y() > a.max.y());
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

class TiledScorer::Impl {
 public:
  Impl(const io::TriangleMesh& truth, ScoreOptions options) : truth_(truth), options_(std::move(options)) {
    options_.validate();
    eval::validate_mesh(truth_, "truth");
    area_ = *options_.evaluation.area;
    if (options_.tile_m <= 0.0) {
      Tile t;
      t.core = t.outer = area_;
      tiles_.push_back(std::move(t));
      nx_ = ny_ = 1;
      return;
    }
    const double tile = options_.tile_m;
    nx_ = static_cast<std::size_t>(std::max(1.0, std::ceil(area_.width() / tile - 1e-9)));
    ny_ = static_cast<std::size_t>(std::max(1.0, std::ceil(area_.height() / tile - 1e-9)));
    for (std::size_t j = 0; j < ny_; ++j)
      for (std::size_t i = 0; i < nx_; ++i) {
        Tile t;
        t.core.min = area_.min + Eigen::Vector2d(i * tile, j * tile);
        t.core.max = Eigen::Vector2d(std::min(area_.max.x(), t.core.min.x() + tile),
                                     std::min(area_.max.y(), t.core.min.y() + tile));
        t.outer.min = t.core.min - Eigen::Vector2d::Constant(options_.margin_m);
        t.outer.max = t.core.max + Eigen::Vector2d::Constant(options_.margin_m);
        tiles_.push_back(std::move(t));
      }

    // The ground truth's part, computed once: its samples (one draw over the
    // whole truth, as mesh-eval draws them) and its windows, shared out to
    // the tiles.
    const auto& ev = options_.evaluation;
    std::mt19937_64 rng(ev.seed);
    truth_area_ = eval::mesh_area(truth_);
    for (const auto& p : eval::sample_surface(truth_, ev.samples, rng))
      if (area_.contains(p.x(), p.y()) && in_polygon(p)) {
        tiles_[tile_of(p.x(), p.y())].truth_samples.push_back(truth_samples_.size());
        truth_samples_.push_back(p);
      }
    for (auto& t : tiles_) {
      t.estimate.resize(ev.window_sizes.size());
      t.truth.resize(ev.window_sizes.size());
    }
    for (std::size_t k = 0; k < ev.window_sizes.size(); ++k)
      for (const auto& w : eval::window_rugosity(truth_, area_, ev.window_sizes[k]))
        if (!ev.polygon || eval::window_inside(*ev.polygon, w)) tiles_[tile_of(w.center.x(), w.center.y())].truth[k].push_back(w);
    truth_distance_ = std::make_unique<eval::SurfaceDistance>(truth_);

    // Everything a tile's numbers depend on besides its points and index.
    Fingerprint key;
    key.add(kCacheVersion);
    key.add(truth_.vertices.size());
    if (!truth_.vertices.empty()) key.bytes(truth_.vertices.data(), truth_.vertices.size() * sizeof(truth_.vertices[0]));
    key.add(truth_.faces.size());
    if (!truth_.faces.empty()) key.bytes(truth_.faces.data(), truth_.faces.size() * sizeof(truth_.faces[0]));
    for (double v : {area_.min.x(), area_.min.y(), area_.max.x(), area_.max.y(), options_.tile_m, options_.margin_m,
                     options_.occupied, ev.reconstruction.trim_distance, ev.reconstruction.cell, ev.min_coverage})
      key.add(v);
    for (int v : {static_cast<int>(options_.top), static_cast<int>(ev.reconstruction.method),
                  static_cast<int>(ev.reconstruction.engine),
                  ev.reconstruction.depth, ev.reconstruction.normal_neighbours})
      key.add(v);
    key.add(ev.samples);
    key.add(ev.seed);
    key.add(ev.window_sizes.size());
    for (double w : ev.window_sizes) key.add(w);
    if (ev.polygon)
      for (const io::Polygon& polygon : ev.polygon->polygons) {
        key.add(polygon.outer.size());
        key.bytes(polygon.outer.data(), polygon.outer.size() * sizeof(polygon.outer[0]));
        for (const auto& hole : polygon.holes) {
          key.add(hole.size());
          key.bytes(hole.data(), hole.size() * sizeof(hole[0]));
        }
      }
    options_key_ = key.value();
  }

  Score score(const map::OccupancyMap& map) {
    const auto start = std::chrono::steady_clock::now();
    // What changed since the last score, from the map's own record.
    if (const auto changed = changes_.changes(map)) {
      for (const map::Brick& b : *changed) mark_changed(b.min.head<2>(), b.max.head<2>());
    } else {
      for (auto& t : tiles_) t.dirty = true;
    }
    Score score;
    score.tiles = tiles_.size();
    if (options_.tile_m <= 0.0) {
      score_whole(map, score);
    } else {
      rebuild(map, score);
      combine(score);
    }
    score.seconds = seconds_since(start);
    return score;
  }

  std::vector<std::string> header() const { return eval::summary_columns(options_.evaluation); }

  std::vector<std::string> values(const Score& score) const {
    std::vector<std::string> out;
    std::ostringstream text;
    eval::write_summary_csv(text, score.result, options_.evaluation, false);
    std::string line = text.str();
    while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
    std::stringstream fields(line);
    std::string field;
    while (std::getline(fields, field, ',')) out.push_back(field);
    if (!line.empty() && line.back() == ',') out.emplace_back();
    const auto columns = header();
    out.resize(columns.size());
    // With no surface yet (no prior, before the first frame) only the
    // site-wide rugosity scores mean something: every window as flat ground.
    if (!score.valid)
      for (std::size_t i = 0; i < columns.size(); ++i)
        if (columns[i].rfind("rugosity_site_", 0) != 0) out[i].clear();
    return out;
  }

  const ScoreOptions& options() const { return options_; }

  std::string save_state() const { return detail::write_score_cache(options_key_, tiles_); }

  std::size_t load_state(const std::string& file) {
    auto loaded = detail::read_score_cache(file, options_key_, tiles_);
    if (!loaded) return 0;  // other options, truth or version: score afresh
    loaded_ = std::move(*loaded);
    return loaded_.size();
  }

 private:
  static constexpr std::uint64_t kCacheVersion = 1;

  // Marks the tiles whose core or margin meets the XY box.
  void mark_changed(const Eigen::Vector2d& min, const Eigen::Vector2d& max) {
    if (options_.tile_m <= 0.0) {
      tiles_.front().dirty = true;
      return;
    }
    // The tiles' columns and rows the box can reach (one of slack each way), then the exact test.
    const double tile = options_.tile_m, margin = options_.margin_m;
    auto first = [&](double v, double lo, std::size_t n) {
      return static_cast<std::size_t>(std::clamp(std::floor((v - margin - lo) / tile) - 1.0, 0.0, double(n - 1)));
    };
    auto last = [&](double v, double lo, std::size_t n) {
      return static_cast<std::size_t>(std::clamp(std::floor((v + margin - lo) / tile) + 1.0, 0.0, double(n - 1)));
    };
    const std::size_t i0 = first(min.x(), area_.min.x(), nx_), i1 = last(max.x(), area_.min.x(), nx_);
    const std::size_t j0 = first(min.y(), area_.min.y(), ny_), j1 = last(max.y(), area_.min.y(), ny_);
    for (std::size_t j = j0; j <= j1; ++j)
      for (std::size_t i = i0; i <= i1; ++i) {
        Tile& t = tiles_[j * nx_ + i];
        if (overlaps(t.outer, min, max)) t.dirty = true;
      }
  }

  std::size_t tile_of(double x, double y) const {
    const double tile = options_.tile_m;
    const auto i = static_cast<std::size_t>(std::clamp(std::floor((x - area_.min.x()) / tile), 0.0, double(nx_ - 1)));
    const auto j = static_cast<std::size_t>(std::clamp(std::floor((y - area_.min.y()) / tile), 0.0, double(ny_ - 1)));
    return j * nx_ + i;
  }

  void score_whole(const map::OccupancyMap& map, Score& score) {
    const auto points = eval::surface_points(map, area_, options_.top, options_.occupied);
    score.tiles_rebuilt = 1;
    score.observed_area_m2 =
        static_cast<double>(count_observed(map, area_)) * map.resolution() * map.resolution();
    try {
      score.result = eval::evaluate(points, map.resolution(), truth_, options_.evaluation);
      score.valid = true;
      score.tiles_scored = 1;
    } catch (const Error&) {
      // Too few or degenerate points for a surface: nothing to score yet.
    }
  }

  void rebuild(const map::OccupancyMap& map, Score& score) {
    bool any = false;
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = Eigen::Vector2d::Constant(-1e300);
    for (const auto& t : tiles_)
      if (t.dirty) {
        any = true;
        lo = lo.cwiseMin(t.outer.min);
        hi = hi.cwiseMax(t.outer.max);
      }
    if (!any) return;
    resolution_ = map.resolution();
    const auto points = eval::surface_points(map, Area{lo, hi}, options_.top, options_.occupied);
    struct Job {
      std::size_t index;
      std::vector<Eigen::Vector3d> input;
      std::uint64_t hash;
    };
    std::vector<Job> jobs;
    for (std::size_t index = 0; index < tiles_.size(); ++index) {
      Tile& t = tiles_[index];
      if (!t.dirty) continue;
      t.dirty = false;
      auto input = eval::points_in_area(points, t.outer);
      const std::uint64_t hash = input_hash(index, input, map.resolution());
      if (t.built && t.input_hash == hash) {
        // Re-observed without a change in the surface points: same numbers.
        t.observed_columns = count_observed(map, t.core);
        ++score.tiles_reused;
        continue;
      }
      const auto cached = loaded_.find(index);
      if (cached != loaded_.end() && cached->second.input_hash == hash) {
        t = std::move(cached->second);
        loaded_.erase(cached);
        t.dirty = false;
        t.observed_columns = count_observed(map, t.core);
        ++score.tiles_reused;
        continue;
      }
      jobs.push_back(Job{index, std::move(input), hash});
    }
    // A tile's numbers depend on its own points only, so tiles are rebuilt
    // in parallel and the output does not depend on the thread count. PCL's
    // Poisson solves run one in this process and the others in worker
    // processes (eval::poisson_pcl); CGAL's take turns.
    parallel_for(jobs.size(), [&](std::size_t k) {
      Tile& t = tiles_[jobs[k].index];
      rebuild_tile(map, jobs[k].index, t, jobs[k].input, map.resolution());
      t.built = true;
      t.input_hash = jobs[k].hash;
    });
    score.tiles_rebuilt += jobs.size();
  }

  std::uint64_t input_hash(std::size_t index, const std::vector<Eigen::Vector3d>& input, double resolution) const {
    Fingerprint f;
    f.add(options_key_);
    f.add(index);
    f.add(resolution);
    f.add_points(input);
    return f.value();
  }

  // Columns whose centre lies in [core.min, core.max) and that the camera observed.
  std::size_t count_observed(const map::OccupancyMap& map, const Area& core) const {
    if (map.empty()) return 0;
    const map::ColumnGrid grid = map.columns(core.min, core.max);
    std::size_t n = 0;
    for (std::size_t j = 0; j < grid.ny; ++j)
      for (std::size_t i = 0; i < grid.nx; ++i) {
        const double x = grid.x0 + static_cast<double>(i) * grid.resolution;
        const double y = grid.y0 + static_cast<double>(j) * grid.resolution;
        const bool last_x = core.max.x() >= area_.max.x(), last_y = core.max.y() >= area_.max.y();
        if (x < core.min.x() || y < core.min.y() || (last_x ? x > core.max.x() : x >= core.max.x()) ||
            (last_y ? y > core.max.y() : y >= core.max.y()))
          continue;
        if (metrics::column_state(map, grid.at(i, j), x, y, options_.observed) == metrics::ColumnState::observed) ++n;
      }
    return n;
  }

  void rebuild_tile(const map::OccupancyMap& map, std::size_t index, Tile& t, const std::vector<Eigen::Vector3d>& points,
                    double resolution) {
    const auto& ev = options_.evaluation;
    t.has_surface = false;
    t.core_mesh = {};
    t.to = t.from = Sums{};
    for (auto& e : t.estimate) e.clear();
    t.core_points = 0;
    t.observed_columns = count_observed(map, t.core);
    for (const auto& p : points)
      if (p.x() >= t.core.min.x() && p.x() < t.core.max.x() && p.y() >= t.core.min.y() && p.y() < t.core.max.y())
        ++t.core_points;
    if (t.core_points == 0) return;
    eval::Reconstruction recon;
    try {
      recon = eval::reconstruct_surface(points, resolution, ev.reconstruction);
    } catch (const Error&) {
      return;  // too few or degenerate points in this tile
    }
    t.depth = recon.depth;
    t.trim = recon.trim_distance;
    // The faces this tile owns: centroid in its core.
    const auto& mesh = recon.mesh;
    t.core_mesh.vertices = mesh.vertices;
    for (const auto& f : mesh.faces) {
      const Eigen::Vector3d c = (mesh.vertices[f[0]] + mesh.vertices[f[1]] + mesh.vertices[f[2]]) / 3.0;
      if (area_.contains(c.x(), c.y()) && tile_of(c.x(), c.y()) == index) t.core_mesh.faces.push_back(f);
    }
    t.core_mesh = eval::compact_mesh(t.core_mesh);
    if (t.core_mesh.faces.empty()) return;
    t.has_surface = true;

    // Each tile draws its own samples, so a tile's numbers are the same
    // whether or not its neighbours were rebuilt with it.
    std::mt19937_64 rng(ev.seed ^ (0x9e3779b97f4a7c15ULL * (index + 1)));
    const double density = static_cast<double>(ev.samples) / truth_area_;
    const auto count = static_cast<std::size_t>(std::llround(density * eval::mesh_area(t.core_mesh)));
    if (count > 0) {
      auto estimate = eval::sample_surface(t.core_mesh, count, rng);
      estimate.erase(std::remove_if(estimate.begin(), estimate.end(),
                                    [&](const Eigen::Vector3d& p) { return !in_polygon(p); }),
                     estimate.end());
      t.to.add(truth_distance_->distances(estimate));
    }
    std::vector<Eigen::Vector3d> samples;
    samples.reserve(t.truth_samples.size());
    for (std::size_t i : t.truth_samples) samples.push_back(truth_samples_[i]);
    if (!samples.empty()) t.from.add(eval::SurfaceDistance(mesh).distances(samples));
    for (std::size_t k = 0; k < ev.window_sizes.size(); ++k) {
      // The tile's windows, on the survey's window grid, from its surface
      // with the margin; matched to the truth's windows by position.
      const auto windows = eval::window_rugosity(mesh, t.core, ev.window_sizes[k]);
      t.estimate[k].clear();
      for (const auto& truth : t.truth[k]) {
        const eval::WindowRugosity* found = nullptr;
        for (const auto& w : windows)
          if ((w.center - truth.center).norm() < 1e-6 * ev.window_sizes[k]) found = &w;
        t.estimate[k].push_back(found ? *found : unmapped(truth));
      }
    }
  }

  // Inside the survey polygon (anywhere without one).
  bool in_polygon(const Eigen::Vector3d& p) const {
    return !options_.evaluation.polygon || options_.evaluation.polygon->contains(p.head<2>());
  }

  // A window of the truth's grid where the map holds no surface.
  static eval::WindowRugosity unmapped(const eval::WindowRugosity& truth) {
    eval::WindowRugosity empty = truth;
    empty.surface_area = empty.xy_area = empty.plane_area = empty.coverage = 0.0;
    empty.rugosity = empty.xy_rugosity = std::nan("");
    return empty;
  }

  void combine(Score& score) {
    const auto& ev = options_.evaluation;
    eval::EvaluationResult& r = score.result;
    r.method = ev.reconstruction.method == eval::ReconstructionMethod::heightfield
                   ? "heightfield"
                   : std::string("poisson-") + eval::engine_name(ev.reconstruction.engine);
    Sums to, from;
    std::vector<std::vector<eval::WindowRugosity>> estimate(ev.window_sizes.size()), truth(ev.window_sizes.size());
    for (const auto& t : tiles_) {
      score.observed_area_m2 += static_cast<double>(t.observed_columns) * resolution_ * resolution_;
      if (!t.has_surface) {
        // Its windows still count for the site-wide scores, as unmapped.
        for (std::size_t k = 0; k < ev.window_sizes.size(); ++k)
          for (const auto& w : t.truth[k]) {
            truth[k].push_back(w);
            estimate[k].push_back(unmapped(w));
          }
        continue;
      }
      ++score.tiles_scored;
      r.input_points += t.core_points;
      to.add(t.to);
      from.add(t.from);
      const std::size_t base = r.reconstruction.mesh.vertices.size();
      r.reconstruction.mesh.vertices.insert(r.reconstruction.mesh.vertices.end(), t.core_mesh.vertices.begin(),
                                            t.core_mesh.vertices.end());
      for (auto f : t.core_mesh.faces) {
        f.array() += static_cast<int>(base);
        r.reconstruction.mesh.faces.push_back(f);
      }
      r.reconstruction.depth = std::max(r.reconstruction.depth, t.depth);
      r.reconstruction.trim_distance = t.trim;
      for (std::size_t k = 0; k < ev.window_sizes.size(); ++k) {
        estimate[k].insert(estimate[k].end(), t.estimate[k].begin(), t.estimate[k].end());
        truth[k].insert(truth[k].end(), t.truth[k].begin(), t.truth[k].end());
      }
    }
    score.valid = score.tiles_scored > 0;
    r.reconstruction.spacing = resolution_;
    r.to_truth = to.stats();
    r.from_truth = from.stats();
    r.hausdorff = std::max(r.to_truth.max, r.from_truth.max);
    for (std::size_t k = 0; k < ev.window_sizes.size(); ++k) {
      r.rugosity.push_back(eval::compare_rugosity(estimate[k], truth[k], ev.min_coverage));
      r.rugosity.back().size = ev.window_sizes[k];
    }
  }

  const io::TriangleMesh& truth_;
  ScoreOptions options_;
  Area area_;
  std::size_t nx_ = 1, ny_ = 1;
  std::vector<Tile> tiles_;
  double truth_area_ = 0.0;
  double resolution_ = 0.0;
  std::vector<Eigen::Vector3d> truth_samples_;
  std::unique_ptr<eval::SurfaceDistance> truth_distance_;
  std::uint64_t options_key_ = 0;
  std::unordered_map<std::size_t, Tile> loaded_;  // from load_state, until their tile is dirty
  map::ChangeCursor changes_;                      // the map's changes since the last score
};

TiledScorer::TiledScorer(const io::TriangleMesh& truth, ScoreOptions options)
    : impl_(std::make_unique<Impl>(truth, std::move(options))) {}
TiledScorer::~TiledScorer() = default;
TiledScorer::TiledScorer(TiledScorer&&) noexcept = default;
TiledScorer& TiledScorer::operator=(TiledScorer&&) noexcept = default;
Score TiledScorer::score(const map::OccupancyMap& map) { return impl_->score(map); }
std::vector<std::string> TiledScorer::summary_header() const { return impl_->header(); }
std::vector<std::string> TiledScorer::summary_values(const Score& score) const { return impl_->values(score); }
const ScoreOptions& TiledScorer::options() const { return impl_->options(); }
std::string TiledScorer::save_state() const { return impl_->save_state(); }
std::size_t TiledScorer::load_state(const std::string& bytes) { return impl_->load_state(bytes); }

}  // namespace auvsurvey::survey
