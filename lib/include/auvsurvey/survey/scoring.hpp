#pragma once
// Scoring a map against the ground truth during a survey, as mesh-eval does
// (lib/eval), at a cost in proportion to what changed.
//
// The survey area is cut into square tiles of edge tile_m from its low
// corner. A tile is reconstructed from the occupied voxel centres inside it
// and a margin of margin_m around it, so Poisson sees the surface across the
// tile's edges and the seam does not bend it; what the tile contributes is
// cut back to its core:
//   - the reconstruction's faces whose centroid lies in the core, sampled
//     with mesh-eval's sample density (samples over the truth's area) and
//     measured to the whole ground truth (to_truth_*);
//   - the ground-truth samples in the core (one draw over the whole truth,
//     as mesh-eval draws them), measured to the tile's reconstruction with
//     its margin (from_truth_*);
//   - the rugosity windows in the core (every window size divides tile_m,
//     so windows never straddle a seam), from the reconstruction with its
//     margin (triangles are clipped to each window exactly).
// Sums over tiles give the same statistics mesh-eval computes over one
// mesh. Only tiles whose core or margin holds a changed voxel are rebuilt:
// the scorer learns what changed from the map itself (map::ChangeCursor,
// the bricks changed since its last score; a map it has not scored yet
// changed everywhere). The others keep their numbers, which are exactly
// what a rebuild would give (each tile's samples have their own seed).
//
// Tiles without enough points for a surface contribute nothing: the
// distances and windows are then over the tiles that hold a reconstruction
// (tiles_scored in the summary). Without ICP: in simulation the map is in
// the truth's frame already, and one rigid fit per tile would differ from
// tile to tile.
//
// With tile_m = 0 the score is one call of eval::evaluate over the whole
// area, exactly what mesh-eval prints for the same map and options.
//
// A tile is known by a fingerprint of its input (the occupied voxel centres
// in its core and margin, in the order the map gives them, its index, the
// map's resolution, the truth and every option the tile's numbers depend
// on). A dirty tile whose input is unchanged keeps its numbers without a
// rebuild. save_state() and load_state() carry the tiles' numbers across
// runs (survey --score-cache): the grid of experiments scores the same sonar
// prior in every run, and a tile is taken from the cache only when its
// fingerprint matches, so a run with the cache gives the same bytes as one
// without.

#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "auvsurvey/eval/evaluate.hpp"
#include "auvsurvey/map/occupancy_map.hpp"
#include "auvsurvey/metrics/rugosity.hpp"

namespace auvsurvey::survey {

struct ScoreOptions {
  // Reconstruction, samples, seed, window sizes, min_coverage, icp (used only
  // when tile_m = 0); area: the survey area.
  eval::EvaluationOptions evaluation;
  double occupied = 0.5;  // probability above which a voxel is surface (mesh-eval --occupied)
  // The map's points the reconstruction takes (mesh-eval and survey
  // --score-top, eval::surface_points): the sub-voxel top by default.
  metrics::TopSurface top = metrics::kDefaultTop;
  double tile_m = 8.0;    // 0: the whole area at once, through eval::evaluate
  // An 8 m tile with 1.5 m margins spans 11 m, which PCL Poisson's automatic
  // depth covers at depth 7: cells of 0.094 m at 0.1 m voxels, the point
  // spacing. 2 m margins tipped it to depth 8, half the spacing, at three
  // times the cost.
  double margin_m = 1.5;
  metrics::ObservedRule observed;  // what counts as a camera-observed column
  void validate() const;  // throws UsageError
};

struct Score {
  bool valid = false;               // false: no tile holds a surface yet
  eval::EvaluationResult result;    // reconstruction = the tiles' cores, joined
  std::size_t tiles = 0, tiles_scored = 0, tiles_rebuilt = 0;
  std::size_t tiles_reused = 0;     // dirty tiles whose input was unchanged or found in a loaded state
  // Area of the columns the camera observed (metrics::ColumnState::observed,
  // as oct-rugosity's state layer), over the survey area.
  double observed_area_m2 = 0.0;
  double seconds = 0.0;             // wall time of this score
};

class TiledScorer {
 public:
  TiledScorer(const io::TriangleMesh& truth, ScoreOptions options);
  ~TiledScorer();
  TiledScorer(TiledScorer&&) noexcept;
  TiledScorer& operator=(TiledScorer&&) noexcept;

  // Rebuilds the tiles whose core or margin meets a brick `map` changed
  // since the last score (all of them for another map than the last's) and
  // sums all tiles.
  Score score(const map::OccupancyMap& map);
  // The summary row as mesh-eval writes it (columns eval::summary_columns).
  std::vector<std::string> summary_header() const;
  std::vector<std::string> summary_values(const Score& score) const;
  const ScoreOptions& options() const;

  // The built tiles' numbers and fingerprints (auvsurvey-formats(5), "Score
  // cache"), and back: load_state keeps them for the tiles to come whose
  // fingerprints match. It returns how many tiles the state holds and throws
  // Error on a malformed state; a state made with other options or another
  // truth holds nothing usable and returns 0.
  std::string save_state() const;
  std::size_t load_state(const std::string& bytes);

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace auvsurvey::survey
