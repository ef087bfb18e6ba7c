#pragma once
// mesh.ccm read back: the grid data the post-processor needs (layout in README.md "mesh.ccm").
#include <cutcell/grid.hpp>

#include <string>
#include <vector>

namespace cutcell::io {

struct CcmRecord {
  CellId cell;
  std::uint32_t body;
  std::uint32_t flags;  // bit 0: cut cell
  double vf;
  std::array<double, 6> af;
  std::uint64_t first_face;
  std::uint32_t face_count;
};

struct CcmFace {
  std::uint32_t body, facet;
  std::uint64_t first_point;
  std::uint32_t point_count;
  Vec3 vector_area;
};

struct CcmMesh {
  Grid grid;
  std::uint32_t bodies = 0;
  std::vector<std::uint8_t> type;   // per cell: 0 outer, 1 cut, 2 inner
  std::vector<std::uint16_t> body;  // per cell
  std::vector<CcmRecord> records;   // (cell, body) order
  std::vector<CcmFace> faces;
  std::vector<Vec3> points;
  // Open (solid) volume fraction of every cell: records summed, 1 for inner, 0 for outer.
  std::vector<double> open_fraction() const;
};

// Reads and checks a mesh.ccm; a file that is short, of another version or inconsistent is an
// Error(BadInput) that says what was wrong.
CcmMesh read_ccm(const std::string& path);

}  // namespace cutcell::io
