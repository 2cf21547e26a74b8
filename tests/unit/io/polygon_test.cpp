// Survey-area polygons (io/polygon.hpp): inside means inside an outer ring
// and outside its holes, over every polygon of the area.
#include <gtest/gtest.h>

#include "auvsurvey/io/polygon.hpp"

using namespace auvsurvey;

namespace {

io::PolygonArea square_with_hole_and_triangle() {
  io::PolygonArea a;
  io::Polygon square;
  square.outer = {{0, 0}, {4, 0}, {4, 3}, {0, 3}};
  square.holes = {{{1, 1}, {2, 1}, {2, 2}, {1, 2}}};
  io::Polygon triangle;
  triangle.outer = {{10, 0}, {12, 0}, {11, 2}};
  a.polygons = {square, triangle};
  a.min = {0, 0};
  a.max = {12, 3};
  return a;
}

}  // namespace

TEST(PolygonArea, InsideTheRingsAndOutsideTheHoles) {
  const io::PolygonArea a = square_with_hole_and_triangle();
  EXPECT_TRUE(a.contains({0.5, 0.5}));
  EXPECT_TRUE(a.contains({3.9, 2.9}));
  EXPECT_FALSE(a.contains({1.5, 1.5}));  // the hole
  EXPECT_TRUE(a.contains({11.0, 1.0}));
  EXPECT_FALSE(a.contains({10.2, 1.5}));  // beside the triangle's slope
  EXPECT_FALSE(a.contains({6.0, 1.0}));   // between the polygons
  EXPECT_FALSE(a.contains({-0.1, 1.0}));
  EXPECT_DOUBLE_EQ(a.area(), 12.0 - 1.0 + 2.0);
}

// A concave ring: the notch of a U is outside.
TEST(PolygonArea, ConcaveRings) {
  io::PolygonArea a;
  io::Polygon u;
  u.outer = {{0, 0}, {3, 0}, {3, 3}, {2, 3}, {2, 1}, {1, 1}, {1, 3}, {0, 3}};
  a.polygons = {u};
  a.min = {0, 0};
  a.max = {3, 3};
  EXPECT_TRUE(a.contains({0.5, 2.5}));
  EXPECT_TRUE(a.contains({2.5, 2.5}));
  EXPECT_FALSE(a.contains({1.5, 2.0}));
  EXPECT_TRUE(a.contains({1.5, 0.5}));
  EXPECT_DOUBLE_EQ(a.area(), 9.0 - 2.0);
}
