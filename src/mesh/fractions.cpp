#include <cutcell/candidates.hpp>
#include <cutcell/clip.hpp>
#include <cutcell/fractions.hpp>
#include <cutcell/parallel.hpp>

#include "geometry/predicates.hpp"

#include <algorithm>
#include <cstdint>
#include <iterator>

namespace cutcell::mesh {
namespace {

// What a cell's own clipped pieces say about its three low faces (the faces it shares with its
// lower neighbours): Green's segment sum and the area of walls moved to the neighbour.
struct LowFaces {
  CellId cell;
  std::array<double, 3> green{};
  std::array<double, 3> wall{};
  bool degenerate = false;  // its clipping needed exact predicates
};

struct Piece {
  CellId cell;  // the cell it ends in (after the wall rule)
  BodyFace face;
  double p_dot_s;   // p . S in the local frame of `cell`
  bool on_face;     // lies in a face plane of its cell
  bool moved;       // handed to the lower neighbour by the wall rule
};

// Axis a for which the whole triangle lies in plane a = value (-1 if none).
int coplanar_axis(const TriangleView& t, const std::array<double, 3>& low) {
  for (int a = 0; a < 3; ++a)
    if ((*t.corner[0])[a] == low[a] && (*t.corner[1])[a] == low[a] && (*t.corner[2])[a] == low[a]) return a;
  return -1;
}

// What one chunk of candidate cells produced in the clip phase.
struct ClipChunk {
  std::vector<Piece> pieces;
  std::vector<LowFaces> lows;
  std::vector<Vec3> points;
};

// A cell that gets a record: its pieces (after the wall rule) are pieces[begin, end).
struct RecordSpan {
  CellId cell;
  std::size_t begin, end;
};

struct FinishChunk {
  std::vector<CutCell> cells;
  std::vector<BodyFace> faces;
};

class CellBuilder {
 public:
  CellBuilder(const Grid& grid, const Body& body, const Crossings& crossings)
      : grid_(grid), body_(body), crossings_(crossings), stride_{1, grid.dims[0], grid.dims[0] * grid.dims[1]} {}

  BodyCells build(int threads) {
    BodyCells out;
    out.body = body_.id;
    // (triangles) -> (cell, triangle) candidates
    out.candidates = find_candidates(grid_, body_.mesh, threads);
    const auto& candidates = out.candidates;
    // (candidates) -> (pieces, low-face sums), in chunks that end where a cell ends
    std::vector<std::size_t> bounds{0};
    const std::size_t grain = grain_for(candidates.size());
    for (std::size_t i = grain; i < candidates.size(); i += grain) {
      while (i < candidates.size() && candidates[i].cell == candidates[i - 1].cell) ++i;
      if (i < candidates.size()) bounds.push_back(i);
    }
    bounds.push_back(candidates.size());
    std::vector<ClipChunk> clipped(bounds.size() - 1);
    parallel_for(clipped.size(), threads, [&](std::size_t c) {
      // Reserved from the candidates (pages are only touched when used): growing these vectors
      // copied them and made the threads wait on the kernel's page faults.
      const std::size_t n = bounds[c + 1] - bounds[c];
      clipped[c].pieces.reserve(n);
      clipped[c].points.reserve(8 * n);
      clipped[c].lows.reserve(n);
      ClippedPolygon poly, scratch;
      for (std::size_t b = bounds[c]; b < bounds[c + 1];) {
        std::size_t e = b;
        while (e < bounds[c + 1] && candidates[e].cell == candidates[b].cell) ++e;
        clip_cell(candidates, b, e, clipped[c], poly, scratch);
        b = e;
      }
    });
    // The chunks' outputs are concatenated in chunk order, side by side: copied one after the
    // other, these arrays took a fifth of the stage on two threads.
    std::vector<std::size_t> point_at{0}, piece_at{0}, low_at{0};
    std::vector<Piece> moved;  // walls handed to the lower cell: few, and out of cell order
    for (const auto& chunk : clipped) {
      std::size_t kept = 0;
      for (auto p : chunk.pieces) {
        if (!p.moved) {
          ++kept;
          continue;
        }
        p.face.first_point += point_at.back();
        moved.push_back(p);
      }
      point_at.push_back(point_at.back() + chunk.points.size());
      piece_at.push_back(piece_at.back() + kept);
      low_at.push_back(low_at.back() + chunk.lows.size());
    }
    out.points.resize(point_at.back());
    pieces_.resize(piece_at.back());
    lows_.resize(low_at.back());
    parallel_for(clipped.size(), threads, [&](std::size_t c) {
      auto& chunk = clipped[c];
      std::copy(chunk.points.begin(), chunk.points.end(), out.points.begin() + std::ptrdiff_t(point_at[c]));
      std::size_t k = piece_at[c];
      for (auto p : chunk.pieces)
        if (!p.moved) {
          p.face.first_point += point_at[c];
          pieces_[k++] = p;
        }
      std::copy(chunk.lows.begin(), chunk.lows.end(), lows_.begin() + std::ptrdiff_t(low_at[c]));
      chunk = ClipChunk{};
    });
    if (!moved.empty()) {
      std::stable_sort(moved.begin(), moved.end(), [](const Piece& x, const Piece& y) { return x.cell < y.cell; });
      std::vector<Piece> all;
      all.reserve(pieces_.size() + moved.size());
      std::merge(pieces_.begin(), pieces_.end(), moved.begin(), moved.end(), std::back_inserter(all),
                 [](const Piece& x, const Piece& y) { return x.cell < y.cell; });
      pieces_.swap(all);
    }
    // (pieces, low faces, crossings) -> (fractions). A cell whose pieces all moved away by the
    // wall rule still gets a record: its low node lies in the solid but the cell does not.
    std::vector<RecordSpan> spans;
    for (std::size_t p = 0, l = 0; p < pieces_.size() || l < lows_.size();) {
      const CellId id = std::min(p < pieces_.size() ? pieces_[p].cell : INT64_MAX, l < lows_.size() ? lows_[l].cell : INT64_MAX);
      std::size_t e = p;
      while (e < pieces_.size() && pieces_[e].cell == id) ++e;
      spans.push_back({id, p, e});
      p = e;
      if (l < lows_.size() && lows_[l].cell == id) ++l;
    }
    const auto span_bounds = chunk_bounds(spans.size(), grain_for(spans.size()));
    std::vector<FinishChunk> finished(span_bounds.size() - 1);
    parallel_for(finished.size(), threads, [&](std::size_t c) {
      const std::size_t first = span_bounds[c], last = span_bounds[c + 1];
      finished[c].cells.reserve(last - first);
      finished[c].faces.reserve(last > first ? spans[last - 1].end - spans[first].begin : 0);
      for (std::size_t s = first; s < last; ++s) finish_cell(spans[s], finished[c]);
    });
    std::vector<std::size_t> face_at{0}, cell_at{0};
    for (const auto& chunk : finished) {
      face_at.push_back(face_at.back() + chunk.faces.size());
      cell_at.push_back(cell_at.back() + chunk.cells.size());
    }
    out.faces.resize(face_at.back());
    out.cells.resize(cell_at.back());
    parallel_for(finished.size(), threads, [&](std::size_t c) {
      auto& chunk = finished[c];
      std::copy(chunk.faces.begin(), chunk.faces.end(), out.faces.begin() + std::ptrdiff_t(face_at[c]));
      for (std::size_t k = 0; k < chunk.cells.size(); ++k) {
        auto cell = chunk.cells[k];
        cell.first_face += face_at[c];
        out.cells[cell_at[c] + k] = cell;
      }
      chunk = FinishChunk{};
    });
    return out;
  }

