#pragma once
// The paper's 2D occupancy grid and fast rugosity map (Li and Johnson-Roberson,
// section III-C), computed from the map's XY voxel columns.
//
// Fast rugosity. p_uv is the highest occupied voxel centre of column (u, v);
//   r_uv = |(p_(u+1)v - p_uv) x (p_u(v+1) - p_uv)| / (dx dy)
// and R_xy is the mean of r_uv over the columns of the support window C_xy
// (a square of edge `window_m` centred at the cell centre) that have one;
// N_xy counts them. Where the +u (+v) neighbour has no occupied voxel the -u
// (-v) neighbour is used instead, p_uv - p_(u-1)v; a column with neither has
// no r_uv and is left out of the mean. Windows are clipped at the edges of
// what the map knows, so edge cells average fewer columns (a smaller N_xy).
//
// Top surface. TopSurface::voxel is the paper's p_uv, quantised to the voxel:
// on a smooth slope the top steps by one voxel every res / slope columns and
// each step adds sqrt 2 - 1 to one column's r_uv, so windows that hold one step
// more or fewer draw contour-like rings. TopSurface::subvoxel replaces each
// height by the mean height of the hits the map recorded in the column's top
// voxel and the voxels just above and below it (map::SurfaceHeights,
// ColumnSummary::top_hit_z) and, in a column whose voxels hold none, by
// the smoothest surface that stays inside that voxel (the least Dirichlet
// energy, sum of squared height differences between neighbouring columns,
// under |h_uv - p_uv| <= res / 2, solved by projected red-black SOR): where
// the map has a slope it recovers the slope between the steps, and where
// neighbouring tops differ by voxels (rough ground) the bounds hold the
// heights where they are. The rugosity layers then use h_uv (top_z_m stays
// the voxel centre).

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "auvsurvey/core/defaults.hpp"
#include "auvsurvey/core/progress.hpp"
#include "auvsurvey/map/occupancy_map.hpp"
#include "auvsurvey/metrics/grid.hpp"

