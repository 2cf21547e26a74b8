#pragma once
// Synthetic seafloor, seeded and reproducible, built to look like a real
// reef at every scale a multibeam and a camera resolve (centimetres to tens
// of metres), from a documented model calibrated on real reef data
// (tests/tools/terrain_realism.cpp, Makefile.data terrain-realism):
//
//   sand       swells of a few decimetres over tens of metres, and ripples
//              12 mm high with wandering crests 0.3 m apart;
//   framework  the reef's own surface: self-affine (fractional Brownian)
//              relief from 2.4 m down to 4 cm wavelength, 0.68 of the
//              amplitude per halving (Hurst exponent 0.56; measured, a 1-D
//              spectrum falling as k^-2.2 to k^-2.7, the real reef sites'
//              -1.0 to -2.6),
//              weighted by a reef mask;
//   bommies    explicit coral heads 1 to 10 m across (diameters drawn from a
//              power law, many small and few large) and 0.3 to 2 m high,
//              flat-topped with steep sides and lobed outlines;
//   colonies   clusters of massive colonies 0.3 to 1.5 m across, domes on
//              the framework and on the bommies.
//
//   uneven  patch reefs on sand, the paper's model A: reef patches whose
//           centres follow a Thomas cluster process (Poisson parents, each
//           with a Poisson number of bommies and colony clusters scattered
//           normally around it), each patch a framework of its own lobed
//           outline and overall intensity;
//   even    reef everywhere, model B: the framework at a nearly constant
//           weight, bommies and colony clusters as a Poisson process;
//   flat    the plane z = 0, uniform sand colour noise only (rugosity 1).
//
// Every feature is a pure function of (x, y) and the seed: bommies and
// colonies are drawn per lattice cell from a hash of the cell, so a terrain
// of another extent holds the same reef where the two overlap. The DEM, the
// mesh and the texture sample one surface at their own resolutions.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/terrain/terrain.hpp"

namespace auvsurvey::terrain {

enum class SeafloorKind { uneven, even, flat };
SeafloorKind parse_seafloor_kind(const std::string& name);  // throws UsageError
std::string to_string(SeafloorKind kind);

// Bommies and colonies are drawn for the whole extent at once: 4 km^2 (about
// 250,000 of them) a terrain; a larger site is made in tiles (--origin).
inline constexpr double kMaxSyntheticArea = 4e6;
inline constexpr std::uint64_t kMaxDemCells = std::uint64_t{1} << 28;       // 1 GiB of float
inline constexpr std::uint64_t kMaxMeshVertices = std::uint64_t{1} << 26;   // ~3 GiB with faces
inline constexpr std::uint64_t kMaxTexturePixels = std::uint64_t{1} << 28;  // 768 MiB of RGB

struct SyntheticOptions {
  SeafloorKind kind = SeafloorKind::uneven;
  double width_m = 50.0;   // along x (east)
  double length_m = 75.0;  // along y (north)
  double x_min = 0.0, y_min = 0.0;  // south-west corner of the extent
  double resolution_m = 0.02;       // DEM cell edge
  double mesh_resolution_m = 0.05;  // mesh vertex spacing
  double texture_resolution_m = 0.01;
  double roughness = 1.0;  // scales the reef relief (framework, bommies, colonies); 0 leaves rippled sand only
  std::uint64_t seed = 1;
  // Throws UsageError for sizes that are not finite and positive, or grids
  // larger than the limits above (so no option can exhaust memory); a mesh
  // written in bands (banded.hpp), never held, has a limit of its own.
  void validate(std::uint64_t mesh_vertex_limit = kMaxMeshVertices) const;
};

class SyntheticSurface {
 public:
  explicit SyntheticSurface(const SyntheticOptions& options);
  double height(double x, double y) const;
  // The bare sand of this surface (its swells and ripples, no reef): the
  // ground a mosaic sets real reef tiles on.
  double sand_height(double x, double y) const;
  // 0 on bare sand, up to 1 on the roughest reef.
  double reef_weight(double x, double y) const;
  // Albedo in [0, 1] per channel.
  Eigen::Vector3d albedo(double x, double y) const;
  // The same colour model with the reef weight given (imported terrain).
  Eigen::Vector3d albedo(double x, double y, double reef_weight) const;

 private:
  // A bommie or a colony: a dome of radius `radius` (lobed by three
  // harmonics) and height `height` around (x, y).
  struct Feature {
    double x, y, radius, height;
    double lobe[3], phase[3];
    bool colony;
  };
  void add_patch_features(double px, double py, double scale, std::uint64_t h);
  void index_features(double x0, double y0, double x1, double y1);
  double direct_reef_weight(double x, double y) const;
  double sand_ripple(double x, double y) const;
  double patch_weight(double x, double y) const;  // uneven: the framework's mask
  // The bommies' and colonies' heights, and how much of (x, y) they cover.
  void features_at(double x, double y, double* relief, double* cover) const;
  SeafloorKind kind_;
  double roughness_;
  std::uint64_t key_mask_, key_intensity_, key_base_, key_ripple_, key_reef_, key_mounds_, key_colour_;
  double ripple_cos_, ripple_sin_;
  // Features are drawn over the extent and a margin; a bucket grid lists the
  // features that reach each bucket.
  std::vector<Feature> features_;
  struct Patch {
    double x, y, radius, intensity;
    double lobe[3], phase[3];
  };
  std::vector<Patch> patches_;
  double bucket_x0_ = 0, bucket_y0_ = 0, bucket_ = 2.0;
  std::size_t bucket_cols_ = 0, bucket_rows_ = 0;
  std::vector<std::uint32_t> bucket_start_, bucket_items_;         // features a bucket
  std::vector<std::uint32_t> patch_bucket_start_, patch_bucket_items_;  // patches a bucket
  // The reef weight varies over decimetres: it is tabulated over the extent
  // and interpolated, which is exact to well under 1 % and several times faster.
  double weight_x0_ = 0, weight_y0_ = 0, weight_step_ = 1;
  std::size_t weight_cols_ = 0, weight_rows_ = 0;
  std::vector<float> weight_table_;
};

// DEM (band "height_m"), mesh and texture of the synthetic surface.
Terrain make_synthetic_terrain(const SyntheticOptions& options, const ProgressFn& progress = {});

}  // namespace auvsurvey::terrain
