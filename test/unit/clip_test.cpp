#include <cutcell/candidates.hpp>
#include <cutcell/clip.hpp>
#include <cutcell/grid.hpp>

#include "geometry/predicates.hpp"
#include "shapes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace cutcell {
namespace {

// The clip stage gives each triangle room for most_clipped_corners points in every cell: the
// bound must hold for every cell the clip gives a polygon in, with corners on planes, and be
// reached (a bound of nine everywhere would hold too, and cost the memory it is there to save).
TEST(Clip, NoTriangleGetsMoreCornersInACellThanItsBound) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(0, 1);
  const Grid g = grid_from({0, 0, 0}, {0.25, 0.25, 0.25}, {8, 8, 8});
  auto coordinate = [&] { return rng() % 3 == 0 ? 0.25 * double(1 + rng() % 7) : 0.1 + 1.8 * unit(rng); };  // a third on planes
  std::array<std::size_t, 10> reached{};
  for (int trial = 0; trial < 4000; ++trial) {
    const double size = std::ldexp(1.0, -int(rng() % 4));  // from cell size to the whole grid
    const Vec3 c{coordinate(), coordinate(), coordinate()};
    TriangleMesh m;
    for (int k = 0; k < 3; ++k) {
      Vec3 v = c;
      for (int a = 0; a < 3; ++a)
        if (rng() % 4) v[a] = std::clamp(c[a] + size * (unit(rng) - 0.5), 0.01, 1.99);
      m.vertices.push_back(v);
    }
    m.triangles = {{0, 1, 2}};
    m.facet = {1};
    mesh::prepare_normal_signs(m, 1);
    if (m.normal_sign[0] == std::array<std::int8_t, 3>{0, 0, 0}) continue;  // degenerate
    const auto t = mesh::TriangleView::of(m, 0);
    const std::size_t bound = mesh::most_clipped_corners(g, t);
    ASSERT_LE(bound, 9u);
    mesh::ClippedPolygon poly, scratch;
    std::size_t most = 0;
    for (std::int64_t i = 0; i < 8; ++i)
      for (std::int64_t j = 0; j < 8; ++j)
        for (std::int64_t k = 0; k < 8; ++k)
          if (mesh::clip_triangle_to_cell(g, t, {i, j, k}, poly, scratch)) {
            ASSERT_LE(poly.vertices.size(), bound) << "trial " << trial << " cell " << i << "," << j << "," << k;
            most = std::max(most, poly.vertices.size());
          }
    ++reached[bound - most];
  }
  EXPECT_GT(reached[0], 1000u) << "the bound is reached by many triangles";
}

// The side of a plane read off an edge point's rounded coordinate agrees with the exact predicate
// whenever it answers, for planes a few units of round-off from the point (where a bound too
// tight would answer wrongly) and for edges of mixed magnitudes.
TEST(Clip, EdgePointSideFromItsValueAgreesWithTheExactPredicate) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(-1, 1);
  std::size_t answered = 0, near = 0;
  for (int trial = 0; trial < 200000; ++trial) {
    Vec3 v0, v1;
    for (int a = 0; a < 3; ++a)
      v0[a] = std::ldexp(unit(rng), int(rng() % 20) - 10) + 100 * double(rng() % 3), v1[a] = std::ldexp(unit(rng), int(rng() % 20) - 10);
    const int a = int(rng() % 3), q = (a + 1 + int(rng() % 2)) % 3;
    if (v0[a] == v1[a]) continue;
    const double s = 0.5 + 0.5 * unit(rng);
    const double A = v0[a] + s * (v1[a] - v0[a]);
    if (!(std::min(v0[a], v1[a]) < A && A < std::max(v0[a], v1[a]))) continue;
    mesh::TriangleView t{{&v0, &v1, &v0}, {0, 1, 2}, {0, 0, 0}};
    const double value = mesh::edge_point(t, 0, a, A)[q];
    double Q = value;
    const int steps = int(rng() % 64) - 32;
    for (int k = 0; k < std::abs(steps); ++k) Q = std::nextafter(Q, steps > 0 ? INFINITY : -INFINITY);
    const int quick = mesh::edge_point_side_by_value(v0, v1, value, q, Q);
    if (quick == 0) continue;
    ++answered;
    near += std::abs(steps) < 32;
    ASSERT_EQ(quick, geometry::edge_point_side(v0, v1, a, A, q, Q)) << "trial " << trial;
  }
  EXPECT_GT(answered, 20000u);
  EXPECT_GT(near, 5000u) << "planes within a few units of round-off are tested (" << near << " of " << answered << ")";
}

