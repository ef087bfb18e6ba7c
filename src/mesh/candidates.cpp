#include <cutcell/candidates.hpp>
#include <cutcell/parallel.hpp>

#include <algorithm>
#include <bit>
#include <utility>

namespace cutcell::mesh {
namespace {

// grid.cell_of of a vertex's coordinates, unclamped, computed once a vertex (each of its six or so
// triangles computed them again), and giving a triangle's crossed planes (three binary searches
// a triangle before).
using CornerCells = std::array<std::int64_t, 3>;

struct Scanner {
  const Grid& grid;
  Vec3 tol;  // margin per axis: far above the round-off of a constructed section point
  std::vector<CellTriangle>& out;
  const std::vector<CornerCells>& corner_cells;
  std::array<std::int64_t, 3> stride;  // of cell ids along each axis

  std::int64_t clamp_cell(int a, std::int64_t i) const { return std::clamp<std::int64_t>(i, 0, grid.dims[a] - 1); }
  std::int64_t lo_cell(int a, double x) const { return clamp_cell(a, grid.cell_of(a, x - tol[a])); }
  std::int64_t hi_cell(int a, double x) const { return clamp_cell(a, grid.cell_of(a, x + tol[a])); }

  // The cells of the triangle being scanned. Most triangles span a few cells a side: their cells
  // are bits of a mask over the block of cells their box (with the margin) meets, which gives them
  // in order without repeats, where a list of them (each cell pushed about six times) needed a
  // sort. A triangle with a larger block, or a push outside it (round-off at the margin's edge),
  // takes the list.
  std::vector<CellId> cells;
  std::array<std::int64_t, 3> block_low{}, block_size{}, block_stride{};
  std::uint64_t mask = 0;
  bool in_mask = false, strayed = false;

  // Cell (i_a, i_b, i_c) on axes a, b, c (a permutation). Indices as arguments: an index array
  // written an element at a time and read whole stalled every push on store forwarding (a fifth
  // of the scan).
  void add(int a, std::int64_t ia, int b, std::int64_t ib, int c, std::int64_t ic) {
    if (!in_mask) {
      cells.push_back(ia * stride[a] + ib * stride[b] + ic * stride[c]);
      return;
    }
    const std::uint64_t da = std::uint64_t(ia - block_low[a]), db = std::uint64_t(ib - block_low[b]), dc = std::uint64_t(ic - block_low[c]);
    if (da >= std::uint64_t(block_size[a]) || db >= std::uint64_t(block_size[b]) || dc >= std::uint64_t(block_size[c])) {
      strayed = true;
      return;
    }
    mask |= std::uint64_t(1) << (da * block_stride[a] + db * block_stride[b] + dc * block_stride[c]);
  }

  // The block of cells the triangle's box (with the margin) meets; false when it has more than 64.
  bool start_block(const TriangleMesh& mesh, std::uint32_t t) {
    const Tri& tri = mesh.triangles[t];
    for (int a = 0; a < 3; ++a) {
      const auto [least, most] = std::minmax({mesh.vertices[tri[0]][a], mesh.vertices[tri[1]][a], mesh.vertices[tri[2]][a]});
      block_low[a] = lo_cell(a, least);
      block_size[a] = hi_cell(a, most) - block_low[a] + 1;
    }
    block_stride = {1, block_size[0], block_size[0] * block_size[1]};
    mask = 0;
    strayed = false;
    return in_mask = block_stride[2] * block_size[2] <= 64;
  }

  // Bit order is cell order: x fastest, then y, then z, in the block as in the grid.
  void push_block_cells(std::uint32_t t) {
    const std::uint64_t row_bits = (std::uint64_t(2) << (block_size[0] - 1)) - 1;  // block_size[0] may be 64
    std::uint64_t rest = mask;
    for (std::int64_t k = block_low[2]; rest; ++k)
      for (std::int64_t j = block_low[1]; j < block_low[1] + block_size[1] && rest; ++j) {
        const CellId row = grid.cell_id(block_low[0], j, k);
        for (std::uint64_t m = rest & row_bits; m; m &= m - 1) out.push_back({std::uint32_t(row + std::countr_zero(m)), t});
        rest = block_size[0] == 64 ? 0 : rest >> block_size[0];
      }
  }

