#include "geometry/predicates.hpp"

#include <gmpxx.h>
#include <gtest/gtest.h>

#include <random>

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

// orient2d decides degenerate cases without GMP when the products are exact; against rationals on
// collinear and nearly collinear points whose differences and products are exact, inexact, or
// exact only on one side.
TEST(Predicates, Orient2dMatchesRationalsOnDegenerateInput) {
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> small(-4, 4);
  const double scales[] = {1.0, 0.1, 1.0 / 3, 1e10, 0.5, 3.0e-3};
  const double offsets[] = {0.0, 1e8, 0.3, -7.25};
  int zero = 0, nonzero = 0;
  for (int n = 0; n < 200000; ++n) {
    const double s = scales[n % 6], o = offsets[(n / 6) % 4];
    const double ax = o + small(rng) * s, ay = o + small(rng) * s;
    const int dx = small(rng), dy = small(rng);
    const int t = small(rng);
    const double bx = ax + dx * s, by = ay + dy * s;
    double cx = ax + t * dx * s, cy = ay + t * dy * s;  // on the line in real numbers
    if (n % 5 == 1) cy = std::nextafter(cy, 1e300);
    if (n % 5 == 2) cx = std::nextafter(cx, -1e300);
    const mpq_class det = (mpq_class(bx) - ax) * (mpq_class(cy) - ay) - (mpq_class(by) - ay) * (mpq_class(cx) - ax);
    ASSERT_EQ(orient2d(ax, ay, bx, by, cx, cy), sgn(det)) << n;
    ++(sgn(det) ? nonzero : zero);
  }
  EXPECT_GT(zero, 20000);
  EXPECT_GT(nonzero, 20000);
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
