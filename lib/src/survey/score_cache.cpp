// The score cache of a tiled score (score_tiles.hpp).

#include <cmath>
#include <cstring>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/cache_file.hpp"
#include "binary.hpp"
#include "score_tiles.hpp"

namespace auvsurvey::survey::detail {

namespace {

// The cache's framing is io/cache_file.hpp's: "# auvsurvey score cache 3",
// the binary body, the checksum line. Versions 1 and 2 began
// "auvsurvey-score-cache " (2 ended in a binary checksum, 1 in none): such a
// cache, as any of another version, is scored afresh and written anew.
constexpr int kCacheVersion = 3;
constexpr const char* kOlderFirstLine = "auvsurvey-score-cache ";
constexpr std::size_t kWindowBytes = 14 * 8;

void put_window(Bytes& out, const eval::WindowRugosity& w) {
  out.put(w.size);
  out.put(static_cast<std::uint64_t>(w.column));
  out.put(static_cast<std::uint64_t>(w.row));
  out.put(w.center);
  out.put(w.surface_area);
  out.put(w.xy_area);
  out.put(w.plane_area);
  out.put(w.plane_normal);
  out.put(w.coverage);
  out.put(w.rugosity);
  out.put(w.xy_rugosity);
}
eval::WindowRugosity get_window(ByteReader& in) {
  eval::WindowRugosity w;
  w.size = in.get<double>();
  w.column = in.get<std::uint64_t>();
  w.row = in.get<std::uint64_t>();
  in.get(w.center);
  w.surface_area = in.get<double>();
  w.xy_area = in.get<double>();
  w.plane_area = in.get<double>();
  in.get(w.plane_normal);
  w.coverage = in.get<double>();
  w.rugosity = in.get<double>();
  w.xy_rugosity = in.get<double>();
  return w;
}

}  // namespace

std::string write_score_cache(std::uint64_t options_key, const std::vector<Tile>& tiles) {
  Bytes out;
  out.put(options_key);
  std::uint64_t built = 0;
  for (const auto& t : tiles) built += t.built ? 1 : 0;
  out.put(built);
  for (std::size_t index = 0; index < tiles.size(); ++index) {
    const Tile& t = tiles[index];
    if (!t.built) continue;
    out.put(static_cast<std::uint64_t>(index));
    out.put(t.input_hash);
    out.put(static_cast<std::uint8_t>(t.has_surface));
    out.put(static_cast<std::uint64_t>(t.core_points));
    out.put(static_cast<std::int32_t>(t.depth));
    out.put(t.trim);
    for (const Sums* sums : {&t.to, &t.from}) {
      out.put(static_cast<std::uint64_t>(sums->n));
      out.put(sums->sum);
      out.put(sums->sq);
      out.put(sums->max);
    }
    out.put(static_cast<std::uint64_t>(t.core_mesh.vertices.size()));
    for (const auto& v : t.core_mesh.vertices) out.put(v);
    out.put(static_cast<std::uint64_t>(t.core_mesh.faces.size()));
    for (const auto& f : t.core_mesh.faces) out.put(f);
    out.put(static_cast<std::uint64_t>(t.estimate.size()));
    for (const auto& windows : t.estimate) {
      out.put(static_cast<std::uint64_t>(windows.size()));
      for (const auto& w : windows) put_window(out, w);
    }
  }
  // The checksum line catches a flipped bit or a torn write before any of it is believed.
  return io::frame_cache("score", kCacheVersion, out.text());
}

std::optional<std::unordered_map<std::size_t, Tile>> read_score_cache(const std::string& file,
                                                                     std::uint64_t options_key,
                                                                     const std::vector<Tile>& tiles) {
  const std::optional<std::string> body = io::cache_body(file, "score", kCacheVersion, "", kOlderFirstLine);
  if (!body) return std::nullopt;  // another version: score afresh
  const std::string& bytes = *body;
  ByteReader in(bytes, 0);
  if (in.get<std::uint64_t>() != options_key) return std::nullopt;  // other options, truth or version
  std::unordered_map<std::size_t, Tile> loaded;
  const std::size_t n = in.count(16);
  for (std::size_t e = 0; e < n; ++e) {
    const auto index = in.get<std::uint64_t>();
    if (index >= tiles.size()) throw Error("score cache: tile " + std::to_string(index) + " beyond the grid");
    Tile t = tiles[index];  // geometry and truth from this run
    t.input_hash = in.get<std::uint64_t>();
    t.built = true;
    t.has_surface = in.get<std::uint8_t>() != 0;
    t.core_points = in.get<std::uint64_t>();
    t.depth = in.get<std::int32_t>();
    t.trim = in.get<double>();
    if (!std::isfinite(t.trim) || t.depth < 0 || t.depth > 64)
      throw Error("score cache: a tile's trim distance or Poisson depth is out of its range");
    for (Sums* sums : {&t.to, &t.from}) {
      sums->n = in.get<std::uint64_t>();
      sums->sum = in.get<double>();
      sums->sq = in.get<double>();
      sums->max = in.get<double>();
      // Distances: never negative, never more than n times the largest.
      if (!(sums->sum >= 0.0 && sums->sq >= 0.0 && sums->max >= 0.0) || !std::isfinite(sums->sum) ||
          !std::isfinite(sums->sq) || !std::isfinite(sums->max) ||
          sums->sum > static_cast<double>(sums->n) * sums->max * (1.0 + 1e-9) + 1e-300)
        throw Error("score cache: a tile's distance sums are out of their range");
    }
    t.core_mesh.vertices.resize(in.count(sizeof(Eigen::Vector3d)));
    for (auto& v : t.core_mesh.vertices) {
      in.get(v);
      if (!v.allFinite()) throw Error("score cache: a vertex is not finite");
    }
    t.core_mesh.faces.resize(in.count(sizeof(t.core_mesh.faces[0])));
    for (auto& f : t.core_mesh.faces) {
      in.get(f);
      for (int c = 0; c < 3; ++c)
        if (f[c] < 0 || static_cast<std::size_t>(f[c]) >= t.core_mesh.vertices.size())
          throw Error("score cache: a face names a vertex the tile lacks");
    }
    if (in.count(8) != t.estimate.size()) throw Error("score cache: window sizes differ");
    for (std::size_t k = 0; k < t.estimate.size(); ++k) {
      t.estimate[k].resize(in.count(kWindowBytes));
      // A tile without a surface has no windows of its own.
      if (!t.estimate[k].empty() && t.estimate[k].size() != t.truth[k].size())
        throw Error("score cache: windows differ from the truth's");
      for (auto& w : t.estimate[k]) w = get_window(in);
    }
    loaded[index] = std::move(t);
  }
  if (!in.done()) throw Error("score cache: bytes after the last tile");
  return loaded;
}

}  // namespace auvsurvey::survey::detail
