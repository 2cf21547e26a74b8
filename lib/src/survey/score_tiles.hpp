#pragma once
// The tiles of a tiled score (survey/scoring.hpp) and their running sums:
// what the scorer builds (scoring.cpp) and its score cache keeps
// (score_cache.cpp).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "auvsurvey/core/area.hpp"
#include "auvsurvey/eval/distance.hpp"
#include "auvsurvey/eval/rugosity.hpp"
#include "auvsurvey/io/mesh.hpp"

namespace auvsurvey::survey::detail {

// Running sums of one direction's distances; added tile by tile, in tile
// order, so the totals do not depend on which tiles were rebuilt.
struct Sums {
  std::size_t n = 0;
  double sum = 0.0, sq = 0.0, max = 0.0;
  void add(const std::vector<double>& d) {
    for (double v : d) {
      ++n;
      sum += v;
      sq += v * v;
      max = std::max(max, v);
    }
  }
  void add(const Sums& o) {
    n += o.n;
    sum += o.sum;
    sq += o.sq;
    max = std::max(max, o.max);
  }
  eval::DistanceStats stats() const {
    eval::DistanceStats s;
    s.samples = n;
    if (n == 0) return s;
    s.mean = sum / static_cast<double>(n);
    s.rms = std::sqrt(sq / static_cast<double>(n));
    s.max = max;
    s.stddev = std::sqrt(std::max(0.0, sq / static_cast<double>(n) - s.mean * s.mean));
    return s;
  }
};

struct Tile {
  Area core, outer;
  bool dirty = true;
  bool built = false;             // its numbers below come from input_hash's input
  std::uint64_t input_hash = 0;
  bool has_surface = false;
  std::size_t core_points = 0;
  std::size_t observed_columns = 0;
  io::TriangleMesh core_mesh;
  Sums to, from;
  int depth = 0;
  double trim = 0.0;
  std::vector<std::vector<eval::WindowRugosity>> estimate;  // per window size, in core
  std::vector<std::vector<eval::WindowRugosity>> truth;     // the matching truth windows
  std::vector<std::size_t> truth_samples;                   // indices into the scorer's truth samples
};

// The score cache: the built tiles' numbers, keyed by the scorer's options
// (options_key: options, truth and version) and each tile's input hash, a
// binary body in the framing of every cache file (io/cache_file.hpp).
std::string write_score_cache(std::uint64_t options_key, const std::vector<Tile>& tiles);
// The tiles a cache holds, each starting from `tiles`' geometry and truth;
// nullopt for a cache of other options or of another version: score afresh. Throws Error on anything else that is not a whole,
// undamaged score cache of this grid.
std::optional<std::unordered_map<std::size_t, Tile>> read_score_cache(const std::string& file,
                                                                     std::uint64_t options_key,
                                                                     const std::vector<Tile>& tiles);

}  // namespace auvsurvey::survey::detail
