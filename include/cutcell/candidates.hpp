#pragma once
// 2D scan conversion (the paper's "Two-dimensional scan conversion" and "Additional works"):
// each triangle's section segment on every grid plane it crosses is scan-converted in that
// plane, conservatively (every cell the segment may touch, with a margin, so none is missed;
// Bresenham alone misses cells), and the cells holding the triangle's corners are added (the
// sharp-vertex case). The exact clip then drops the candidates the triangle does not reach.
#include <cutcell/buffer.hpp>
#include <cutcell/grid.hpp>
#include <cutcell/io.hpp>
#include <cutcell/threads.hpp>

#include <vector>

namespace cutcell::mesh {

// Eight bytes, since there is one a triangle in each cell it reaches (two million at 16 million
// cells): the grid has fewer than 2^31 cells (make_grid), so a cell id fits 32 bits.
struct CellTriangle {
  std::uint32_t cell;
  std::uint32_t triangle;
  bool operator<(const CellTriangle& o) const { return cell != o.cell ? cell < o.cell : triangle < o.triangle; }
  bool operator==(const CellTriangle& o) const = default;
};

// Sorted by cell, then triangle, without repeats.
Buffer<CellTriangle> find_candidates(const Grid& grid, const TriangleMesh& mesh, Threads threads);

}  // namespace cutcell::mesh
