#include "geometry/predicates.hpp"

#include <cutcell/geometry.hpp>

#include <gmpxx.h>
#include <gtest/gtest.h>

#include <cmath>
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

namespace cutcell::geometry {
namespace {

// Six times the signed volume of `m`'s facets in rationals, truncated to 53 bits (as the
// accumulator's value is), then divided by 6 in doubles.
double rational_volume(const TriangleMesh& m) {
  mpq_class six = 0;
  for (const auto& t : m.triangles) {
    const auto &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
    for (int k = 0; k < 3; ++k) {
      const int i = (k + 1) % 3, j = (k + 2) % 3;
      six += mpq_class(a[k]) * (mpq_class(b[i]) * mpq_class(c[j]) - mpq_class(b[j]) * mpq_class(c[i]));
    }
  }
  // mpq_get_d truncates, and so does the accumulator's to 53 bits; a subnormal result is then
  // rounded by the scaling: here too.
  if (six != 0 && std::abs(six.get_d()) < 1e-270) {
    mpq_class up;
    mpq_mul_2exp(up.get_mpq_t(), six.get_mpq_t(), 1100);
    return std::ldexp(up.get_d(), -1100) / 6;
  }
  return six.get_d() / 6;
}

// enclosed_volume sums every triple product exactly (fixed-point limbs); against rationals on
// triangles whose coordinates have any sign, full or short mantissas, exponents far apart, zeros
// and subnormals, where sums carry across limbs and cancel almost to nothing.
TEST(ExactVolume, EnclosedVolumeIsTheExactSumRoundedOnce) {
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<int> kind(0, 9), exponent(-70, 70), count(1, 40);
  std::uniform_real_distribution<double> unit(1.0, 2.0);
  const auto coordinate = [&](int spread) {
    const int k = kind(rng);
    const double sign = rng() % 2 ? -1.0 : 1.0;
    if (k == 0) return 0.0;
    if (k == 1) return sign * std::ldexp(double((std::uint64_t(1) << 53) - 1), exponent(rng) % spread - 52);  // all ones: carries
    if (k == 2) return sign * 4.9e-324 * double(1 + rng() % 1000);  // subnormal
    if (k == 3) return sign * std::ldexp(double(1 + rng() % 16), exponent(rng) % spread);  // short mantissa
    return sign * std::ldexp(unit(rng), exponent(rng) % spread);
  };
  int cancelled = 0;
  for (int n = 0; n < 3000; ++n) {
    TriangleMesh m;
    const int spread = n % 3 == 0 ? 71 : n % 3 == 1 ? 8 : 1;
    const int triangles = count(rng);
    for (int t = 0; t < triangles; ++t) {
      for (int c = 0; c < 3; ++c) m.vertices.push_back({coordinate(spread), coordinate(spread), coordinate(spread)});
      const auto v = std::uint32_t(m.vertices.size());
      m.triangles.push_back({v - 3, v - 2, v - 1});
      if (n % 5 == 0) m.triangles.push_back({v - 3, v - 1, v - 2});  // the same facet turned: its terms cancel
    }
    if (n % 7 == 0) {  // a far offset and a nearly flat facet pair: the sum cancels to a few low bits
      const Vec3 o{1e8, -3e7, 2.5e6};
      m.vertices.push_back(o);
      m.vertices.push_back(o + Vec3{1, 0, 0});
      m.vertices.push_back(o + Vec3{0, 1, 0});
      m.vertices.push_back(o + Vec3{0, 0, std::ldexp(1.0, -40)});
      const auto v = std::uint32_t(m.vertices.size());
      m.triangles.push_back({v - 4, v - 3, v - 2});
      m.triangles.push_back({v - 4, v - 2, v - 1});
      m.triangles.push_back({v - 4, v - 1, v - 3});
      m.triangles.push_back({v - 3, v - 1, v - 2});
    }
    const double want = rational_volume(m), got = enclosed_volume(m);
    cancelled += want == 0 || std::abs(want) < 1e-20;
    ASSERT_EQ(got, want) << "case " << n;
  }
  EXPECT_GT(cancelled, 0);
  // Facets of six volume 2^e for e = 64 ... 447 (a run of ones over six limbs), then 2^64 once
  // more: the carry runs through all of them.
  TriangleMesh ones;
  const auto power_facet = [&](int e) {
    const auto v = std::uint32_t(ones.vertices.size());
    ones.vertices.push_back({std::ldexp(1.0, e), 0, 0});
    ones.vertices.push_back({0, 1, 0});
    ones.vertices.push_back({0, 0, 1});
    ones.triangles.push_back({v, v + 1, v + 2});
  };
  for (int e = 64; e < 448; ++e) power_facet(e);
  power_facet(64);
  power_facet(449);  // six volume 3 * 2^448, so the volume is a power of two: a lost carry shows
  EXPECT_EQ(enclosed_volume(ones), std::ldexp(1.0, 447));
  // A tetrahedron far from the origin: exact where a double sum is not.
  TriangleMesh t;
  const Vec3 o{1e8, 1e8, 1e8};
  const double h = std::ldexp(1.0, -20);
  t.vertices = {o, o + Vec3{h, 0, 0}, o + Vec3{0, h, 0}, o + Vec3{0, 0, h}};
  t.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  EXPECT_EQ(enclosed_volume(t), h * h * h / 6);
}

}  // namespace
}  // namespace cutcell::geometry
