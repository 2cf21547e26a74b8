#include "auvsurvey/terrain/synthetic.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/terrain/grid.hpp"
#include "noise.hpp"

namespace auvsurvey::terrain {
namespace {

using namespace detail;

constexpr double kPi = 3.14159265358979323846;

// Sand: ripples 12 mm high with a 0.3 m crest spacing (slope amplitude ~0.25,
// surface ratio ~1.015), on undulations of a few decimetres over tens of metres.
constexpr double kRippleAmplitude = 0.012, kRippleWavelength = 0.30;
constexpr double kBaseAmplitude = 0.30, kBaseWavelength = 25.0;
// Reef: fractal relief from 0.3 m down to 2 cm wavelength (amplitude times
// 0.68 per halving), plus coral heads on a 1 m cellular lattice, 0.2 to 0.5 m
// across and 0.3 x (0.6 to 1.4) of that high. Set against the real reef DEM
// (../shared/data/reef-phr, SfM at 1 cm; bench_terrain_realism, Makefile.data
// terrain-realism): the median RMS height about a window's plane, real
// against the even terrain at 1 cm, is 3.8 / 4.3 mm at 4 cm windows, 8.7 /
// 7.6 at 8 cm, 14.5 / 11.8 at 16 cm, 17.9 / 17.9 at 32 cm and 19.8 / 23.2 at
// 64 cm; the Friedman rugosity of 1 m windows 1.330 / 1.350 (5 %), 1.391 /
// 1.400 (median), 1.514 / 1.453 (95 %). The former relief (2 m down to 6 cm,
// gain 0.72, heads 0.6 to 1.4 radii high) grew to 57 mm RMS at 64 cm and gave
// 1.58 in 1 m windows.
constexpr double kReefAmplitude = 0.075, kReefWavelength = 0.3, kReefGain = 0.68;
constexpr int kReefOctaves = 5;
constexpr double kMoundCell = 1.0, kMoundHeight = 0.3;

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

void SyntheticOptions::validate() const {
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
  if (!(roughness >= 0.0) || roughness > 10.0) throw UsageError("roughness must be between 0 and 10");
  auto grid = [&](double cell, std::uint64_t limit, const char* what) {
    const std::uint64_t n = cells_for(width_m, cell, what) * cells_for(length_m, cell, what);
    if (n > limit)
      throw UsageError(std::string(what) + ": " + std::to_string(n) + " cells exceed the limit of " +
                       std::to_string(limit) + "; use a coarser resolution or a smaller area");
  };
  grid(resolution_m, kMaxDemCells, "DEM");
  grid(mesh_resolution_m, kMaxMeshVertices, "mesh");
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
      !std::isfinite(o.length_m) || o.width_m > 1e5 || o.length_m > 1e5)
    return;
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
  switch (kind_) {
    case SeafloorKind::flat:
      return 0.0;
    case SeafloorKind::even:
      // Nearly constant: 0.65 to 0.85.
      return std::clamp(0.75 + 0.12 * fractal_noise(x, y, 6.0, 2, 0.5, key_mask_), 0.6, 0.9);
    case SeafloorKind::uneven: {
      // Patches about 10 m across covering roughly a third of the area, each
      // rougher in its middle and of its own overall intensity.
      const double patch = smoothstep(0.10, 0.45, fractal_noise(x, y, 18.0, 3, 0.5, key_mask_));
      const double intensity = 0.45 + 0.55 * smoothstep(-0.5, 0.5, fractal_noise(x, y, 7.0, 2, 0.5, key_intensity_));
      return patch * intensity;
    }
  }
  return 0.0;
}

double SyntheticSurface::sand_ripple(double x, double y) const {
  // Crests wander: the phase is bent by low-frequency noise.
  const double along = x * ripple_cos_ + y * ripple_sin_;
  const double phase = 2.0 * kPi * along / kRippleWavelength + 4.0 * fractal_noise(x, y, 3.0, 2, 0.5, key_ripple_);
  return std::sin(phase);
}

double SyntheticSurface::reef_relief(double x, double y) const {
  // Coral heads: domes of 0.25 to 0.6 m radius, 0.1 to 0.45 m high.
  double mounds = 0.0;
  const double gx = x / kMoundCell, gy = y / kMoundCell;
  const std::int64_t ix = static_cast<std::int64_t>(std::floor(gx)), iy = static_cast<std::int64_t>(std::floor(gy));
  for (std::int64_t dy = -1; dy <= 1; ++dy)
    for (std::int64_t dx = -1; dx <= 1; ++dx) {
      const std::uint64_t h = lattice_hash(ix + dx, iy + dy, key_mounds_);
      const double px = (static_cast<double>(ix + dx) + unit_from_hash(h)) * kMoundCell;
      const double py = (static_cast<double>(iy + dy) + unit_from_hash(mix64(h))) * kMoundCell;
      const std::uint64_t h2 = mix64(h ^ 0x5bd1e995ULL);
      const double radius = 0.2 + 0.3 * unit_from_hash(h2);
      const double height = kMoundHeight * radius * (0.6 + 0.8 * unit_from_hash(mix64(h2)));
      const double d2 = ((x - px) * (x - px) + (y - py) * (y - py)) / (radius * radius);
      if (d2 < 1.0) mounds += height * (1.0 - d2) * (1.0 - d2);
    }
  const double fractal = kReefAmplitude * fractal_noise(x, y, kReefWavelength, kReefOctaves, kReefGain, key_reef_);
  return fractal + mounds;
}

double SyntheticSurface::height(double x, double y) const {
  if (kind_ == SeafloorKind::flat) return 0.0;
  const double base = kBaseAmplitude * fractal_noise(x, y, kBaseWavelength, 2, 0.5, key_base_);
  const double m = reef_weight(x, y);
  double z = base + (1.0 - m) * kRippleAmplitude * sand_ripple(x, y);
  if (m > 0.0 && roughness_ > 0.0) z += roughness_ * m * reef_relief(x, y);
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

  // DEM: heights at cell centres; the cell size is adjusted to tile the extent exactly.
  io::Raster& dem = t.dem;
  dem.cols = cells_for(o.width_m, o.resolution_m, "DEM");
  dem.rows = cells_for(o.length_m, o.resolution_m, "DEM");
  dem.dx = o.width_m / static_cast<double>(dem.cols);
  dem.dy = o.length_m / static_cast<double>(dem.rows);
  dem.x_min = o.x_min;
  dem.y_max = o.y_min + o.length_m;
  dem.band_names = {"height_m"};
  dem.bands.assign(1, std::vector<float>(dem.cols * dem.rows));
  auto& h = dem.bands[0];
  t.reef = dem;
  t.reef.band_names = {"reef_weight"};
  auto& w = t.reef.bands[0];
  for_each_row(
      dem.rows,
      [&](std::size_t r) {
        const double y = dem.y_of(r);
        for (std::size_t c = 0; c < dem.cols; ++c) {
          h[r * dem.cols + c] = static_cast<float>(surface.height(dem.x_of(c), y));
          w[r * dem.cols + c] = static_cast<float>(surface.reef_weight(dem.x_of(c), y));
        }
      },
      progress, "DEM");

  // Mesh: a regular grid of vertices on the same analytic surface.
  io::Raster grid;
  grid.cols = cells_for(o.width_m, o.mesh_resolution_m, "mesh");
  grid.rows = cells_for(o.length_m, o.mesh_resolution_m, "mesh");
  grid.dx = o.width_m / static_cast<double>(grid.cols);
  grid.dy = o.length_m / static_cast<double>(grid.rows);
  grid.x_min = dem.x_min;
  grid.y_max = dem.y_max;
  grid.bands.assign(1, std::vector<float>(grid.cols * grid.rows, 0.0f));
  std::vector<double> mesh_z(grid.cols * grid.rows);
  for_each_row(
      grid.rows,
      [&](std::size_t r) {
        const double y = grid.y_of(r);
        for (std::size_t c = 0; c < grid.cols; ++c) mesh_z[r * grid.cols + c] = surface.height(grid.x_of(c), y);
      },
      progress, "mesh");
  t.mesh = mesh_from_dem(grid);  // topology and x, y from the grid; z in double below
  for (std::size_t i = 0; i < t.mesh.vertices.size(); ++i) t.mesh.vertices[i].z() = mesh_z[i];

  // Texture.
  Texture& tex = t.texture;
  tex.width = cells_for(o.width_m, o.texture_resolution_m, "texture");
  tex.height = cells_for(o.length_m, o.texture_resolution_m, "texture");
  tex.rgb.resize(tex.width * tex.height * 3);
  const double px = o.width_m / static_cast<double>(tex.width), py = o.length_m / static_cast<double>(tex.height);
  for_each_row(
      tex.height,
      [&](std::size_t r) {
        const double y = dem.y_max - (static_cast<double>(r) + 0.5) * py;
        std::uint8_t* out = tex.rgb.data() + r * tex.width * 3;
        for (std::size_t c = 0; c < tex.width; ++c) {
          const Eigen::Vector3d a = surface.albedo(dem.x_min + (static_cast<double>(c) + 0.5) * px, y);
          for (int k = 0; k < 3; ++k) out[3 * c + k] = static_cast<std::uint8_t>(std::lround(a[k] * 255.0));
        }
      },
      progress, "texture");
  return t;
}

}  // namespace auvsurvey::terrain