  // Section segment s0-s1 on plane p of axis a: mark the cells on both sides of every face the
  // segment may pass through.
  void scan_segment(int a, std::int64_t p, const Vec3& s0, const Vec3& s1) {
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
        for (std::int64_t side : {p - 1, p})
          if (side >= 0 && side < grid.dims[a]) add(a, side, b, j, c, k);
      }
    }
  }

  void scan_triangle(const TriangleMesh& mesh, std::uint32_t t) {
    if (start_block(mesh, t)) {
      scan_cells(mesh, t);
      if (!strayed) {
        push_block_cells(t);
        return;
      }
      in_mask = false;
    }
    cells.clear();
    scan_cells(mesh, t);
    std::sort(cells.begin(), cells.end());
    cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
    for (CellId c : cells) out.push_back({std::uint32_t(c), t});
  }

  void scan_cells(const TriangleMesh& mesh, std::uint32_t t) {
    const Tri& tri = mesh.triangles[t];
    const Vec3* v[3] = {&mesh.vertices[tri[0]], &mesh.vertices[tri[1]], &mesh.vertices[tri[2]]};
    const CornerCells* n[3] = {&corner_cells[tri[0]], &corner_cells[tri[1]], &corner_cells[tri[2]]};
    for (int k = 0; k < 3; ++k) add(0, clamp_cell(0, (*n[k])[0]), 1, clamp_cell(1, (*n[k])[1]), 2, clamp_cell(2, (*n[k])[2]));
    for (int a = 0; a < 3; ++a) {
      const auto& plane = grid.plane[a];
      // Planes the perturbed triangle crosses: lo < P <= hi for its least and most coordinates,
      // the planes after the least corner's cell up to the most corner's (cell_of is the last
      // plane at or below a coordinate).
      const std::int64_t first = std::min({(*n[0])[a], (*n[1])[a], (*n[2])[a]}) + 1;
      const std::int64_t last = std::max({(*n[0])[a], (*n[1])[a], (*n[2])[a]});
      for (std::int64_t p = first; p <= last; ++p) {
        const double P = plane[std::size_t(p)];
        Vec3 ends[2];
        int m = 0;
        for (int e = 0; e < 3 && m < 2; ++e) {
          const Vec3 &u = *v[e], &w = *v[(e + 1) % 3];
          if ((u[a] < P) == (w[a] < P)) continue;
          const double s = (P - u[a]) / (w[a] - u[a]);
          ends[m] = u + s * (w - u);
          ends[m++][a] = P;
        }
        if (m == 2) scan_segment(a, p, ends[0], ends[1]);
      }
    }
  }
};

// Stable LSD radix sort of items[b, e) by the cell bits below `bits` (the higher ones are equal),
// in digits of at most 11 bits; tmp[b, e) is scratch.
void sort_by_low_cell_bits(Buffer<CellTriangle>& items, Buffer<CellTriangle>& tmp, std::size_t b, std::size_t e, int bits) {
  if (e - b < 2 || bits == 0) return;
  const int passes = (bits + 10) / 11, digit = (bits + passes - 1) / passes;
  std::vector<std::uint32_t> count(std::size_t(1) << digit);
  CellTriangle *from = items.data() + b, *to = tmp.data() + b;
  const std::size_t n = e - b;
  for (int pass = 0; pass < passes; ++pass) {
    const int shift = pass * digit;
    const std::uint32_t mask = (std::uint32_t(1) << digit) - 1;
    std::fill(count.begin(), count.end(), 0);
    for (std::size_t i = 0; i < n; ++i) ++count[(from[i].cell >> shift) & mask];
    std::uint32_t sum = 0;
    for (auto& c : count) sum += std::exchange(c, sum);
    for (std::size_t i = 0; i < n; ++i) to[count[(from[i].cell >> shift) & mask]++] = from[i];
    std::swap(from, to);
  }
  if (from != items.data() + b) std::copy(from, from + n, items.data() + b);
}