namespace auvsurvey::metrics {

// Column states, also the codes of the "state" layer.
//   unknown:   no voxel of the column is known;
//   uncertain: something is known, but the column is not observed (a sonar
//              pass alone, or a surface without known water above it);
//   observed:  a camera saw the column (the map's camera-coverage record
//              holds a camera hit in it, map/coverage.hpp: sonar evidence
//              never makes a column observed, however many pings hit it; a
//              map whose record a stock tool dropped has no observed column),
//              some voxel of the column has probability >= observed_p (the
//              most confident one, not the top one: overlapping noisy views
//              lower the top voxel of a well-seen column) and every voxel in
//              the clearance_m above the top occupied voxel is known with
//              probability < free_p (the camera saw the surface through known
//              water).
enum class ColumnState { unknown = 0, uncertain = 1, observed = 2 };
const std::vector<std::string>& column_state_names();

struct ObservedRule {
  double observed_p = 0.65;  // one camera hit (0.7) passes
  double free_p = 0.5;
  // Oblique rays carve the water above a surface point only near it, so a
  // tall clearance leaves the edges of a single view's footprint uncertain.
  double clearance_m = 0.1;
  void validate() const;  // throws UsageError
};

enum class TopSurface { voxel, subvoxel };
// Wherever a top surface is read (core/defaults.hpp says why).
inline constexpr TopSurface kDefaultTop = TopSurface::subvoxel;
TopSurface parse_top_surface(const std::string& name);  // "voxel" or "subvoxel"; throws UsageError

// Windows narrower than this many map columns are refused: with one or two
// columns each value is one r_uv (exactly 1 or sqrt 2 on ground that steps),
// not a mean over a place.
inline constexpr double kMinWindowColumns = 3.0;
// The narrowest window rugosity_grid accepts on a map of resolution `res`.
double min_window_m(double res);

struct RugosityOptions {
  std::optional<double> cell;  // output cell edge; default the map's resolution
  std::optional<Area> area;    // default the XY box of the occupied voxels (surface_area)
  double window_m = defaults::kRugosityWindowM;  // support window edge, metres (at least min_window_m)
  TopSurface top = kDefaultTop;
  ObservedRule observed;
  std::size_t max_cells = std::size_t{1} << 26;  // six layers of doubles: 3 GiB at most
};

// r_uv of every column of `columns` (NaN where undefined), same layout.
std::vector<double> column_rugosity(const map::ColumnGrid& columns);

// The top heights h_uv used for rugosity (NaN where a column has no occupied
// voxel), same layout: p_uv for TopSurface::voxel, the sub-voxel surface above
// for TopSurface::subvoxel. Heights are taken as they are in `columns`.
std::vector<double> top_heights(const map::ColumnGrid& columns, TopSurface top);

// The state of one column whose summary is `summary` and centre (x, y).
ColumnState column_state(const map::OccupancyMap& map, const map::ColumnSummary& summary, double x, double y,
                         const ObservedRule& rule);

// The grid area a tool uses: `requested`, or the map's XY bounds. Throws Error
// for an empty map and for an area that does not overlap the map's bounds.
Area grid_area(const map::OccupancyMap& map, const std::optional<Area>& requested);
// The XY box of the map's occupied voxels (probability above 0.5), on the
// voxels' edges: the seafloor the map saw. The map's bounds pad it with the
// free water that rays carved toward sensors beyond it (a pattern's turns
// past the terrain's edge), where a window mean still reaches occupied
// columns and so shows rugosity past the data. The map's bounds when no
// voxel is occupied; Error for an empty map.
Area surface_area(const map::OccupancyMap& map);
// `area` widened to the edges of the map's columns around it, so that a
// grid at the map's resolution over it is the map's own columns.
Area snap_to_columns(const Area& area, const map::OccupancyMap& map);
// The grid area for polygons: their bounding box where it overlaps the
// map's bounds (beyond them the map knows nothing, and an absurd vertex
// would ask for an unbounded grid), on the map's column edges. Throws Error
// when the polygons lie outside the map.
Area polygon_grid_area(const io::PolygonArea& polygons, const map::OccupancyMap& map);

// Layers: occupancy (maximum probability over the column's known voxels; NaN
// where unknown), state, top_z_m (highest occupied voxel centre), rugosity
// (R_xy), rugosity_n (N_xy), rugosity_plane, observed_fraction and
// unknown_fraction.
//
// rugosity_plane is the window's surface over its projection onto the
// least-squares plane z = a x + b y + c of the window's top heights, as
// Friedman et al. 2012 and mesh-eval measure it, so that a smooth slope no
// longer reads as rough. Column (u, v) stands for the parallelogram spanned by
// (res, 0, dz_u) and (0, res, dz_v), of area-vector s_uv (|s_uv| = r_uv res^2);
// with n the plane's unit normal,
//   rugosity_plane = sum |s_uv| / |n . sum s_uv|,
// which is at least 1 (|n . S| <= |S| <= sum |s|) and exactly 1 on a plane.
//
// An output cell covering several columns takes the maximum occupancy and top
// height of them, and the fractions of its columns that are observed and
// unknown. Its state is observed when at least half its columns are observed,
// unknown when more than half are unknown, and uncertain otherwise; a cell of
// one column keeps that column's state.
Grid rugosity_grid(const map::OccupancyMap& map, const RugosityOptions& options, const ProgressFn& progress = {});

// Map sets (issue 28). The cells [i0, i1) x [j0, j1) of the grid that
// rugosity_grid computes over `lattice` (options.area and options.cell are
// not read: the lattice is given), from a map that holds at least the
// columns within rugosity_margin_m of those cells (a tile and its margin of
// the neighbours): every layer the same, bit for bit, as the one map's,
// where the map records the heights of its hits (every map auvsurvey
// writes). Where a column has none, the sub-voxel top's smoothest surface
// is solved over the part alone and may differ near its edge. The grid
// returned holds the part's cells; its lattice starts at cell (i0, j0).
Grid rugosity_grid_part(const map::OccupancyMap& map, const RugosityOptions& options, const Lattice& lattice,
                        std::size_t i0, std::size_t i1, std::size_t j0, std::size_t j1, const ProgressFn& progress = {});
// How far past its cells a part reads, metres: half the window, a column
// (the forward difference) and half a cell.
double rugosity_margin_m(const RugosityOptions& options, double res);

}  // namespace auvsurvey::metrics
