// The union's rounding of exact points (src/geometry/union.cpp): the double nearest to the exact
// value, whatever the lazy number's history, checked against exact distances to the neighbours.
#include "geometry/nearest_double.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

namespace cutcell::geometry {
namespace {

using EK = CGAL::Exact_predicates_exact_constructions_kernel;
using FT = EK::FT;
using detail::nearest_double;

// d is a double nearest to v's exact value: neither of its neighbours is closer.
::testing::AssertionResult is_nearest(const FT& v, double d) {
  const auto& e = CGAL::exact(v);
  using Q = std::decay_t<decltype(e)>;
  auto distance = [&](double x) {
    const Q diff = e - Q(x);
    return diff < 0 ? Q(0) - diff : diff;
  };
  const Q here = distance(d);
  for (double n : {std::nextafter(d, -INFINITY), std::nextafter(d, INFINITY)})
    if (distance(n) < here) return ::testing::AssertionFailure() << std::hexfloat << d << " is not nearest: " << n << " is nearer";
  return ::testing::AssertionSuccess();
}

TEST(NearestDouble, DoublesStayThemselvesAndZeroIsPositive) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1e6, 1e6);
  for (int k = 0; k < 1000; ++k) {
    const double d = u(rng);
    EXPECT_EQ(nearest_double(FT(d)), d);
  }
  EXPECT_FALSE(std::signbit(nearest_double(FT(-0.0))));
  EXPECT_FALSE(std::signbit(nearest_double(FT(1.5) - FT(1.5))));
}

TEST(NearestDouble, QuotientsRoundLikeIeeeDivision) {
  // For integers below 2^53, IEEE division is correctly rounded; with an odd divisor above 1 the
  // quotient is never halfway between two doubles, so both roundings must agree.
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<std::int64_t> num(-(std::int64_t(1) << 53), std::int64_t(1) << 53);
  std::uniform_int_distribution<std::int64_t> den(1, std::int64_t(1) << 52);
  for (int k = 0; k < 3000; ++k) {
    const double a = double(num(rng)), b = double(2 * den(rng) + 1);
    const FT q = FT(a) / FT(b);
    const double d = nearest_double(q);
    EXPECT_TRUE(is_nearest(q, d)) << a << " / " << b;
    EXPECT_EQ(d, a / b) << a << " / " << b;
  }
}

TEST(NearestDouble, HistoryDoesNotMatter) {
  // The same exact value by two routes, one of them forced to its exact value and one not: the
  // same double (CGAL::to_double rounds whatever interval the lazy number holds).
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(0.1, 10);
  for (int k = 0; k < 1000; ++k) {
    const double a = u(rng), b = u(rng), c = u(rng);
    const FT plain = FT(a) / FT(b) + FT(c) / FT(3);
    const FT roundabout = (FT(a) * FT(3) + FT(b) * FT(c)) / (FT(b) * FT(3));
    ASSERT_TRUE(roundabout == plain);  // forces the exact value of both
    const FT fresh = FT(a) / FT(b) + FT(c) / FT(3);
    const double d = nearest_double(fresh);
    EXPECT_TRUE(is_nearest(fresh, d));
    EXPECT_EQ(d, nearest_double(roundabout));
  }
}

TEST(NearestDouble, HalfwayGoesToTheLowerNeighbour) {
  for (double lo : {1.0, 3.0, -2.5, 1e-300, 12345.678}) {
    const double hi = std::nextafter(lo, INFINITY);
    const FT mid = (FT(lo) + FT(hi)) / FT(2);
    EXPECT_EQ(nearest_double(mid), lo);
    EXPECT_TRUE(is_nearest(mid, lo));
    EXPECT_EQ(nearest_double(mid + (FT(hi) - FT(lo)) / FT(1024)), hi);  // just above halfway
  }
}

TEST(NearestDouble, ConstructedIntersectionPoints) {
  // What the union rounds: points the exact kernel constructs, here segments cut by planes.
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-100, 100);
  int points = 0;
  for (int k = 0; k < 500; ++k) {
    const EK::Segment_3 s({u(rng), u(rng), u(rng)}, {u(rng), u(rng), u(rng)});
    const EK::Plane_3 h(EK::Point_3(u(rng), u(rng), u(rng)), EK::Vector_3(u(rng), u(rng), u(rng)));
    const auto x = CGAL::intersection(s, h);
    if (!x) continue;
    const auto* p = boost::get<EK::Point_3>(&*x);  // CGAL 5.5: a boost::variant
    if (!p) continue;
    ++points;
    for (int a = 0; a < 3; ++a) EXPECT_TRUE(is_nearest((*p)[a], nearest_double((*p)[a])));
  }
  EXPECT_GT(points, 50);
}

}  // namespace
}  // namespace cutcell::geometry