// The scan conversion's candidates: strictly sorted by cell, then triangle, the same for any
// number of threads, and every cell a triangle reaches (by the exact clip) among them. The grids
// have more than 2^8 cells, so the pairs go through several buckets with bits left to sort; on the
// coarse one the triangles' blocks of cells have at most 64 (their cells are a mask's bits), on the
// fine one most have more (a list of cells, sorted).
class Candidates : public ::testing::TestWithParam<double> {};

TEST_P(Candidates, SortedConservativeAndTheSameForAnyThreads) {
  const Body body = test::make_body(test::transformed(test::torus({0, 0, 0}, 1.0, 0.35, 12, 20), test::rotation({1, 2, 3}, 0.7), {0.01, -0.02, 0.03}));
  TriangleMesh mesh = body.mesh;
  mesh::prepare_normal_signs(mesh, 1);
  const double scale = GetParam();
  const auto cells = [&](double span, double h) { return std::int64_t(std::ceil(span / (h * scale))); };
  const Grid g = grid_from({-1.6, -1.6, -1.6}, {0.13 * scale, 0.11 * scale, 0.17 * scale}, {cells(3.25, 0.13), cells(3.3, 0.11), cells(3.23, 0.17)});
  std::size_t small_blocks = 0;
  for (std::uint32_t t = 0; t < mesh.triangles.size(); ++t) {
    std::int64_t block = 1;
    for (int a = 0; a < 3; ++a) {
      const auto& tri = mesh.triangles[t];
      const auto [least, most] = std::minmax({mesh.vertices[tri[0]][a], mesh.vertices[tri[1]][a], mesh.vertices[tri[2]][a]});
      block *= g.cell_of(a, most) - g.cell_of(a, least) + 1;
    }
    small_blocks += block <= 64;
  }
  if (scale == 1) EXPECT_GT(small_blocks, 9 * mesh.triangles.size() / 10) << "most blocks are small on the coarse grid";
  else EXPECT_LT(small_blocks, mesh.triangles.size() / 10) << "most blocks are large on the fine grid";
  const auto one = mesh::find_candidates(g, mesh, 1);
  ASSERT_GT(one.size(), 1000u);
  for (std::size_t i = 1; i < one.size(); ++i) ASSERT_TRUE(one[i - 1] < one[i]) << "pair " << i << " out of order";
  for (int threads : {2, 3}) {
    const auto many = mesh::find_candidates(g, mesh, threads);
    ASSERT_EQ(many.size(), one.size());
    EXPECT_TRUE(std::equal(one.begin(), one.end(), many.begin())) << threads << " threads";
  }
  mesh::ClippedPolygon poly, scratch;
  std::size_t reached = 0;
  for (std::uint32_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto view = mesh::TriangleView::of(mesh, t);
    // The cells of its box and one more on each side: no cell farther away can hold a point of it.
    std::array<std::int64_t, 3> from{}, to{};
    for (int a = 0; a < 3; ++a) {
      const auto [least, most] = std::minmax({(*view.corner[0])[a], (*view.corner[1])[a], (*view.corner[2])[a]});
      from[a] = std::max<std::int64_t>(0, g.cell_of(a, least) - 1), to[a] = std::min(g.dims[a] - 1, g.cell_of(a, most) + 1);
    }
    for (std::int64_t k = from[2]; k <= to[2]; ++k)
      for (std::int64_t j = from[1]; j <= to[1]; ++j)
        for (std::int64_t i = from[0]; i <= to[0]; ++i) {
          if (!mesh::clip_triangle_to_cell(g, view, {i, j, k}, poly, scratch)) continue;
          ++reached;
          const mesh::CellTriangle pair{std::uint32_t(g.cell_id(i, j, k)), t};
          ASSERT_TRUE(std::binary_search(one.begin(), one.end(), pair)) << "triangle " << t << " reaches cell " << i << "," << j << "," << k;
        }
  }
  EXPECT_GE(one.size(), reached);
  EXPECT_LT(one.size(), 2 * reached) << "the scan stays close to the cells reached";
}

INSTANTIATE_TEST_SUITE_P(CoarseAndFine, Candidates, ::testing::Values(1.0, 0.25));

}  // namespace
}  // namespace cutcell