 private:
  static constexpr std::size_t kGrain = 2048;
  // About 16 chunks, so that large grids give each chunk buffers of megabytes: those get huge
  // pages (src/cli/large_pages.cpp), where thousands of small ones each faulted in page by page
  // (100,000 faults at 16 million cells). The grain does not depend on the thread count: neither
  // does the output.
  static std::size_t grain_for(std::size_t n) { return std::max(kGrain, n / 16); }

  void clip_cell(const std::vector<CellTriangle>& cand, std::size_t b, std::size_t e, ClipChunk& out,
                 ClippedPolygon& poly, ClippedPolygon& scratch) const {
    const CellId id = cand[b].cell;
    const auto idx = grid_.cell_index(id);
    const Vec3 low{grid_.plane[0][idx[0]], grid_.plane[1][idx[1]], grid_.plane[2][idx[2]]};
    LowFaces lf{id};
    bool any = false;
    const std::uint64_t exact_before = geometry::thread_exact_count();
    for (std::size_t c = b; c < e; ++c) {
      const std::uint32_t tri = cand[c].triangle;
      const TriangleView t = TriangleView::of(body_.mesh, tri);
      if (!clip_triangle_to_cell(grid_, t, idx, poly, scratch)) continue;
      any = true;
      Piece piece{id, BodyFace{id, tri, body_.mesh.facet[tri], out.points.size(), std::uint32_t(poly.vertices.size()), {}}, 0, false, false};
      const std::size_t n = poly.vertices.size();
      Vec3 s{0, 0, 0};
      for (std::size_t k = 0; k < n; ++k) {
        const Vec3 q0 = poly.vertices[k].p - low;
        const Vec3 q1 = poly.vertices[(k + 1) % n].p - low;
        s = s + 0.5 * cross(q0, q1);
        const EdgeSupport& sup = poly.supports[k];
        if (sup.plane_axis >= 0 && sup.value == low[sup.plane_axis]) {
          const int a = sup.plane_axis, u = next_axis(a), v = next_axis(u);
          lf.green[a] += q0[u] * q1[v] - q0[v] * q1[u];
        }
        out.points.push_back(poly.vertices[k].p);
      }
      piece.face.vector_area = s;
      piece.p_dot_s = dot(poly.vertices[0].p - low, s);
      const int wall_axis = coplanar_axis(t, {low[0], low[1], low[2]});
      if (wall_axis >= 0) {
        piece.on_face = true;
        if (t.normal_sign[wall_axis] > 0) {
          // Wall rule: the solid is on the - side, so the polygon belongs to the lower cell and the
          // face's area fraction is what is strictly inside the solid.
          lf.wall[wall_axis] += s[wall_axis];
          piece.cell = id - stride_[wall_axis];
          piece.moved = true;
          piece.face.cell = piece.cell;
          piece.p_dot_s += grid_.spacing[wall_axis] * s[wall_axis];
        }
      }
      out.pieces.push_back(piece);
    }
    lf.degenerate = geometry::thread_exact_count() != exact_before;
    if (any) out.lows.push_back(lf);
  }

