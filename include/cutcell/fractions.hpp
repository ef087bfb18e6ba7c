#pragma once
// Cut cells of one body: clipping of the candidate cells (body faces) and the fractions by
// dimension, edges -> faces -> cells, so that a face shared by two cells has one value
// (DESIGN.md "Fractions by dimension"), with the wall rule for surfaces lying on grid planes.
#include <cutcell/buffer.hpp>
#include <cutcell/candidates.hpp>
#include <cutcell/crossings.hpp>
#include <cutcell/grid.hpp>
#include <cutcell/io.hpp>

#include <type_traits>
#include <vector>

namespace cutcell::mesh {

// A triangle clipped by a cell box: convex, oriented like its triangle (outward). 40 bytes: its
// cell is the record whose face range holds it (CutCell::first_face, face_count), its facet
// number the mesh's (TriangleMesh::facet[triangle]); stored as well, they made it 56.
struct BodyFace {
  std::uint64_t first_point;  // into BodyCells::points
  Vec3 vector_area;           // sum over the polygon of p x q / 2
  std::uint32_t triangle;     // index in the body's mesh
  std::uint32_t point_count;
};
static_assert(sizeof(BodyFace) == 40);

// No member initialisers (trivial), so that BodyCells::cells is sized without a write: the
// finishing threads write every field side by side. A value-initialising resize zeroed the records
// on one thread first, and their pages' first-touch faults with them (48 MB, a tenth of a second,
// at 16 million cells).
struct CutCell {
  CellId cell;
  double vf;                  // volume fraction
  std::array<double, 6> af;   // face area fractions x-, x+, y-, y+, z-, z+
  double closure;             // |sum_f A_f n_f + sum_bf S_bf| / h^2, zero up to round-off
  std::uint64_t first_face;   // into BodyCells::faces
  std::uint32_t face_count;
  // False when the cell holds only walls (body faces lying in its own faces) or slivers of zero
  // area: then it is a plain full or empty cell (vf snapped to 1 or 0).
  bool cut;
  // The fast path's round-off may be large relative to the volume here (the volume is a small
  // difference of large terms: a sliver). Such cells are recomputed on the exact path.
  bool flagged;
  // A degenerate position in the cell (vertex on a plane, edge on a line, ...) needed the exact
  // stage of a predicate; the decision is exact, so the values need no recomputation.
  bool exact_decisions;
};
static_assert(std::is_trivially_default_constructible_v<CutCell>);

struct BodyCells {
  int body = 0;
  Buffer<CutCell> cells;       // sorted by cell id
  Buffer<BodyFace> faces;      // grouped by cell, in cell order: the records' ranges, one after another
  // Face f's corners are points[f.first_point, f.first_point + f.point_count). Each clip chunk
  // has its own stretch, sized for the most its candidates can give: the rest of a stretch is
  // never written (and never read), so the array is larger than its used part.
  Buffer<Vec3> points;
  Buffer<CellTriangle> candidates;  // cell-triangle pairs the scan conversion proposed
};

// Runs on up to `threads` threads; the result does not depend on their number.
BodyCells compute_body_cells(const Grid& grid, const Body& body, const Crossings& crossings, Threads threads);

// Face area fraction of a face of a cell that is not a cut cell: the plain voxel value.
inline double voxel_face_fraction(bool inside_here, bool inside_there) { return inside_here && inside_there ? 1.0 : 0.0; }

}  // namespace cutcell::mesh