// The parts hold each chunk's triangles in order, each triangle's cells in order: a stable sort by
// cell alone then orders the pairs by cell, then triangle. The pairs go into buckets of cell
// ranges (by the top bits of the cell id), each part scattering its own, and each bucket is sorted
// by the remaining bits on its own: side by side, where one radix sort of all pairs ran on one
// thread (20 ms at 16 million cells). The buckets depend on the grid only.
Buffer<CellTriangle> sort_by_cell(std::vector<std::vector<CellTriangle>>& parts, std::int64_t cell_count, Threads threads) {
  int bits = 1;
  while (bits < 32 && (std::int64_t(1) << bits) < cell_count) ++bits;
  constexpr int kBucketBits = 8;
  const int low_bits = std::max(0, bits - kBucketBits);
  const std::size_t buckets = std::size_t(1) << (bits - low_bits);
  // at[p * buckets + k]: where part p's pairs of bucket k go, bucket by bucket, parts in order.
  std::vector<std::size_t> at(parts.size() * buckets);
  parallel_for(parts.size(), threads, [&](std::size_t p) {
    for (const auto& x : parts[p]) ++at[p * buckets + (x.cell >> low_bits)];
  });
  std::vector<std::size_t> bucket_start(buckets + 1);
  std::size_t sum = 0;
  for (std::size_t k = 0; k < buckets; ++k) {
    bucket_start[k] = sum;
    for (std::size_t p = 0; p < parts.size(); ++p) sum += std::exchange(at[p * buckets + k], sum);
  }
  bucket_start[buckets] = sum;
  Buffer<CellTriangle> out(sum), tmp(sum);  // not zeroed: the scatter writes every pair
  parallel_for(parts.size(), threads, [&](std::size_t p) {
    for (const auto& x : parts[p]) out[at[p * buckets + (x.cell >> low_bits)]++] = x;
    std::vector<CellTriangle>().swap(parts[p]);
  });
  const auto groups = chunk_bounds(buckets, 8);
  parallel_for(groups.size() - 1, threads, [&](std::size_t g) {
    for (std::size_t k = groups[g]; k < groups[g + 1]; ++k) sort_by_low_cell_bits(out, tmp, bucket_start[k], bucket_start[k + 1], low_bits);
  });
  return out;
}

}  // namespace

Buffer<CellTriangle> find_candidates(const Grid& grid, const TriangleMesh& mesh, Threads threads) {
  Vec3 tol;
  for (int a = 0; a < 3; ++a)
    tol[a] = 1e-6 * grid.spacing[a] + 1e-13 * (std::abs(grid.plane[a].front()) + std::abs(grid.plane[a].back()));
  std::vector<CornerCells> corner_cells(mesh.vertices.size());
  const auto vertex_bounds = chunk_bounds(mesh.vertices.size(), 1 << 14);
  parallel_for(vertex_bounds.size() - 1, threads, [&](std::size_t c) {
    for (std::size_t v = vertex_bounds[c]; v < vertex_bounds[c + 1]; ++v)
      for (int a = 0; a < 3; ++a) corner_cells[v][a] = grid.cell_of(a, mesh.vertices[v][a]);
  });
  const auto bounds = chunk_bounds(mesh.triangles.size(), 4096);
  std::vector<std::vector<CellTriangle>> parts(bounds.size() - 1);
  parallel_fill(parts, threads, [&](std::size_t c, std::vector<CellTriangle>& part) {
    Scanner scanner{grid, tol, part, corner_cells, {1, grid.dims[0], grid.dims[0] * grid.dims[1]}, {}};
    for (std::size_t t = bounds[c]; t < bounds[c + 1]; ++t) scanner.scan_triangle(mesh, std::uint32_t(t));
  });
  // Each (cell, triangle) pair is unique already (triangles dedupe their own cells).
  return sort_by_cell(parts, grid.cell_count(), threads);
}

}  // namespace cutcell::mesh
