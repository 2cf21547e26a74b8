#include "auvsurvey/terrain/synthetic.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/terrain/grid.hpp"
#include "noise.hpp"
#include "sampling.hpp"

namespace auvsurvey::terrain {
namespace {

using namespace detail;

constexpr double kPi = 3.14159265358979323846;

// Sand: ripples 12 mm high with a 0.3 m crest spacing (slope amplitude ~0.25,
// surface ratio ~1.015), on swells of a few decimetres over tens of metres.
constexpr double kRippleAmplitude = 0.012, kRippleWavelength = 0.30;
constexpr double kBaseAmplitude = 0.30, kBaseWavelength = 25.0;
// Framework: fractional Brownian relief, the first octave at 2.4 m and
// kReefAmplitude, each next one at half the wavelength and kReefGain of the
// amplitude, down to 4 cm (an eighth octave at 2 cm read rougher than the
// real reef DEM at 1 cm: 1.45 to 1.55 in 1 m windows against 1.40). The fine octaves were set against the real reef
// DEM (reef-phr, SfM at 1 cm: the RMS height about a window's plane from 4
// to 64 cm windows, and the surface-area rugosity of 1 m windows); the
// coarse ones and the features below against the real transects' detrended
// s.d. in 0.5 to 5 m pieces, relief per 20 m and chain rugosity at 10 and
// 50 cm (Makefile.data terrain-realism, whose table the closing note of
// issue 24 gives).
constexpr double kReefAmplitude = 0.24, kReefWavelength = 2.4, kReefGain = 0.68;
constexpr int kReefOctaves = 7;
// Bommies: diameters 1 to 10 m from a power law of exponent -2 (as many
// between 1 and 2 m as between 2 and 10 m), heights 0.2 to 0.4 of the
// diameter, within 0.3 to 2 m.
constexpr double kBommieMinDiameter = 1.0, kBommieMaxDiameter = 10.0;
constexpr double kBommieMinHeight = 0.3, kBommieMaxHeight = 2.0;
// Colonies: domes 0.3 to 1.5 m across, 0.25 to 0.5 of that high, 3 to 9 to a
// cluster scattered about 0.8 m around its centre.
constexpr double kColonyMinDiameter = 0.3, kColonyMaxDiameter = 1.5, kColonyScatter = 0.8;
// uneven: patch parents per 20 m lattice cell (Poisson mean), each a patch
// 3 to 9 m in radius holding on average 2.5 bommies and 4 colony clusters
// scattered normally at half its radius.
constexpr double kPatchCell = 20.0, kPatchesPerCell = 1.0, kPatchMinRadius = 3.0, kPatchMaxRadius = 9.0;
constexpr double kBommiesPerPatch = 2.5, kClustersPerPatch = 4.0;
// even: per 8 m lattice cell, 1.2 bommies and 3 colony clusters at uniform positions.
constexpr double kEvenCell = 8.0, kEvenBommiesPerCell = 1.2, kEvenClustersPerCell = 3.0;
// A feature's footprint counts as reef to 0.5 m beyond its edge (its rubble apron).
constexpr double kApron = 0.5;
// The lobes stretch a radius by at most 1 + 0.12 + 0.12 + 0.08.
constexpr double kLobeReach = 1.32;
// Features are drawn this far beyond the extent, so the largest patch with
// its scatter reaches in from outside.
constexpr double kFeatureMargin = 16.0;

// A stream of uniform numbers from one hash (one lattice cell's draws).
class HashStream {
 public:
  explicit HashStream(std::uint64_t h) : state_(h) {}
  std::uint64_t bits() { return mix64(state_ += 0x9e3779b97f4a7c15ULL); }
  double uniform() { return unit_from_hash(bits()); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  int poisson(double mean) {
    // Knuth's product of uniforms: means here are a few units.
    const double limit = std::exp(-mean);
    int k = 0;
    for (double p = uniform(); p > limit && k < 64; p *= uniform()) ++k;
    return k;
  }
  double normal() {
    // Box-Muller; 1 - u keeps the logarithm finite.
    const double u = 1.0 - uniform(), v = uniform();
    return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * 3.14159265358979323846 * v);
  }

