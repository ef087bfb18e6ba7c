#include <cutcell/error.hpp>
#include <cutcell/grid.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace cutcell {
namespace {

TEST(Grid, CellsRequestPadsAndGetsClose) {
  GridRequest r;
  r.cells = 129500;
  const Grid g = make_grid(r, {0, 0, 0}, {3, 2, 1});
  EXPECT_NEAR(double(g.cell_count()), 129500.0, 0.05 * 129500);
  for (int a = 0; a < 3; ++a) {
    EXPECT_LE(g.plane[a][1], 0.0) << "at least one cell of padding below";
    EXPECT_GE(g.plane[a][g.dims[a] - 1], (std::array{3.0, 2.0, 1.0}[a])) << "and above";
  }
}

TEST(Grid, PlaneTablesAndHalfOpenCells) {
  const Grid g = grid_from({0.5, 0, 0}, {0.25, 1, 1}, {4, 1, 1});
  EXPECT_EQ(g.cell_of(0, 0.5), 0);
  EXPECT_EQ(g.cell_of(0, 0.75), 1) << "a point on a plane belongs to the cell above";
  EXPECT_EQ(g.cell_of(0, 0.4), -1);
  EXPECT_EQ(g.cell_of(0, 1.5), 4);
}

// cell_of guesses from the spacing and corrects against the plane table: it (and the first planes
// above and at or above a coordinate, which come from it) must agree with a search of the table everywhere, on the planes, one ulp either side, between them and outside,
// on grids whose planes are rounded (origins and spacings that are not binary fractions).
TEST(Grid, CellOfAgreesWithTheSearchOfThePlaneTable) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0, 1);
  for (int trial = 0; trial < 200; ++trial) {
    const double h = std::ldexp(0.1 + unit(rng), int(rng() % 40) - 20);
    const double o = (unit(rng) - 0.5) * std::ldexp(1.0, int(rng() % 60) - 10) * h;
    const Grid g = grid_from({o, -o, o * 0.3}, {h, h * 1.1, h / 3}, {1 + std::int64_t(rng() % 300), 7, 1});
    for (int a = 0; a < 3; ++a) {
      const auto& p = g.plane[a];
      auto search = [&](double x) { return std::int64_t(std::upper_bound(p.begin(), p.end(), x) - p.begin()) - 1; };
      std::vector<double> xs{p.front() - 1e9 * h, p.back() + 1e9 * h, -0.0, 0.0, 1e300, -1e300};
      for (double q : p) xs.insert(xs.end(), {q, std::nextafter(q, -1e308), std::nextafter(q, 1e308)});
      for (int k = 0; k < 200; ++k) xs.push_back(p.front() + (unit(rng) * 1.2 - 0.1) * (p.back() - p.front()));
      for (double x : xs) {
        ASSERT_EQ(g.cell_of(a, x), search(x)) << "trial " << trial << " axis " << a << " x " << x;
        ASSERT_EQ(g.first_plane_above(a, x), std::upper_bound(p.begin(), p.end(), x) - p.begin()) << "trial " << trial << " x " << x;
        ASSERT_EQ(g.first_plane_at_or_above(a, x), std::lower_bound(p.begin(), p.end(), x) - p.begin()) << "trial " << trial << " x " << x;
      }
    }
  }
}

TEST(Grid, BadRequestsAreUsageErrors) {
  GridRequest r;
  EXPECT_THROW(make_grid(r, {0, 0, 0}, {1, 1, 1}), Error);
  r.cells = 0;
  EXPECT_THROW(make_grid(r, {0, 0, 0}, {1, 1, 1}), Error);
  GridRequest d;
  d.dx = 0.1;
  d.origin = Vec3{0.5, 0, 0};
  EXPECT_THROW(make_grid(d, {0, 0, 0}, {1, 1, 1}), Error) << "origin above the model";
  d.origin = Vec3{0, 0, 0};
  d.dims = std::array<std::int64_t, 3>{5, 20, 20};
  EXPECT_THROW(make_grid(d, {0, 0, 0}, {1, 1, 1}), Error) << "grid too small";
}

}  // namespace
}  // namespace cutcell
