#pragma once
// Disjoint sets of indices in a parent array (each index its own parent to begin with), with path
// halving: the shells of a body, the fans round a vertex, the patches of a union, the groups of
// bodies that meet.
#include <cstdint>
#include <vector>

namespace cutcell::geometry {

inline std::uint32_t find_root(std::vector<std::uint32_t>& parent, std::uint32_t x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// Puts x's set into y's.
inline void join(std::vector<std::uint32_t>& parent, std::uint32_t x, std::uint32_t y) { parent[find_root(parent, x)] = find_root(parent, y); }

}  // namespace cutcell::geometry
