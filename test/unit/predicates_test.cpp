#include "geometry/predicates.hpp"

#include <gtest/gtest.h>

namespace cutcell::geometry {
namespace {

TEST(Predicates, Orient2dIsExactNearDegeneracy) {
  EXPECT_EQ(orient2d(0, 0, 1, 1, 0.5, 0.5), 0);
  EXPECT_EQ(orient2d(0, 0, 1, 1, 0.5, std::nextafter(0.5, 1.0)), 1);
  // Points one ulp off a line through large coordinates: the naive formula cannot tell.
  const double b = 12.0, up = std::nextafter(b, 100.0);
  EXPECT_EQ(orient2d(b, b, 24, 24, up, b), -1);
  EXPECT_EQ(orient2d(b, b, 24, 24, b, up), 1);
  EXPECT_EQ(orient2d(0.1, 0.1, 0.7, 0.7, 0.3, 0.3), orient2d(0.3, 0.3, 0.1, 0.1, 0.7, 0.7)) << "cyclic symmetry";
}

TEST(Predicates, LinePierceIsDecidedByThePerturbationOnSharedEdges) {
  // Two triangles sharing the edge x = 0.5 (projected on (y, z) for lines along x... use d = 2).
  const Vec3 a{0, 0, 0}, b{1, 0, 0}, c{0.5, 1, 0}, d{0.5, -1, 0};
  // A line along z through (0.5, 0) lies on the shared edge a-b? It lies on edge a-b (y = 0).
  const int s1 = line_pierces_triangle(a, b, c, normal_signs(a, b, c), 2, 0.5, 0.0);
  const int s2 = line_pierces_triangle(b, a, d, normal_signs(b, a, d), 2, 0.5, 0.0);
  EXPECT_NE(std::abs(s1) + std::abs(s2), 0);
  EXPECT_EQ(std::abs(s1) + std::abs(s2), 1) << "exactly one of the two triangles owns the line";
}

TEST(Predicates, PointOnPlaneIsOnThePlusSide) {
  EXPECT_EQ(corner_side(1.0, 1.0), 1);
  EXPECT_EQ(corner_side(std::nextafter(1.0, 0.0), 1.0), -1);
}

}  // namespace
}  // namespace cutcell::geometry
