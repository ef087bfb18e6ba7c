#include <cutcell/candidates.hpp>
#include <cutcell/parallel.hpp>

#include <algorithm>

namespace cutcell::mesh {
namespace {

struct Scanner {
  const Grid& grid;
  Vec3 tol;  // margin per axis: far above the round-off of a constructed section point
  std::vector<CellTriangle>& out;

  std::int64_t clamp_cell(int a, std::int64_t i) const { return std::clamp<std::int64_t>(i, 0, grid.dims[a] - 1); }
  std::int64_t lo_cell(int a, double x) const { return clamp_cell(a, grid.cell_of(a, x - tol[a])); }
  std::int64_t hi_cell(int a, double x) const { return clamp_cell(a, grid.cell_of(a, x + tol[a])); }

  std::vector<CellId> cells;  // of the triangle being scanned

  void push(std::array<std::int64_t, 3> c, std::uint32_t) { cells.push_back(grid.cell_id(c[0], c[1], c[2])); }

  // Section segment s0-s1 on plane p of axis a: mark the cells on both sides of every face the
  // segment may pass through.
  void scan_segment(int a, std::int64_t p, const Vec3& s0, const Vec3& s1, std::uint32_t t) {
    const int b = next_axis(a), c = next_axis(b);
    const std::int64_t j0 = lo_cell(b, std::min(s0[b], s1[b])), j1 = hi_cell(b, std::max(s0[b], s1[b]));
    const double db = s1[b] - s0[b];
    for (std::int64_t j = j0; j <= j1; ++j) {
      double t0 = 0, t1 = 1;
      if (std::abs(db) > 0) {
        t0 = (grid.plane[b][j] - tol[b] - s0[b]) / db;
        t1 = (grid.plane[b][j + 1] + tol[b] - s0[b]) / db;
        if (t0 > t1) std::swap(t0, t1);
        t0 = std::max(t0, 0.0), t1 = std::min(t1, 1.0);
        if (t0 > t1) continue;
      }
      const double c0 = s0[c] + t0 * (s1[c] - s0[c]), c1 = s0[c] + t1 * (s1[c] - s0[c]);
      const std::int64_t k0 = lo_cell(c, std::min(c0, c1)), k1 = hi_cell(c, std::max(c0, c1));
      for (std::int64_t k = k0; k <= k1; ++k) {
        std::array<std::int64_t, 3> cell{};
        cell[b] = j, cell[c] = k;
        for (std::int64_t side : {p - 1, p})
          if (side >= 0 && side < grid.dims[a]) {
            cell[a] = side;
            push(cell, t);
          }
      }
    }
  }

  void scan_triangle(const TriangleMesh& mesh, std::uint32_t t) {
    cells.clear();
    scan_cells(mesh, t);
    std::sort(cells.begin(), cells.end());
    cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
    for (CellId c : cells) out.push_back({std::uint32_t(c), t});
  }

  void scan_cells(const TriangleMesh& mesh, std::uint32_t t) {
    const Tri& tri = mesh.triangles[t];
    const Vec3* v[3] = {&mesh.vertices[tri[0]], &mesh.vertices[tri[1]], &mesh.vertices[tri[2]]};
    for (int k = 0; k < 3; ++k)
      push({clamp_cell(0, grid.cell_of(0, (*v[k])[0])), clamp_cell(1, grid.cell_of(1, (*v[k])[1])),
            clamp_cell(2, grid.cell_of(2, (*v[k])[2]))}, t);
    for (int a = 0; a < 3; ++a) {
      const double lo = std::min({(*v[0])[a], (*v[1])[a], (*v[2])[a]});
      const double hi = std::max({(*v[0])[a], (*v[1])[a], (*v[2])[a]});
      const auto& plane = grid.plane[a];
      // Planes the perturbed triangle crosses: lo < P <= hi.
      for (auto it = std::upper_bound(plane.begin(), plane.end(), lo); it != plane.end() && *it <= hi; ++it) {
        const double P = *it;
        Vec3 ends[2];
        int n = 0;
        for (int e = 0; e < 3 && n < 2; ++e) {
          const Vec3 &p = *v[e], &q = *v[(e + 1) % 3];
          if ((p[a] < P) == (q[a] < P)) continue;
          const double s = (P - p[a]) / (q[a] - p[a]);
          ends[n] = p + s * (q - p);
          ends[n++][a] = P;
        }
        if (n == 2) scan_segment(a, it - plane.begin(), ends[0], ends[1], t);
      }
    }
  }
};

// LSD radix sort by key(), 16-bit digits; passes whose digit is the same for every key are skipped.
void radix_sort(std::vector<CellTriangle>& items) {
  std::uint64_t all_or = 0, all_and = ~std::uint64_t(0);
  for (const auto& x : items) all_or |= x.key(), all_and &= x.key();
  std::vector<CellTriangle> tmp(items.size());
  std::vector<std::size_t> count(1 << 16);
  for (int shift = 0; shift < 64; shift += 16) {
    if ((((all_or ^ all_and) >> shift) & 0xFFFF) == 0) continue;
    std::fill(count.begin(), count.end(), 0);
    for (const auto& x : items) ++count[(x.key() >> shift) & 0xFFFF];
    std::size_t sum = 0;
    for (auto& c : count) {
      const std::size_t n = c;
      c = sum;
      sum += n;
    }
    for (const auto& x : items) tmp[count[(x.key() >> shift) & 0xFFFF]++] = x;
    items.swap(tmp);
  }
}

}  // namespace

std::vector<CellTriangle> find_candidates(const Grid& grid, const TriangleMesh& mesh, int threads) {
  Vec3 tol;
  for (int a = 0; a < 3; ++a)
    tol[a] = 1e-6 * grid.spacing[a] + 1e-13 * (std::abs(grid.plane[a].front()) + std::abs(grid.plane[a].back()));
  const auto bounds = chunk_bounds(mesh.triangles.size(), 4096);
  std::vector<std::vector<CellTriangle>> parts(bounds.size() - 1);
  parallel_fill(parts, threads, [&](std::size_t c, std::vector<CellTriangle>& part) {
    Scanner scanner{grid, tol, part, {}};
    for (std::size_t t = bounds[c]; t < bounds[c + 1]; ++t) scanner.scan_triangle(mesh, std::uint32_t(t));
  });
  // Each (cell, triangle) pair is unique already (triangles dedupe their own cells), so one radix
  // sort by the packed key orders them by cell, then triangle.
  std::size_t total = 0;
  for (const auto& p : parts) total += p.size();
  std::vector<CellTriangle> out;
  out.reserve(total);
  for (auto& p : parts) out.insert(out.end(), p.begin(), p.end()), std::vector<CellTriangle>().swap(p);
  radix_sort(out);
  return out;
}

}  // namespace cutcell::mesh