 private:
  std::uint64_t state_;
};

// How far the lobed outline reaches in the direction (c, s) = (cos, sin):
// 1 + sum of lobe_k cos(k theta + phase_k), with cos k theta and sin k theta
// from Chebyshev's recurrences instead of trigonometry.
template <class F>
double lobed(const F& f, double c, double s) {
  const double c2 = 2.0 * c * c - 1.0, s2 = 2.0 * s * c;
  const double c3 = c * (4.0 * c * c - 3.0), s3 = s * (3.0 - 4.0 * s * s);
  return 1.0 + f.lobe[0] * c - f.phase[0] * s + f.lobe[1] * c2 - f.phase[1] * s2 + f.lobe[2] * c3 - f.phase[2] * s3;
}

template <class F>
void draw_lobes(F& f, HashStream& rng) {
  const double amplitude[3] = {0.12, 0.12, 0.08};
  for (int k = 0; k < 3; ++k) {
    const double a = rng.uniform(0.0, amplitude[k]), phi = rng.uniform(0.0, 2.0 * 3.14159265358979323846);
    // Stored as a cos(phi) and a sin(phi), what lobed() multiplies.
    f.lobe[k] = a * std::cos(phi);
    f.phase[k] = a * std::sin(phi);
  }
}

std::uint64_t cells_for(double extent, double cell, const char* what) {
  const double n = std::round(extent / cell);
  if (!(n >= 2.0) || n > 1e9) throw UsageError(std::string(what) + ": fewer than 2 cells, or absurdly many");
  return static_cast<std::uint64_t>(n);
}

Eigen::Vector3d rgb(int r, int g, int b) { return Eigen::Vector3d(r, g, b) / 255.0; }

}  // namespace

SeafloorKind parse_seafloor_kind(const std::string& name) {
  if (name == "uneven") return SeafloorKind::uneven;
  if (name == "even") return SeafloorKind::even;
  if (name == "flat") return SeafloorKind::flat;
  throw UsageError("unknown seafloor kind '" + name + "' (uneven, even or flat)");
}

std::string to_string(SeafloorKind kind) {
  switch (kind) {
    case SeafloorKind::uneven: return "uneven";
    case SeafloorKind::even: return "even";
    case SeafloorKind::flat: return "flat";
  }
  return "?";
}

void SyntheticOptions::validate(std::uint64_t mesh_vertex_limit) const {
  auto positive = [](double v, const char* what) {
    if (!(v > 0.0) || !std::isfinite(v)) throw UsageError(std::string(what) + " must be a positive number");
  };
  positive(width_m, "width");
  positive(length_m, "length");
  positive(resolution_m, "resolution");
  positive(mesh_resolution_m, "mesh resolution");
  positive(texture_resolution_m, "texture resolution");
  if (!std::isfinite(x_min) || !std::isfinite(y_min) || std::abs(x_min) > 1e8 || std::abs(y_min) > 1e8)
    throw UsageError("origin must be finite and within 1e8 m");
  if (width_m > 1e5 || length_m > 1e5) throw UsageError("terrain sides are limited to 100 km");
  if (kind != SeafloorKind::flat && width_m * length_m > kMaxSyntheticArea)
    throw UsageError("a synthetic reef covers at most 4 km^2 a terrain; make a larger site in tiles, each with its own origin");
  if (!(roughness >= 0.0) || roughness > 10.0) throw UsageError("roughness must be between 0 and 10");
  auto grid = [&](double cell, std::uint64_t limit, const char* what) {
    const std::uint64_t n = cells_for(width_m, cell, what) * cells_for(length_m, cell, what);
    if (n > limit)
      throw UsageError(std::string(what) + ": " + std::to_string(n) + " cells exceed the limit of " +
                       std::to_string(limit) + "; use a coarser resolution or a smaller area");
  };
  grid(resolution_m, kMaxDemCells, "DEM");
  grid(mesh_resolution_m, mesh_vertex_limit, "mesh");
  grid(texture_resolution_m, kMaxTexturePixels, "texture");
}

SyntheticSurface::SyntheticSurface(const SyntheticOptions& o) : kind_(o.kind), roughness_(o.roughness) {
  std::mt19937_64 rng(o.seed);
  key_mask_ = rng();
  key_intensity_ = rng();
  key_base_ = rng();
  key_ripple_ = rng();
  key_reef_ = rng();
  key_mounds_ = rng();
  key_colour_ = rng();
  const double angle = unit_from_hash(rng()) * kPi;
  ripple_cos_ = std::cos(angle);
  ripple_sin_ = std::sin(angle);
  if (kind_ == SeafloorKind::flat || !(o.width_m > 0) || !(o.length_m > 0) || !std::isfinite(o.width_m) ||
      !std::isfinite(o.length_m) || o.width_m * o.length_m > kMaxSyntheticArea)
    return;
  const double x0 = o.x_min - kFeatureMargin, y0 = o.y_min - kFeatureMargin;
  const double x1 = o.x_min + o.width_m + kFeatureMargin, y1 = o.y_min + o.length_m + kFeatureMargin;
  // Features by lattice cell, each cell's from its own hash: the same
  // features whatever extent asks for them.
  const double cell = kind_ == SeafloorKind::uneven ? kPatchCell : kEvenCell;
  const auto c0 = static_cast<std::int64_t>(std::floor(x0 / cell)), c1 = static_cast<std::int64_t>(std::floor(x1 / cell));
  const auto r0 = static_cast<std::int64_t>(std::floor(y0 / cell)), r1 = static_cast<std::int64_t>(std::floor(y1 / cell));
  for (std::int64_t iy = r0; iy <= r1; ++iy)
    for (std::int64_t ix = c0; ix <= c1; ++ix) {
      HashStream draw(lattice_hash(ix, iy, key_mounds_));
      if (kind_ == SeafloorKind::uneven) {
        const int parents = draw.poisson(kPatchesPerCell);
        for (int p = 0; p < parents; ++p) {
          Patch patch;
          patch.x = (static_cast<double>(ix) + draw.uniform()) * cell;
          patch.y = (static_cast<double>(iy) + draw.uniform()) * cell;
          patch.radius = draw.uniform(kPatchMinRadius, kPatchMaxRadius);
          patch.intensity = draw.uniform(0.75, 1.0);
          draw_lobes(patch, draw);
          patches_.push_back(patch);
          add_patch_features(patch.x, patch.y, 0.5 * patch.radius, draw.bits());
        }
      } else {
        add_patch_features((static_cast<double>(ix) + 0.5) * cell, (static_cast<double>(iy) + 0.5) * cell, -cell,
                           lattice_hash(ix, iy, key_mounds_ + 1));
      }
    }
  index_features(x0, y0, x1, y1);

  weight_step_ = std::max(0.1, std::max(o.width_m, o.length_m) / 4000.0);
  weight_x0_ = o.x_min - 2.0 * weight_step_;
  weight_y0_ = o.y_min - 2.0 * weight_step_;
  weight_cols_ = static_cast<std::size_t>(std::ceil(o.width_m / weight_step_)) + 5;
  weight_rows_ = static_cast<std::size_t>(std::ceil(o.length_m / weight_step_)) + 5;
  weight_table_.resize(weight_cols_ * weight_rows_);
  for (std::size_t r = 0; r < weight_rows_; ++r)
    for (std::size_t c = 0; c < weight_cols_; ++c)
      weight_table_[r * weight_cols_ + c] = static_cast<float>(direct_reef_weight(
          weight_x0_ + static_cast<double>(c) * weight_step_, weight_y0_ + static_cast<double>(r) * weight_step_));
}

// Bommies and colony clusters around (px, py): scattered normally with
// standard deviation `scale`, or, for a negative scale, uniformly over the
// square of side -scale centred there (the even kind's lattice cell).
void SyntheticSurface::add_patch_features(double px, double py, double scale, std::uint64_t h) {
  HashStream draw(mix64(h));
  auto place = [&](double& x, double& y) {
    if (scale > 0.0) {
      x = px + scale * draw.normal();
      y = py + scale * draw.normal();
    } else {
      x = px + scale * (draw.uniform() - 0.5);
      y = py + scale * (draw.uniform() - 0.5);
    }
  };
  const int bommies = draw.poisson(scale > 0.0 ? kBommiesPerPatch : kEvenBommiesPerCell);
  for (int i = 0; i < bommies; ++i) {
    Feature f{};
    place(f.x, f.y);
    // Inverse of the power law's distribution function on [min, max].
    const double u = draw.uniform();
    const double d = 1.0 / (1.0 / kBommieMinDiameter - u * (1.0 / kBommieMinDiameter - 1.0 / kBommieMaxDiameter));
    f.radius = 0.5 * d;
    f.height = std::clamp(d * draw.uniform(0.2, 0.4), kBommieMinHeight, kBommieMaxHeight);
    f.colony = false;
    draw_lobes(f, draw);
    features_.push_back(f);
  }
  const int clusters = draw.poisson(scale > 0.0 ? kClustersPerPatch : kEvenClustersPerCell);
  for (int i = 0; i < clusters; ++i) {
    double cx, cy;
    place(cx, cy);
    const int colonies = 3 + static_cast<int>(draw.uniform() * 7.0);
    for (int j = 0; j < colonies; ++j) {
      Feature f{};
      f.x = cx + kColonyScatter * draw.normal();
      f.y = cy + kColonyScatter * draw.normal();
      const double d = draw.uniform(kColonyMinDiameter, kColonyMaxDiameter);
      f.radius = 0.5 * d;
      f.height = d * draw.uniform(0.25, 0.5);
      f.colony = true;
      draw_lobes(f, draw);
      features_.push_back(f);
    }
  }
}

void SyntheticSurface::index_features(double x0, double y0, double x1, double y1) {
  bucket_x0_ = x0;
  bucket_y0_ = y0;
  bucket_cols_ = static_cast<std::size_t>(std::ceil((x1 - x0) / bucket_)) + 1;
  bucket_rows_ = static_cast<std::size_t>(std::ceil((y1 - y0) / bucket_)) + 1;
  // Counting sort of (bucket, item) pairs into one flat list per bucket.
  auto build = [&](std::size_t n, auto reach, std::vector<std::uint32_t>& start, std::vector<std::uint32_t>& items) {
    std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
    for (std::size_t i = 0; i < n; ++i) {
      double cx, cy, r;
      reach(i, cx, cy, r);
      const auto lo_c = static_cast<std::int64_t>(std::floor((cx - r - x0) / bucket_));
      const auto hi_c = static_cast<std::int64_t>(std::floor((cx + r - x0) / bucket_));
      const auto lo_r = static_cast<std::int64_t>(std::floor((cy - r - y0) / bucket_));
      const auto hi_r = static_cast<std::int64_t>(std::floor((cy + r - y0) / bucket_));
      for (std::int64_t br = std::max<std::int64_t>(0, lo_r); br <= std::min<std::int64_t>(bucket_rows_ - 1, hi_r); ++br)
        for (std::int64_t bc = std::max<std::int64_t>(0, lo_c); bc <= std::min<std::int64_t>(bucket_cols_ - 1, hi_c); ++bc)
          pairs.emplace_back(static_cast<std::uint32_t>(br * static_cast<std::int64_t>(bucket_cols_) + bc),
                             static_cast<std::uint32_t>(i));
    }
    start.assign(bucket_cols_ * bucket_rows_ + 1, 0);
    for (const auto& p : pairs) ++start[p.first + 1];
    for (std::size_t b = 1; b < start.size(); ++b) start[b] += start[b - 1];
    items.resize(pairs.size());
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (const auto& p : pairs) items[fill[p.first]++] = p.second;
  };
  build(
      features_.size(),
      [&](std::size_t i, double& cx, double& cy, double& r) {
        cx = features_[i].x;
        cy = features_[i].y;
        r = features_[i].radius * kLobeReach + kApron;
      },
      bucket_start_, bucket_items_);
  build(
      patches_.size(),
      [&](std::size_t i, double& cx, double& cy, double& r) {
        cx = patches_[i].x;
        cy = patches_[i].y;
        r = patches_[i].radius * kLobeReach * 1.2;
      },
      patch_bucket_start_, patch_bucket_items_);
}

void SyntheticSurface::features_at(double x, double y, double* relief, double* cover) const {
  double bommie = 0.0, colonies = 0.0, covered = 0.0;
  const double fc = std::floor((x - bucket_x0_) / bucket_), fr = std::floor((y - bucket_y0_) / bucket_);
  if (fc >= 0.0 && fr >= 0.0 && fc < static_cast<double>(bucket_cols_) && fr < static_cast<double>(bucket_rows_)) {
    const std::size_t b = static_cast<std::size_t>(fr) * bucket_cols_ + static_cast<std::size_t>(fc);
    for (std::uint32_t k = bucket_start_[b]; k < bucket_start_[b + 1]; ++k) {
      const Feature& f = features_[bucket_items_[k]];
      const double dx = x - f.x, dy = y - f.y, reach = f.radius * kLobeReach + kApron;
      const double d2 = dx * dx + dy * dy;
      if (d2 >= reach * reach) continue;
      const double d = std::sqrt(d2);
      const double radius = d > 0.0 ? f.radius * lobed(f, dx / d, dy / d) : f.radius;
      const double u = d / radius;
      covered = std::max(covered, 1.0 - smoothstep(1.0, 1.0 + kApron / radius, u));
      if (u >= 1.0) continue;
      if (f.colony) {
        // A massive colony: a dome, 1 - u^2, whose sides meet the ground at a
        // slope of 2 height / radius (0.5 to 1 of the diameter high: 45 to 63 degrees).
        colonies += f.height * (1.0 - u * u);
      } else {
        // A bommie: a flat top and steep sides, (1 - u^4)^(3/2).
        const double t = 1.0 - u * u * u * u;
        bommie = std::max(bommie, f.height * t * std::sqrt(t));
      }
    }
  }
  if (relief) *relief = bommie + colonies;
  if (cover) *cover = covered;
}

double SyntheticSurface::patch_weight(double x, double y) const {
  double w = 0.0;
  const double fc = std::floor((x - bucket_x0_) / bucket_), fr = std::floor((y - bucket_y0_) / bucket_);
  if (!(fc >= 0.0 && fr >= 0.0 && fc < static_cast<double>(bucket_cols_) && fr < static_cast<double>(bucket_rows_)))
    return 0.0;
  const std::size_t b = static_cast<std::size_t>(fr) * bucket_cols_ + static_cast<std::size_t>(fc);
  // The outline frays: its distance is bent by noise of a few metres.
  const double fray = 0.15 * fractal_noise(x, y, 3.0, 2, 0.5, key_mask_);
  for (std::uint32_t k = patch_bucket_start_[b]; k < patch_bucket_start_[b + 1]; ++k) {
    const Patch& p = patches_[patch_bucket_items_[k]];
    const double dx = x - p.x, dy = y - p.y, d = std::hypot(dx, dy);
    const double radius = d > 0.0 ? p.radius * lobed(p, dx / d, dy / d) : p.radius;
    w = std::max(w, p.intensity * (1.0 - smoothstep(0.7, 1.0, d / radius + fray)));
  }
  return w;
}

double SyntheticSurface::reef_weight(double x, double y) const {
  if (!weight_table_.empty()) {
    const double u = (x - weight_x0_) / weight_step_, v = (y - weight_y0_) / weight_step_;
    if (u >= 0.0 && v >= 0.0 && u < static_cast<double>(weight_cols_ - 1) && v < static_cast<double>(weight_rows_ - 1)) {
      const std::size_t c = static_cast<std::size_t>(u), r = static_cast<std::size_t>(v);
      const double fu = u - static_cast<double>(c), fv = v - static_cast<double>(r);
      const float* p = weight_table_.data() + r * weight_cols_ + c;
      return (1.0 - fv) * ((1.0 - fu) * p[0] + fu * p[1]) + fv * ((1.0 - fu) * p[weight_cols_] + fu * p[weight_cols_ + 1]);
    }
  }
  return direct_reef_weight(x, y);
}

double SyntheticSurface::direct_reef_weight(double x, double y) const {
  if (kind_ == SeafloorKind::flat) return 0.0;
  double cover = 0.0;
  features_at(x, y, nullptr, &cover);
  if (kind_ == SeafloorKind::even)
    // Nearly constant: 0.7 to 1, and 1 on the features.
    return std::max(cover, std::clamp(0.85 + 0.12 * fractal_noise(x, y, 6.0, 2, 0.5, key_mask_), 0.7, 1.0));
  return std::max(cover, patch_weight(x, y));
}

double SyntheticSurface::sand_ripple(double x, double y) const {
  // Crests wander: the phase is bent by low-frequency noise.
  const double along = x * ripple_cos_ + y * ripple_sin_;
  const double phase = 2.0 * kPi * along / kRippleWavelength + 4.0 * fractal_noise(x, y, 3.0, 2, 0.5, key_ripple_);
  return std::sin(phase);
}

double SyntheticSurface::height(double x, double y) const {
  if (kind_ == SeafloorKind::flat) return 0.0;
  const double base = kBaseAmplitude * fractal_noise(x, y, kBaseWavelength, 2, 0.5, key_base_);
  const double m = reef_weight(x, y);
  double z = base + (1.0 - m) * kRippleAmplitude * sand_ripple(x, y);
  if (m > 0.0 && roughness_ > 0.0) {
    double features = 0.0;
    features_at(x, y, &features, nullptr);
    const double framework = kReefAmplitude * fractal_noise(x, y, kReefWavelength, kReefOctaves, kReefGain, key_reef_);
    // Reef is reef at full roughness from a weight of 0.6; the weight below
    // that is the fringe where it thins out into the sand. Places differ by
    // up to a fifth in roughness, over metres.
    const double intensity = 0.8 + 0.2 * smoothstep(-0.5, 0.5, fractal_noise(x, y, 7.0, 2, 0.5, key_intensity_));
    z += roughness_ * (smoothstep(0.0, 0.6, m) * intensity * framework + features);
  }
  return z;
}

double SyntheticSurface::sand_height(double x, double y) const {
  if (kind_ == SeafloorKind::flat) return 0.0;
  return kBaseAmplitude * fractal_noise(x, y, kBaseWavelength, 2, 0.5, key_base_) +
         kRippleAmplitude * sand_ripple(x, y);
}

Eigen::Vector3d SyntheticSurface::albedo(double x, double y) const { return albedo(x, y, reef_weight(x, y)); }

Eigen::Vector3d SyntheticSurface::albedo(double x, double y, double m) const {
  // Grain and blotches at several scales, so that dense stereo finds texture
  // at any camera distance.
  const double grain = fractal_noise(x, y, 0.04, 2, 0.6, key_colour_);
  const double blotch = fractal_noise(x, y, 0.8, 3, 0.5, key_colour_ + 1);
  Eigen::Vector3d sand = rgb(196, 182, 140);
  if (kind_ != SeafloorKind::flat) sand *= 1.0 + 0.06 * sand_ripple(x, y);
  // Grain contrast of +-20 % keeps even bare sand matchable by dense stereo.
  sand *= 1.0 + 0.20 * grain + 0.10 * blotch;
  if (m <= 0.0) return sand.cwiseMax(0.0).cwiseMin(1.0);

  // Coral: colonies on a 0.35 m cellular lattice, each of one colour from a
  // reef palette, darker in the crevices between colonies.
  static const Eigen::Vector3d palette[] = {rgb(128, 86, 138), rgb(138, 104, 64),  rgb(104, 124, 72), rgb(205, 128, 136),
                                            rgb(192, 170, 86), rgb(78, 74, 66),    rgb(150, 140, 120), rgb(96, 70, 96)};
  const Cellular cell = cellular_noise(x / 0.35, y / 0.35, key_colour_ + 2);
  Eigen::Vector3d coral = palette[cell.id % 8];
  const double crevice = smoothstep(0.0, 0.25, cell.f2 - cell.f1);
  const double polyps = gradient_noise(x / 0.025, y / 0.025, key_colour_ + 3);
  coral *= (0.45 + 0.55 * crevice) * (1.0 + 0.18 * grain + 0.22 * polyps + 0.1 * blotch);
  const double w = smoothstep(0.0, 0.3, m);
  return ((1.0 - w) * sand + w * coral).cwiseMax(0.0).cwiseMin(1.0);
}

Terrain make_synthetic_terrain(const SyntheticOptions& o, const ProgressFn& progress) {
  o.validate();
  const SyntheticSurface surface(o);
  Terrain t;

  // DEM and reef weight at cell centres; the cell size is adjusted to tile the extent exactly.
  detail::sample_dem(
      t, o.x_min, o.y_min, o.width_m, o.length_m, cells_for(o.width_m, o.resolution_m, "DEM"),
      cells_for(o.length_m, o.resolution_m, "DEM"),
      [&](double x, double y, double& z, double& weight) {
        z = surface.height(x, y);
        weight = surface.reef_weight(x, y);
      },
      progress);
  const io::Raster& dem = t.dem;

  // Mesh and texture: the same analytic surface at their own resolutions.
  t.mesh = detail::sample_mesh(dem, cells_for(o.width_m, o.mesh_resolution_m, "mesh"),
                               cells_for(o.length_m, o.mesh_resolution_m, "mesh"),
                               [&](double x, double y) { return surface.height(x, y); }, progress);
  t.texture = detail::sample_texture(dem, cells_for(o.width_m, o.texture_resolution_m, "texture"),
                                     cells_for(o.length_m, o.texture_resolution_m, "texture"),
                                     [&](double x, double y) { return surface.albedo(x, y); }, progress);
  return t;
}

}  // namespace auvsurvey::terrain
