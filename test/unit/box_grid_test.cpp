// The self-intersection test's broad phase against every pair compared: each pair of boxes that
// meet (touching ones too) comes out exactly once, whatever cubes the boxes span.
#include "geometry/box_grid.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <utility>
#include <vector>

namespace cutcell::geometry::detail {
namespace {

using Pairs = std::vector<std::pair<std::uint32_t, std::uint32_t>>;

bool meet(const FloatBox& a, const FloatBox& b) {
  for (int k = 0; k < 3; ++k)
    if (a.hi[k] < b.lo[k] || b.hi[k] < a.lo[k]) return false;
  return true;
}

Pairs every_pair(const std::vector<FloatBox>& boxes, const std::vector<std::uint8_t>* wanted, const std::vector<std::uint32_t>* sets = nullptr) {
  Pairs out;
  for (std::uint32_t i = 0; i < boxes.size(); ++i)
    for (std::uint32_t j = i + 1; j < boxes.size(); ++j)
      if (meet(boxes[i], boxes[j]) && (!wanted || (*wanted)[i] || (*wanted)[j]) && (!sets || (*sets)[i] == 0 || (*sets)[i] != (*sets)[j]))
        out.push_back({i, j});
  return out;
}

Pairs grid_pairs(const BoxGrid& grid, const std::vector<std::uint8_t>* wanted, const std::vector<std::uint32_t>* sets = nullptr) {
  Pairs out;
  BoxGrid::Room room;
  for (std::size_t r = 0; r < grid.runs(); ++r)
    grid.pairs_in_run(r, wanted, room, [&](std::uint32_t i, std::uint32_t j) { out.push_back({i, j}); }, sets);
  std::sort(out.begin(), out.end());  // duplicates stay, and fail the comparison
  return out;
}

// Boxes on a lattice of quarters, so that many touch along faces, edges and corners: mostly small
// ones, some long along one axis or two (a fan's triangles), flat and point-like ones, and a few
// across everything.
std::vector<FloatBox> lattice_boxes(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> corner(0, 80), small(0, 4), shape(0, 19);
  std::vector<FloatBox> boxes;
  for (std::size_t b = 0; b < n; ++b) {
    FloatBox box;
    const int kind = shape(rng);
    for (int k = 0; k < 3; ++k) {
      int lo = corner(rng), size = small(rng);
      if (kind == 0 && k == 0) size = 40;                   // long along x
      if (kind == 1 && k < 2) size = 30;                    // long along x and y
      if (kind == 2 && k == 2) size = 0;                    // flat
      if (kind == 3) size = 0;                              // a point
      if (kind == 4 && b % 50 == 0) lo = 0, size = 100;     // across everything
      box.lo[k] = float(lo) / 4, box.hi[k] = float(lo + size) / 4;
    }
    boxes.push_back(box);
  }
  return boxes;
}

TEST(BoxGrid, FindsEveryPairOfMeetingBoxesOnce) {
  for (const unsigned seed : {1u, 2u, 3u}) {
    const auto boxes = lattice_boxes(3000, seed);
    const BoxGrid grid(boxes);
    ASSERT_GT(grid.runs(), 100u) << "a grid of few cubes would not test the cubes' rule";
    EXPECT_TRUE(grid.worth_it());
    const Pairs want = every_pair(boxes, nullptr);
    ASSERT_GT(want.size(), 3000u);
    EXPECT_EQ(grid_pairs(grid, nullptr), want) << "seed " << seed;
    std::vector<std::uint8_t> wanted(boxes.size(), 0);
    for (std::size_t b = 0; b < wanted.size(); b += 7) wanted[b] = 1;
    EXPECT_EQ(grid_pairs(grid, &wanted), every_pair(boxes, &wanted)) << "seed " << seed << ", wanted";
    // Sets: the pairs within a set other than 0 are left out (a third of the boxes in none, the
    // rest in 0 .. 5 sets, the largest number a set can have among them).
    std::vector<std::uint32_t> sets(boxes.size(), 0);
    for (std::size_t b = 0; b < sets.size(); ++b) sets[b] = b % 3 == 0 ? 0 : b % 3 == 1 ? std::uint32_t(1 + b % 5) : (std::uint32_t(1) << 31) - 1 - b % 2;
    const Pairs apart = every_pair(boxes, nullptr, &sets);
    ASSERT_LT(apart.size(), want.size());
    EXPECT_EQ(grid_pairs(grid, nullptr, &sets), apart) << "seed " << seed << ", sets";
    EXPECT_EQ(grid_pairs(grid, &wanted, &sets), every_pair(boxes, &wanted, &sets)) << "seed " << seed << ", wanted, sets";
  }
}

// The parts that threads claim cover every run once, in order, for any number of parts.
TEST(BoxGrid, PartsCoverEveryRunOnce) {
  const auto boxes = lattice_boxes(3000, 5);
  const BoxGrid grid(boxes);
  for (const std::size_t n : {1u, 2u, 3u, 16u, 1000u, 100000u}) {
    const auto bounds = grid.part_bounds(n);
    ASSERT_EQ(bounds.size(), n + 1);
    EXPECT_EQ(bounds.front(), 0u);
    EXPECT_EQ(bounds.back(), grid.runs()) << n << " parts";
    EXPECT_TRUE(std::is_sorted(bounds.begin(), bounds.end())) << n << " parts";
  }
  const auto two = grid.part_bounds(2);
  EXPECT_GT(two[1], 0u);  // the work is shared, not all in one part
  EXPECT_LT(two[1], grid.runs());
}

// Small boxes crowded into a few cubes by a few boxes across a model 1,000 times their size: the
// grid is not worth it (self_intersections then takes CGAL's box intersection).
TEST(BoxGrid, ADenseClusterInALargeModelIsNotWorthIt) {
  auto boxes = lattice_boxes(3000, 4);
  for (auto& b : boxes)
    for (int k = 0; k < 3; ++k) b.lo[k] /= 100, b.hi[k] /= 100;  // all within 0.25 of the origin
  for (int k = 0; k < 4; ++k) boxes.push_back(FloatBox{{0, 0, 0}, {250, 250, 250}});
  const BoxGrid grid(boxes);
  EXPECT_FALSE(grid.worth_it());
  EXPECT_EQ(grid_pairs(grid, nullptr), every_pair(boxes, nullptr));  // still right, only slow
}

TEST(BoxGrid, BoxesAllAtOnePointAllMeet) {
  const std::vector<FloatBox> boxes(40, FloatBox{{1, 2, 3}, {1, 2, 3}});
  const BoxGrid grid(boxes);
  EXPECT_EQ(grid_pairs(grid, nullptr).size(), 40u * 39 / 2);
  const std::vector<FloatBox> none;
  EXPECT_TRUE(grid_pairs(BoxGrid(none), nullptr).empty());
}

}  // namespace
}  // namespace cutcell::geometry::detail
