#pragma once
// The exact path: the same cell computation as the fast path (same symbolic clipping, so the same
// topology), with every constructed point, length, area and volume in exact rational arithmetic
// (GMP), rounded once at the end. It serves two purposes: recomputing the cells the fast path
// flags, and --verify-exact, which compares the two paths cell by cell.
#include <cutcell/crossings.hpp>
#include <cutcell/fractions.hpp>

#include <memory>
#include <string>
#include <vector>

namespace cutcell::exact {

struct CellValues {
  double vf = 0;
  std::array<double, 6> af{};
};

class ExactCells {
 public:
  ExactCells(const Grid& grid, const Body& body, const mesh::Crossings& crossings, const Buffer<mesh::CellTriangle>& candidates);
  ~ExactCells();
  // The values of `cells` (in increasing order, no repeats), on up to `threads` threads; the
  // same for any count.
  std::vector<CellValues> compute(const std::vector<CellId>& cells, Threads threads) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Replaces the values of flagged cells by exact ones, and the shared faces of their neighbours
// by the same exact values (so a face keeps one value). Returns how many cells were recomputed.
std::size_t recompute_flagged(const Grid& grid, const Body& body, const mesh::Crossings& crossings, mesh::BodyCells& cells, Threads threads);

struct Deviation {
  CellId cell;
  int body;
  std::string quantity;  // "vf" or "af[d]"
  double fast, exact;
};

struct VerifyReport {
  std::string method;  // "exact" or "nef"
  std::size_t cells = 0;
  double max_vf = 0, max_af = 0;  // largest |fast - exact|
  std::size_t classification_mismatches = 0;
  std::vector<Deviation> over_tolerance;
  double seconds = 0;
};

// Compares every cut cell of the body on both paths and adds to `report`.
void verify_exact(const Grid& grid, const Body& body, const mesh::Crossings& crossings, const mesh::BodyCells& cells, double tolerance,
                  Threads threads, VerifyReport& report);
// Compares every cut cell with a CGAL Nef polyhedron intersection of the cell box and the solid.
void verify_nef(const Grid& grid, const Body& body, const mesh::BodyCells& cells, double tolerance, VerifyReport& report);

}  // namespace cutcell::exact
