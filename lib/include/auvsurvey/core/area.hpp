#pragma once
// The area a survey, a plan, a grid or a score covers: an axis-aligned XY
// rectangle, world metres. One type for every stage (planning's patterns and
// planners, metrics' grids, eval's scores).

#include <Eigen/Core>

namespace auvsurvey {

struct Area {
  Eigen::Vector2d min = Eigen::Vector2d::Zero();
  Eigen::Vector2d max = Eigen::Vector2d::Zero();
  bool contains(double x, double y) const { return x >= min.x() && x <= max.x() && y >= min.y() && y <= max.y(); }
  double width() const { return max.x() - min.x(); }
  double height() const { return max.y() - min.y(); }
};

}  // namespace auvsurvey