  // Inside area of the face on plane p of axis a, spanning cell (j, k) on axes (a+1, a+2).
  double face_area(int a, std::int64_t p, std::int64_t j, std::int64_t k) const {
    const int b = next_axis(a), c = next_axis(b);
    const double hb = grid_.plane[b][j + 1] - grid_.plane[b][j], hc = grid_.plane[c][k + 1] - grid_.plane[c][k];
    // Boundary edges at u = h_u (line along c) and v = h_v (line along b); u = 0, v = 0 add nothing.
    double twice = hb * crossings_.edge_length(grid_, c, p, j + 1, k) + hc * crossings_.edge_length(grid_, b, k + 1, p, j);
    double wall = 0;
    if (p < grid_.dims[a]) {
      std::array<std::int64_t, 3> plus{};
      plus[a] = p, plus[b] = j, plus[c] = k;
      const CellId id = grid_.cell_id(plus[0], plus[1], plus[2]);
      auto it = std::lower_bound(lows_.begin(), lows_.end(), id, [](const LowFaces& l, CellId x) { return l.cell < x; });
      if (it != lows_.end() && it->cell == id) {
        twice += it->green[a];
        wall = it->wall[a];
      }
    }
    return 0.5 * twice - wall;
  }

  void finish_cell(const RecordSpan& span, FinishChunk& out) const {
    const CellId id = span.cell;
    const std::size_t b = span.begin, e = span.end;
    const auto idx = grid_.cell_index(id);
    const double wx = grid_.width(0, idx[0]), wy = grid_.width(1, idx[1]), wz = grid_.width(2, idx[2]);
    const double face_scale = wx * wy + wy * wz + wz * wx;  // for "zero area" of a body face
    CutCell cell;
    cell.cell = id;
    cell.first_face = out.faces.size();
    cell.face_count = std::uint32_t(e - b);
    double three_v = 0, magnitude = 0;  // magnitude: sum of |terms| of three_v
    Vec3 closure{0, 0, 0};
    bool cut = false;
    for (std::size_t p = b; p < e; ++p) {
      const Piece& piece = pieces_[p];
      out.faces.push_back(piece.face);
      three_v += piece.p_dot_s;
      magnitude += std::abs(piece.p_dot_s);
      closure = closure + piece.face.vector_area;
      const double area = norm(piece.face.vector_area);
      if (!piece.on_face && area > 1e-13 * face_scale) cut = true;
    }
    for (int a = 0; a < 3; ++a) {
      const int u = next_axis(a), v = next_axis(u);
      const double lo = face_area(a, idx[a], idx[u], idx[v]);
      const double hi = face_area(a, idx[a] + 1, idx[u], idx[v]);
      const double full = grid_.width(u, idx[u]) * grid_.width(v, idx[v]);
      cell.af[2 * a] = lo / full;
      cell.af[2 * a + 1] = hi / full;
      const double term = grid_.width(a, idx[a]) * hi;
      three_v += term;
      magnitude += std::abs(term);
      closure[a] += hi - lo;
    }
    const double volume = grid_.cell_volume(idx);
    cell.vf = three_v / 3 / volume;
    cell.closure = norm(closure) / std::cbrt(volume * volume);
    cell.cut = cut;
    {
      auto it = std::lower_bound(lows_.begin(), lows_.end(), id, [](const LowFaces& l, CellId x) { return l.cell < x; });
      cell.exact_decisions = it != lows_.end() && it->cell == id && it->degenerate;
    }
    if (!cut) cell.vf = cell.vf > 0.5 ? 1.0 : 0.0;
    // Topology never rests on rounded points here (every decision is an exact predicate), so the
    // only place round-off can hurt is cancellation: a thin remain computed as the difference of
    // terms far larger than itself (a sliver plate). Those cells go to the exact path.
    if (cut && std::abs(three_v) < 1e-3 * magnitude) cell.flagged = true;
    out.cells.push_back(cell);
  }

  const Grid& grid_;
  const Body& body_;
  const Crossings& crossings_;
  const std::array<std::int64_t, 3> stride_;
  std::vector<Piece> pieces_;   // all pieces, sorted by the cell they end in
  std::vector<LowFaces> lows_;  // sorted by cell: chunks come in cell order
};

}  // namespace

BodyCells compute_body_cells(const Grid& grid, const Body& body, const Crossings& crossings, int threads) {
  return CellBuilder(grid, body, crossings).build(threads);
}

}  // namespace cutcell::mesh
