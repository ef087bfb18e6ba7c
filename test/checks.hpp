#pragma once
// Shared checks on a mesher result: conservation, closure, shared faces, ranges.
#include <cutcell/error.hpp>
#include <cutcell/mesher.hpp>
#include <cutcell/writers.hpp>

#include <gtest/gtest.h>

#include <map>

namespace cutcell::test {

inline Reporter silent() { return Reporter{[](const std::string&) {}, nullptr}; }

// The message of the Error that fn() throws, or "no error".
template <class Fn>
std::string error_message(Fn&& fn) {
  try {
    fn();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

inline MeshResult mesh_one(const Body& body, const GridRequest& req) { return mesh_bodies({body}, req, silent()); }

inline GridRequest dx_grid(double h, Vec3 origin, std::array<std::int64_t, 3> dims) {
  GridRequest r;
  r.dx = h;
  r.origin = origin;
  r.dims = dims;
  return r;
}

inline GridRequest cells_grid(std::int64_t n) {
  GridRequest r;
  r.cells = n;
  return r;
}

// Every cell's six face fractions, by the rule the writers use (records, else voxel values).
inline std::array<double, 6> face_fractions(const MeshResult& r, const std::map<CellId, io::CellFractions>& rec, CellId c) {
  if (auto it = rec.find(c); it != rec.end()) return it->second.af;
  const auto& g = r.grid;
  const auto idx = g.cell_index(c);
  std::array<double, 6> af{};
  const std::array<std::int64_t, 3> stride{1, g.dims[0], g.dims[0] * g.dims[1]};
  for (int d = 0; d < 6; ++d) {
    const int a = d / 2, side = d % 2 ? 1 : -1;
    if (idx[a] + side < 0 || idx[a] + side >= g.dims[a]) continue;
    const CellId n = c + side * stride[a];
    if (auto it = rec.find(n); it != rec.end())
      af[d] = it->second.af[d ^ 1];
    else
      af[d] = r.state.type(std::size_t(c)) == CellType::Inner && r.state.type(std::size_t(n)) == CellType::Inner;
  }
  return af;
}

// Conservation, closure and agreement of shared faces: the checks every shape must pass.
inline void expect_consistent(const MeshResult& r, double vol_tol = 1e-12) {
  EXPECT_NEAR(r.fraction_volume, r.mesh_volume, vol_tol * std::abs(r.mesh_volume)) << "sum of fractions vs mesh volume";
  EXPECT_LT(r.max_closure, 1e-9) << "a cut cell does not close";
  // A body face's cell is the record whose range holds it (the writers name it so): the ranges are
  // the faces, in order.
  for (const auto& bc : r.cells) {
    std::uint64_t next = 0;
    for (const auto& c : bc.cells) {
      ASSERT_EQ(c.first_face, next) << "the face range of cell " << c.cell << " of body " << bc.body;
      next += c.face_count;
    }
    ASSERT_EQ(next, bc.faces.size()) << "faces after the last record's, body " << bc.body;
  }
  std::map<CellId, io::CellFractions> rec;
  for (const auto& f : io::merged_fractions(r)) rec[f.cell] = f;
  const auto& g = r.grid;
  const std::array<std::int64_t, 3> stride{1, g.dims[0], g.dims[0] * g.dims[1]};
  int bad = 0;
  for (const auto& [c, f] : rec) {
    EXPECT_GE(f.vf, -1e-12);
    EXPECT_LE(f.vf, 1 + 1e-12);
    const auto idx = g.cell_index(c);
    for (int d = 0; d < 6 && bad < 5; ++d) {
      EXPECT_GE(f.af[d], -1e-12);
      EXPECT_LE(f.af[d], 1 + 1e-12);
      const int a = d / 2, side = d % 2 ? 1 : -1;
      if (idx[a] + side < 0 || idx[a] + side >= g.dims[a]) continue;
      const auto other = face_fractions(r, rec, c + side * stride[a]);
      if (other[d ^ 1] != f.af[d]) {
        ++bad;
        ADD_FAILURE() << "face " << d << " of cell " << c << ": " << f.af[d] << " vs neighbour " << other[d ^ 1];
      }
    }
  }
}

}  // namespace cutcell::test
