#pragma once
// Planning on a map set (issue 28): a replanning step that reads only the
// tiles it needs, so that it costs about the same on a square kilometre as on
// a 50 x 75 m site.
//
// What a step of the frontier planners (proposed, fb) reads from the map is
// bounded by its area: the 2D maps read the columns within half a rugosity
// window (and two voxels) of the area's planning tiles; the footprint gain
// the top surface within the camera footprint's half diagonal and the
// surface radius of the area's cells; an exact gain view's rays reach at
// most max_range from views inside the area (a gain cell at most beyond it).
// So a step on a map set reads the set's tiles that the area grown by that
// reach (step_reach) touches, in one map (read_area), and plans on it: the
// same path, byte for byte, as on the one map the set would be.
//
// The area of a step is the survey's (--area) unless a horizon H is given:
// then the step plans within the window of the area that holds the square of
// half-edge H around the vehicle, grown to whole planning tiles
// (kPlanningTileCells cells) of the area's lattice (step_window), as if that
// window were the survey area: frontiers, goals, the path and its leg beyond
// the goal lie in it. Where the window holds no frontier (the step would be
// done), the horizon doubles until the window holds one or is the whole
// area, so "done" still means no frontier left in the area. Where the map
// has no voxel over the window, the window is unknown ground (an empty map
// of the map's frame), not an error. The horizon applies to a one map as to
// a set; the cost of a step with a horizon depends on H, not on the site.
//
// The informed planner plans the whole pass over the whole area, so its 2D
// maps (and the prior's rugosity, --prior-map) cover the site: on a set they
// are read block by block (planning_maps(MapSet)), each block from the set's
// tiles its planning tiles reach, so memory holds a block of tiles and the
// 2D maps (a few bytes a planning cell), never the site. Reading the tiles
// grows with the site; with a SetMapsCache (maps_cache.hpp: in memory, or a
// folder that plan-path --maps-cache names) a step reads only the blocks
// whose tiles changed since the last, the tiles around the vehicle.
//
// Exactness: the set's step equals the one map's where the map's XY bounds
// (OccupancyMap::bounds) over each planning tile tell the same in both; they
// may not over a hole in the data (missing tiles) holding a whole planning
// tile, whose neighbourhood the one map's bounds cover and the read tiles'
// bounds do not (the one map then reads the hole's tile, the set leaves it
// unknown).

#include <cstddef>
#include <functional>

#include "auvsurvey/core/area.hpp"
#include "auvsurvey/map/map_set.hpp"
#include "auvsurvey/planning/adaptive.hpp"
#include "auvsurvey/planning/informed.hpp"
#include "auvsurvey/planning/maps_cache.hpp"

namespace auvsurvey::planning {

// The window of `area` a step with horizon `horizon_m` plans in around
// (x, y): the square of half-edge horizon_m around it, grown to whole
// planning tiles of the area's lattice (cells of `cell` from area.min),
// clipped to the area. horizon_m 0 (or infinite): the area.
Area step_window(const Area& area, double cell, double x, double y, double horizon_m);

// How far past its area a step with these options reads the map, metres (at
// a map resolution of `resolution`): the 2D maps' and, where the step reads
// gains (proposed with beta > 0), the footprint gain's or, with gain.method
// exact, the gain rays' reach, the largest, and a voxel more.
double step_reach(const AdaptiveOptions& options, Method method, double resolution);

// The tiles of the set's grid (present or not) that the columns the XY box
// touches lie in, in TileKey order: those read_area reads where present.
std::vector<map::TileKey> tiles_within(const map::MapSet& set, const Area& box);

// The set's voxels in the columns that the XY box touches, one map in the
// set's frame (missing tiles: unknown ground); tiles_read counts the tiles
// read. Error naming a tile that cannot be read.
map::OccupancyMap read_area(const map::MapSet& set, const Area& box, std::size_t* tiles_read = nullptr);

// Error (naming the set) when the set holds tiles and none overlaps the area.
void check_area(const map::MapSet& set, const Area& area);

// What a step with a horizon did.
struct HorizonReport {
  Area window;                 // the window of the step's last try
  double horizon_m = 0.0;      // its horizon (0: the whole area)
  std::size_t tries = 1;       // windows planned (more than 1: the horizon doubled)
  std::size_t tiles_read = 0;  // map set tiles read, over all tries
};

// A map for a step's window (its area grown by the step's reach is what the
// step reads).
using WindowMap = std::function<const map::OccupancyMap&(const Area& window)>;

// One replanning step within a horizon (0: the whole area) as documented
// above; map_for gives the map the step reads for a window.
ReplanStep replan_within(const WindowMap& map_for, const VehiclePose& pose, Method method,
                         const AdaptiveOptions& options, double horizon_m, HorizonReport* report = nullptr);
// On one map.
ReplanStep replan_within(const map::OccupancyMap& map, const VehiclePose& pose, Method method,
                         const AdaptiveOptions& options, double horizon_m, HorizonReport* report = nullptr);
// On a map set, reading only the tiles each window reaches.
ReplanStep replan_within(const map::MapSet& set, const VehiclePose& pose, Method method,
                         const AdaptiveOptions& options, double horizon_m, HorizonReport* report = nullptr);

// The 2D maps of the set over options.area, block by block: the same as
// planning_maps of the one map the set would be. tiles_read counts the tile
// reads (a tile near a block's edge is read for each block it reaches).
// With a cache (maps_cache.hpp), a block whose tiles are the files it was
// made from last time is taken from it, and a block read is stored there.
PlanningMaps planning_maps(const map::MapSet& set, const AdaptiveOptions& options,
                           std::size_t* tiles_read = nullptr, SetMapsCache* cache = nullptr);

// prior_rugosity and plan_informed of the one map the set would be.
std::vector<double> prior_rugosity(const map::MapSet& prior, const InformedOptions& options,
                                   SetMapsCache* cache = nullptr);
InformedStep plan_informed(const map::MapSet& set, const VehiclePose& pose, const InformedOptions& options,
                           const std::vector<double>* prior_rugosity = nullptr, std::size_t* tiles_read = nullptr,
                           SetMapsCache* cache = nullptr);

}  // namespace auvsurvey::planning
