#include <cutcell/error.hpp>
#include <cutcell/grid.hpp>

#include <gtest/gtest.h>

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
