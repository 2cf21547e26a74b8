#pragma once
// What evaluate() and evaluate_map_set() share (internal), so that the two
// give the same result from the same numbers.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <unordered_set>
#include <utility>
#include <vector>

#include "auvsurvey/eval/evaluate.hpp"

namespace auvsurvey::eval::detail {

// XY cells that hold a point, grown by one cell, for --observed-only.
class ObservedCells {
 public:
  ObservedCells(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector2d& origin, double cell)
      : origin_(origin), cell_(cell) {
    for (const auto& p : points) {
      const auto [i, j] = index(p);
      for (long di = -1; di <= 1; ++di)
        for (long dj = -1; dj <= 1; ++dj) cells_.insert(key(i + di, j + dj));
    }
  }
  bool contains(const Eigen::Vector3d& p) const {
    const auto [i, j] = index(p);
    return cells_.count(key(i, j)) != 0;
  }

 private:
  std::pair<long, long> index(const Eigen::Vector3d& p) const {
    return {std::lround(std::floor((p.x() - origin_.x()) / cell_)), std::lround(std::floor((p.y() - origin_.y()) / cell_))};
  }
  static std::uint64_t key(long i, long j) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(i)) << 32) | static_cast<std::uint32_t>(j);
  }
  Eigen::Vector2d origin_;
  double cell_;
  std::unordered_set<std::uint64_t> cells_;
};

void validate_options(const EvaluationOptions& options);

inline bool in_polygon(const EvaluationOptions& options, const Eigen::Vector3d& p) {
  return !options.polygon || options.polygon->contains(p.head<2>());
}

// The warning for survey points left out beyond near_box().
void warn_far_points(std::size_t far_points, std::size_t points, const NearBox& box, const Eigen::Vector3d& first);

// The ground truth's samples (and their normals) inside the area and the
// polygon, in draw order, before --observed-only.
void sample_truth(const io::TriangleMesh& truth, const Area& area, const EvaluationOptions& options,
                  std::mt19937_64& rng, std::vector<Eigen::Vector3d>& samples, std::vector<Eigen::Vector3d>& normals);

// StageError where fewer than 3 truth samples are left to measure against.
void require_truth_samples(std::size_t samples, const EvaluationOptions& options);

// Distances to and from the truth into the result (the samples too with
// keep_samples).
void put_distances(EvaluationResult& result, const EvaluationOptions& options,
                   const std::vector<Eigen::Vector3d>& estimate_samples, const std::vector<double>& to_truth,
                   const std::vector<Eigen::Vector3d>& truth_samples, const std::vector<double>& from_truth);

// The comparison of one window size, from the estimate's and the truth's
// whole grid of windows (a map set's evaluation tallies its bands of tiles
// the same way).
void put_rugosity(EvaluationResult& result, const EvaluationOptions& options, double size,
                  const std::vector<WindowRugosity>& estimate, const std::vector<WindowRugosity>& reference);

Eigen::Vector3d rpy(const Eigen::Matrix3d& r);

}  // namespace auvsurvey::eval::detail
