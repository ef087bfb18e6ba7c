#include <cutcell/candidates.hpp>
#include <cutcell/clip.hpp>
#include <cutcell/fractions.hpp>
#include <cutcell/parallel.hpp>

#include "geometry/predicates.hpp"

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>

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
  BodyFace face;  // face.cell: the cell it ends in (after the wall rule)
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
  // Where its next point goes in BodyCells::points, and where its stretch there ends.
  std::uint64_t next_point = 0, points_end = 0;
};

// A cell that gets a record. Its pieces after the wall rule: those it kept, in
// clipped[chunk].pieces[begin, end) (skipping the moved ones among them), then the walls its upper
// neighbours handed to it, moved[moved_begin, moved_end).
struct RecordSpan {
  CellId cell;
  std::size_t chunk, begin, end;
  std::size_t moved_begin, moved_end;
  std::size_t face_count;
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
    // (candidates) -> (each chunk's room for its points and low-face sums)
    std::vector<ClipChunk> clipped(bounds.size() - 1);
    const std::vector<std::size_t> chunk_cells = make_room(candidates, bounds, clipped, out.points, threads);
    points_ = out.points.data();
    // Reserved from the candidates (pages are only touched when used): growing these vectors
    // copied them and made the threads wait on the kernel's page faults. Reserved here, on this
    // thread: its heap holds the pages the earlier stages freed, where a worker's fresh arena
    // would fault in new ones (the clip phase at 129,500 cells took as long on two threads as on
    // one).
    for (std::size_t c = 0; c < clipped.size(); ++c) {
      const std::size_t n = bounds[c + 1] - bounds[c];
      clipped[c].pieces.reserve(n);
      clipped[c].lows.reserve(chunk_cells[c]);
    }
    parallel_fill(clipped, threads, [&](std::size_t c, ClipChunk& chunk) {
      ClippedPolygon poly, scratch;
      for (std::size_t b = bounds[c]; b < bounds[c + 1];) {
        std::size_t e = b;
        while (e < bounds[c + 1] && candidates[e].cell == candidates[b].cell) ++e;
        clip_cell(candidates, b, e, chunk, poly, scratch);
        b = e;
      }
    });
    // The pieces stay in their chunks: the records are made from them where they are, and written
    // straight into the output arrays (a concatenated copy of the pieces was 80 bytes a body face
    // of fresh memory, which the kernel has to zero).
    std::vector<std::size_t> low_at{0};
    std::vector<Piece> moved;  // walls handed to the lower cell: few, and out of cell order
    for (const auto& chunk : clipped) {
      for (const auto& p : chunk.pieces)
        if (p.moved) moved.push_back(p);
      low_at.push_back(low_at.back() + chunk.lows.size());
    }
    std::stable_sort(moved.begin(), moved.end(), [](const Piece& x, const Piece& y) { return x.face.cell < y.face.cell; });
    lows_.resize(low_at.back());
    parallel_for(clipped.size(), threads, [&](std::size_t c) {
      std::copy(clipped[c].lows.begin(), clipped[c].lows.end(), lows_.begin() + std::ptrdiff_t(low_at[c]));
      clipped[c].lows = {};
    });
    // (pieces, low faces, crossings) -> (fractions). A cell whose pieces all moved away by the
    // wall rule still gets a record: its low node lies in the solid but the cell does not.
    const std::vector<RecordSpan> spans = record_spans(clipped, moved);
    std::vector<std::size_t> face_at(spans.size() + 1, 0);
    for (std::size_t s = 0; s < spans.size(); ++s) face_at[s + 1] = face_at[s] + spans[s].face_count;
    out.faces.resize(face_at.back());
    out.cells.resize(spans.size());
    const auto span_bounds = chunk_bounds(spans.size(), grain_for(spans.size()));
    parallel_for(span_bounds.size() - 1, threads, [&](std::size_t c) {
      if (span_bounds[c] == span_bounds[c + 1]) return;
      LowCursors lows = low_cursors(spans[span_bounds[c]].cell);
      for (std::size_t s = span_bounds[c]; s < span_bounds[c + 1]; ++s)
        out.cells[s] = finish_cell(spans[s], clipped, moved, face_at[s], out.faces, lows);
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

  // Each chunk writes its polygons' points straight into its own stretch of `points`, room for
  // the most its candidates can give (most_clipped_corners): they are never copied. Room for nine
  // a candidate (what six planes can make) left more than half of each stretch unused, and the huge
  // page the used part ends in is faulted in whole; the lows had room for one a candidate, where
  // they need one a cell. The pulley at 129,500 cells: peak memory 104 -> 75 MB. Fresh memory costs
  // up to 4 ms a MB on the virtual machines this runs on (the hypervisor backs each page on its
  // first touch). Sets each chunk's stretch, sizes `points`, and returns each chunk's cell count.
  std::vector<std::size_t> make_room(const std::vector<CellTriangle>& candidates, const std::vector<std::size_t>& bounds,
                                     std::vector<ClipChunk>& clipped, Buffer<Vec3>& points, int threads) const {
    const std::size_t triangles = body_.mesh.triangles.size();
    std::vector<std::uint8_t> most_corners(triangles);
    const auto triangle_bounds = chunk_bounds(triangles, kGrain);
    parallel_for(triangle_bounds.size() - 1, threads, [&](std::size_t c) {
      for (std::size_t t = triangle_bounds[c]; t < triangle_bounds[c + 1]; ++t)
        most_corners[t] = most_clipped_corners(grid_, TriangleView::of(body_.mesh, std::uint32_t(t)));
    });
    std::vector<std::size_t> cells(clipped.size());
    parallel_for(clipped.size(), threads, [&](std::size_t c) {
      std::uint64_t room = 0;
      for (std::size_t i = bounds[c]; i < bounds[c + 1]; ++i) {
        room += most_corners[candidates[i].triangle];
        cells[c] += i == bounds[c] || candidates[i].cell != candidates[i - 1].cell;
      }
      clipped[c].points_end = room;
    });
    std::uint64_t room = 0;
    for (auto& chunk : clipped) chunk.next_point = room, chunk.points_end = room += chunk.points_end;
    points.resize(room);
    return cells;
  }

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
      Piece piece{BodyFace{id, tri, body_.mesh.facet[tri], out.next_point, std::uint32_t(poly.vertices.size()), {}}, 0, false, false};
      const std::size_t n = poly.vertices.size();
      if (out.next_point + n > out.points_end) throw std::logic_error("a clipped triangle with " + std::to_string(n) + " corners, more than its room");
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
        points_[out.next_point++] = poly.vertices[k].p;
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
          piece.face.cell = id - stride_[wall_axis];
          piece.moved = true;
          piece.p_dot_s += grid_.spacing[wall_axis] * s[wall_axis];
        }
      }
      out.pieces.push_back(piece);
    }
    lf.degenerate = geometry::thread_exact_count() != exact_before;
    if (any) out.lows.push_back(lf);
  }

  // Inside area of the face on plane p of axis a, spanning cell (j, k) on axes (a+1, a+2).
  // `plus`: the low-face sums of the cell above the face (null when there are none).
  double face_area(int a, std::int64_t p, std::int64_t j, std::int64_t k, const LowFaces* plus) const {
    const int b = next_axis(a), c = next_axis(b);
    const double hb = grid_.plane[b][j + 1] - grid_.plane[b][j], hc = grid_.plane[c][k + 1] - grid_.plane[c][k];
    // Boundary edges at u = h_u (line along c) and v = h_v (line along b); u = 0, v = 0 add nothing.
    double twice = hb * crossings_.edge_length(grid_, c, p, j + 1, k) + hc * crossings_.edge_length(grid_, b, k + 1, p, j);
    double wall = 0;
    if (plus) {
      twice += plus->green[a];
      wall = plus->wall[a];
    }
    return 0.5 * twice - wall;
  }

  // Cursors into lows_ for cells taken in increasing order: at[0] for the cell itself, at[1 + a]
  // for its upper neighbour along a. Each target grows with the cell, so a cursor only moves
  // forward (a binary search per face took a tenth of the stage).
  struct LowCursors {
    std::array<std::size_t, 4> at{};
  };

  LowCursors low_cursors(CellId first) const {
    LowCursors c;
    for (int k = 0; k < 4; ++k) {
      const CellId id = first + (k == 0 ? 0 : stride_[k - 1]);
      c.at[k] = std::size_t(std::lower_bound(lows_.begin(), lows_.end(), id, [](const LowFaces& l, CellId x) { return l.cell < x; }) - lows_.begin());
    }
    return c;
  }

  const LowFaces* low_of(std::size_t& at, CellId id) const {
    while (at < lows_.size() && lows_[at].cell < id) ++at;
    return at < lows_.size() && lows_[at].cell == id ? &lows_[at] : nullptr;
  }

  // The records in cell order: one for every cell with kept pieces, handed walls or low faces.
  std::vector<RecordSpan> record_spans(const std::vector<ClipChunk>& clipped, const std::vector<Piece>& moved) const {
    std::vector<RecordSpan> kept;  // cells with pieces of their own (the `moved` fields unset)
    for (std::size_t c = 0; c < clipped.size(); ++c) {
      const auto& pieces = clipped[c].pieces;
      for (std::size_t p = 0; p < pieces.size(); ++p) {
        if (pieces[p].moved) continue;
        if (kept.empty() || kept.back().chunk != c || kept.back().cell != pieces[p].face.cell)
          kept.push_back({pieces[p].face.cell, c, p, p, 0, 0, 0});
        kept.back().end = p + 1;
        ++kept.back().face_count;
      }
    }
    std::vector<RecordSpan> spans;
    spans.reserve(kept.size() + moved.size());
    std::size_t k = 0, m = 0, l = 0;
    while (k < kept.size() || m < moved.size() || l < lows_.size()) {
      const CellId id = std::min({k < kept.size() ? kept[k].cell : INT64_MAX, m < moved.size() ? moved[m].face.cell : INT64_MAX,
                                  l < lows_.size() ? lows_[l].cell : INT64_MAX});
      RecordSpan span{id, 0, 0, 0, m, m, 0};
      if (k < kept.size() && kept[k].cell == id) span = kept[k++], span.moved_begin = span.moved_end = m;
      while (m < moved.size() && moved[m].face.cell == id) ++m;
      span.moved_end = m;
      span.face_count += span.moved_end - span.moved_begin;
      if (l < lows_.size() && lows_[l].cell == id) ++l;
      spans.push_back(span);
    }
    return spans;
  }

  CutCell finish_cell(const RecordSpan& span, const std::vector<ClipChunk>& clipped, const std::vector<Piece>& moved,
                      std::size_t first_face, Buffer<BodyFace>& faces, LowCursors& lows) const {
    const CellId id = span.cell;
    const auto idx = grid_.cell_index(id);
    const double wx = grid_.width(0, idx[0]), wy = grid_.width(1, idx[1]), wz = grid_.width(2, idx[2]);
    const double face_scale = wx * wy + wy * wz + wz * wx;  // for "zero area" of a body face
    CutCell cell;
    cell.cell = id;
    cell.first_face = first_face;
    cell.face_count = std::uint32_t(span.face_count);
    double three_v = 0, magnitude = 0;  // magnitude: sum of |terms| of three_v
    Vec3 closure{0, 0, 0};
    bool cut = false;
    std::size_t f = first_face;
    auto add = [&](const Piece& piece) {
      faces[f++] = piece.face;
      three_v += piece.p_dot_s;
      magnitude += std::abs(piece.p_dot_s);
      closure = closure + piece.face.vector_area;
      const double area = norm(piece.face.vector_area);
      if (!piece.on_face && area > 1e-13 * face_scale) cut = true;
    };
    const auto& pieces = clipped[span.chunk].pieces;
    for (std::size_t p = span.begin; p < span.end; ++p)
      if (!pieces[p].moved) add(pieces[p]);
    for (std::size_t p = span.moved_begin; p < span.moved_end; ++p) add(moved[p]);
    const LowFaces* own = low_of(lows.at[0], id);
    for (int a = 0; a < 3; ++a) {
      const int u = next_axis(a), v = next_axis(u);
      const LowFaces* above = idx[a] + 1 < grid_.dims[a] ? low_of(lows.at[1 + a], id + stride_[a]) : nullptr;
      const double lo = face_area(a, idx[a], idx[u], idx[v], own);
      const double hi = face_area(a, idx[a] + 1, idx[u], idx[v], above);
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
    cell.exact_decisions = own && own->degenerate;
    if (!cut) cell.vf = cell.vf > 0.5 ? 1.0 : 0.0;
    // Topology never rests on rounded points here (every decision is an exact predicate), so the
    // only place round-off can hurt is cancellation: a thin remain computed as the difference of
    // terms far larger than itself (a sliver plate). Those cells go to the exact path.
    if (cut && std::abs(three_v) < 1e-3 * magnitude) cell.flagged = true;
    return cell;
  }

  const Grid& grid_;
  const Body& body_;
  const Crossings& crossings_;
  const std::array<std::int64_t, 3> stride_;
  std::vector<LowFaces> lows_;  // sorted by cell: chunks come in cell order
  Vec3* points_ = nullptr;      // BodyCells::points, which the clip chunks fill
};

}  // namespace

BodyCells compute_body_cells(const Grid& grid, const Body& body, const Crossings& crossings, int threads) {
  return CellBuilder(grid, body, crossings).build(threads);
}

}  // namespace cutcell::mesh
