#pragma once
// The 1D stage: where the surface crosses every grid line (the paper's section curves, seen on
// the lines of each plane). Walking a line over its sorted crossings gives every node state and
// edge length at once (DESIGN.md "Edge (1D)").
#include <cutcell/grid.hpp>
#include <cutcell/io.hpp>
#include <cutcell/threads.hpp>

#include <vector>

namespace cutcell::mesh {

struct Crossing {
  std::int64_t interval;  // edge index along the line: plane[d][interval] <= t < plane[d][interval+1]
  double t;               // coordinate along the line
  std::int8_t sign;       // +1 entering the solid when moving along +d, -1 leaving
  std::int8_t winding_before;  // inside state (0 or 1) of the node that starts this edge
  std::uint32_t triangle;      // the triangle crossed (for the exact path)
};

// Crossings of all lines along one axis, in CSR form: line l owns crossings[offset[l], offset[l+1]).
struct LineCrossings {
  int axis = 0;
  std::vector<std::int64_t> offset;
  std::vector<Crossing> crossings;
};

struct Crossings {
  std::array<LineCrossings, 3> lines;
  // Inside length of the edge `interval` of the line along d through nodes (n1, n2) on axes d+1, d+2.
  double edge_length(const Grid& grid, int d, std::int64_t n1, std::int64_t n2, std::int64_t interval) const;
  // Inside state (0 or 1) of node `node` on that line.
  int node_state(int d, std::int64_t line, std::int64_t node) const;
};

// Finds the crossings of every grid line with the body's triangles (triangle-based: each triangle
// visits only the lines that pierce it). Throws Error(Geometry) when a line walk finds the inside
// state leaving {0, 1} (nested shells oriented alike, or overlapping parts of one body).
Crossings compute_crossings(const Grid& grid, const Body& body, Threads threads);

}  // namespace cutcell::mesh
