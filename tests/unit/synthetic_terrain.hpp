#pragma once
// A small square of terrain-make's synthetic seafloor, for the unit tests of
// the stages that fly over one (sim, survey).
#include <cstdint>

#include "auvsurvey/terrain/synthetic.hpp"

namespace auvsurvey::unit {

struct SmallTerrain {
  terrain::SeafloorKind kind = terrain::SeafloorKind::uneven;
  double side_m = 8.0;
  double dem_m = 0.05, mesh_m = 0.05, texture_m = 0.05;  // resolutions
  std::uint64_t seed = 3;
};

inline terrain::Terrain small_terrain(const SmallTerrain& t) {
  terrain::SyntheticOptions o;
  o.kind = t.kind;
  o.width_m = t.side_m;
  o.length_m = t.side_m;
  o.resolution_m = t.dem_m;
  o.mesh_resolution_m = t.mesh_m;
  o.texture_resolution_m = t.texture_m;
  o.seed = t.seed;
  return terrain::make_synthetic_terrain(o);
}

}  // namespace auvsurvey::unit
