#pragma once
// Synthetic seafloor, seeded and reproducible: smooth rippled sand with rough
// reef (fractal relief and coral heads) where a reef weight says so.
//   uneven: reef patches tens of metres across on sand (the paper's model A);
//   even:   reef relief everywhere at a nearly constant weight (model B);
//   flat:   the plane z = 0, uniform sand colour noise only (rugosity 1).
// The surface is an analytic function of (x, y), so the DEM, the mesh and the
// texture sample one surface at their own resolutions.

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

struct SyntheticOptions {
  SeafloorKind kind = SeafloorKind::uneven;
  double width_m = 50.0;   // along x (east)
  double length_m = 75.0;  // along y (north)
  double x_min = 0.0, y_min = 0.0;  // south-west corner of the extent
  double resolution_m = 0.02;       // DEM cell edge
  double mesh_resolution_m = 0.05;  // mesh vertex spacing
  double texture_resolution_m = 0.01;
  double roughness = 1.0;  // scales the reef relief; 0 leaves rippled sand only
  std::uint64_t seed = 1;
  // Throws UsageError for sizes that are not finite and positive, or grids
  // larger than the limits below (so no option can exhaust memory).
  void validate() const;
};

inline constexpr std::uint64_t kMaxDemCells = std::uint64_t{1} << 28;       // 1 GiB of float
inline constexpr std::uint64_t kMaxMeshVertices = std::uint64_t{1} << 26;   // ~3 GiB with faces
inline constexpr std::uint64_t kMaxTexturePixels = std::uint64_t{1} << 28;  // 768 MiB of RGB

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
  double direct_reef_weight(double x, double y) const;
  double sand_ripple(double x, double y) const;
  double reef_relief(double x, double y) const;
  SeafloorKind kind_;
  double roughness_;
  std::uint64_t key_mask_, key_intensity_, key_base_, key_ripple_, key_reef_, key_mounds_, key_colour_;
  double ripple_cos_, ripple_sin_;
  // The reef weight varies over metres: it is tabulated over the extent and
  // interpolated, which is exact to well under 1 % and several times faster.
  double weight_x0_ = 0, weight_y0_ = 0, weight_step_ = 1;
  std::size_t weight_cols_ = 0, weight_rows_ = 0;
  std::vector<float> weight_table_;
};

// DEM (band "height_m"), mesh and texture of the synthetic surface.
Terrain make_synthetic_terrain(const SyntheticOptions& options, const ProgressFn& progress = {});

}  // namespace auvsurvey::terrain
