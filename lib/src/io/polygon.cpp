#include "auvsurvey/io/polygon.hpp"

#include <cmath>

namespace auvsurvey::io {
namespace {

// Crossing number of a horizontal ray from p (the even-odd rule).
bool inside_ring(const std::vector<Eigen::Vector2d>& ring, const Eigen::Vector2d& p) {
  bool inside = false;
  for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    const Eigen::Vector2d& a = ring[i];
    const Eigen::Vector2d& b = ring[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
      inside = !inside;
  }
  return inside;
}

double ring_area(const std::vector<Eigen::Vector2d>& ring) {
  double twice = 0.0;
  for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++)
    twice += ring[j].x() * ring[i].y() - ring[i].x() * ring[j].y();
  return 0.5 * std::abs(twice);
}

}  // namespace

bool PolygonArea::contains(const Eigen::Vector2d& p) const {
  if ((p.array() < min.array()).any() || (p.array() > max.array()).any()) return false;
  for (const Polygon& polygon : polygons) {
    if (polygon.outer.size() < 3 || !inside_ring(polygon.outer, p)) continue;
    bool in_hole = false;
    for (const auto& hole : polygon.holes)
      if (hole.size() >= 3 && inside_ring(hole, p)) {
        in_hole = true;
        break;
      }
    if (!in_hole) return true;
  }
  return false;
}

double PolygonArea::area() const {
  double total = 0.0;
  for (const Polygon& polygon : polygons) {
    total += ring_area(polygon.outer);
    for (const auto& hole : polygon.holes) total -= ring_area(hole);
  }
  return total;
}

}  // namespace auvsurvey::io
