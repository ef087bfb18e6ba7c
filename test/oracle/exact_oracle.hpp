#pragma once
// An independent exact computation of one cell: CGAL clips the whole solid by the cell box with
// the exact kernel (Epeck) and we measure the result. Slow (milliseconds per cell), so the tests
// sample cells; it shares no code with the mesher.
#include <cutcell/grid.hpp>
#include <cutcell/io.hpp>

#include <array>
#include <memory>

namespace cutcell::test {

struct OracleCell {
  double vf;
  std::array<double, 6> af;
};

class ExactOracle {
 public:
  explicit ExactOracle(const TriangleMesh& mesh);
  ~ExactOracle();
  OracleCell cell(const Grid& grid, CellId id) const;
  // Whether the point lies inside the solid (exact predicates).
  bool inside(const Vec3& p) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cutcell::test
