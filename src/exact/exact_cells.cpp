#include <cutcell/clip.hpp>
#include <cutcell/exact.hpp>
#include <cutcell/parallel.hpp>

#include <gmpxx.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>

namespace cutcell::exact {
namespace {

using Q = mpq_class;
using QVec = std::array<Q, 3>;

QVec qcross(const QVec& p, const QVec& q) {
  return {p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]};
}

QVec qsub(const QVec& p, const QVec& q) { return {p[0] - q[0], p[1] - q[1], p[2] - q[2]}; }

// What one cell's own pieces contribute, exactly.
struct ExactPieces {
  std::array<Q, 3> green, wall;  // on the cell's low faces, as in the fast path
  Q p_dot_s_kept;                // pieces that stay in the cell
  std::array<Q, 3> p_dot_s_moved_down;  // walls handed to the lower neighbour along a (in this cell's frame)
  std::array<Q, 3> s_moved_down;        // their vector-area component a
};

}  // namespace

struct ExactCells::Impl {
  const Grid& grid;
  const Body& body;
  const mesh::Crossings& crossings;
  const Buffer<mesh::CellTriangle>& candidates;
  std::array<std::int64_t, 3> stride;

  // Room for one clip's exact numbers, reused from polygon to polygon: a rational assigned anew
  // keeps its limbs, where one built for each step allocated them (a fifth of the exact path's
  // time was malloc and free).
  struct ClipRoom {
    std::array<QVec, 3> corner;  // the candidate's corners
    QVec normal;                 // its (p1 - p0) x (p2 - p0), once a line point needs it
    bool has_normal = false;
    std::vector<QVec> q;         // the polygon's points relative to the cell's low corner
    QVec twice_area;
    Q t1, t2, step;
    mesh::ClippedPolygon poly, scratch;
  };

  // A candidate's corners into the room, for exact_point.
  static void load_triangle(const mesh::TriangleView& t, ClipRoom& room) {
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) room.corner[c][k] = (*t.corner[c])[k];
    room.has_normal = false;
  }

  // The exact point a clipped vertex of the loaded triangle stands for, from how it was made (never
  // from its rounding), into p.
  static void exact_point(const mesh::ClipVertex& v, ClipRoom& room, QVec& p) {
    switch (v.kind) {
      case mesh::ClipVertex::kCorner:
        p = room.corner[v.index];
        break;
      case mesh::ClipVertex::kEdge: {
        const QVec &p0 = room.corner[v.index], &p1 = room.corner[(v.index + 1) % 3];
        const int a = v.axis1;
        room.t1 = v.value1;
        room.t1 -= p0[a];
        room.t2 = p1[a] - p0[a];
        room.step = room.t1 / room.t2;  // along the edge, to the plane
        for (int k = 0; k < 3; ++k) {
          if (k == a) continue;
          p[k] = p1[k] - p0[k];
          p[k] *= room.step;
          p[k] += p0[k];
        }
        p[a] = v.value1;
        break;
      }
      case mesh::ClipVertex::kLine: {
        const QVec& p0 = room.corner[0];
        if (!room.has_normal) {
          const QVec e1 = qsub(room.corner[1], p0), e2 = qsub(room.corner[2], p0);
          room.normal = qcross(e1, e2);
          room.has_normal = true;
        }
        const QVec& n = room.normal;
        const int a = v.axis1, b = v.axis2, c = 3 - a - b;
        p[a] = v.value1;
        p[b] = v.value2;
        room.t1 = p[a] - p0[a];
        room.t1 *= n[a];
        room.t2 = p[b] - p0[b];
        room.t2 *= n[b];
        room.t1 += room.t2;
        room.t1 /= n[c];
        p[c] = p0[c] - room.t1;
        break;
      }
    }
  }

  ExactPieces clip(CellId id) const {
    ExactPieces out;
    const auto idx = grid.cell_index(id);
    const QVec low{Q(grid.plane[0][idx[0]]), Q(grid.plane[1][idx[1]]), Q(grid.plane[2][idx[2]])};
    auto [b, e] = std::equal_range(candidates.begin(), candidates.end(), mesh::CellTriangle{std::uint32_t(id), 0},
                                   [](const mesh::CellTriangle& x, const mesh::CellTriangle& y) { return x.cell < y.cell; });
    ClipRoom room;
    for (auto it = b; it != e; ++it) {
      const auto t = mesh::TriangleView::of(body.mesh, it->triangle);
      if (!mesh::clip_triangle_to_cell(grid, t, idx, room.poly, room.scratch)) continue;
      load_triangle(t, room);
      const std::size_t n = room.poly.vertices.size();
      if (room.q.size() < n) room.q.resize(n);
      for (std::size_t k = 0; k < n; ++k) {
        exact_point(room.poly.vertices[k], room, room.q[k]);
        for (int a = 0; a < 3; ++a) room.q[k][a] -= low[a];
      }
      QVec& s = room.twice_area;
      for (auto& x : s) x = 0;
      for (std::size_t k = 0; k < n; ++k) {
        const QVec& q0 = room.q[k];
        const QVec& q1 = room.q[k + 1 == n ? 0 : k + 1];
        const auto& sup = room.poly.supports[k];
        const int on_low_plane = sup.plane_axis >= 0 && sup.value == grid.plane[sup.plane_axis][idx[sup.plane_axis]] ? sup.plane_axis : -1;
        for (int a = 0; a < 3; ++a) {
          const int u = next_axis(a), v = next_axis(u);
          room.t1 = q0[u] * q1[v];
          room.t2 = q0[v] * q1[u];
          room.t1 -= room.t2;  // (q0 x q1)[a]
          s[a] += room.t1;
          if (a == on_low_plane) out.green[a] += room.t1;  // Green's term of an edge on the low plane a
        }
      }
      for (auto& x : s) mpq_div_2exp(x.get_mpq_t(), x.get_mpq_t(), 1);  // the vector area
      const QVec& q0 = room.q[0];
      Q pS = q0[0] * s[0];
      room.t1 = q0[1] * s[1];
      pS += room.t1;
      room.t1 = q0[2] * s[2];
      pS += room.t1;
      int wall_axis = -1;
      for (int a = 0; a < 3 && wall_axis < 0; ++a)
        if ((*t.corner[0])[a] == grid.plane[a][idx[a]] && (*t.corner[1])[a] == grid.plane[a][idx[a]] &&
            (*t.corner[2])[a] == grid.plane[a][idx[a]])
          wall_axis = a;
      if (wall_axis >= 0 && t.normal_sign[wall_axis] > 0) {
        out.wall[wall_axis] += s[wall_axis];
        out.p_dot_s_moved_down[wall_axis] += pS;
        out.s_moved_down[wall_axis] += s[wall_axis];
      } else {
        out.p_dot_s_kept += pS;
      }
    }
    return out;
  }

  Q edge_length(int d, std::int64_t n1, std::int64_t n2, std::int64_t interval) const {
    const auto& lc = crossings.lines[d];
    const std::int64_t line = grid.line_id(d, n1, n2);
    auto b = lc.crossings.begin() + lc.offset[line], e = lc.crossings.begin() + lc.offset[line + 1];
    auto it = std::lower_bound(b, e, interval, [](const mesh::Crossing& c, std::int64_t n) { return c.interval < n; });
    if (it == e) return 0;
    const Q lo(grid.plane[d][interval]), h = Q(grid.plane[d][interval + 1]) - lo;
    Q length = it->winding_before ? h : Q(0);
    const int u = next_axis(d), v = next_axis(u);
    ClipRoom room;
    QVec p;
    for (; it != e && it->interval == interval; ++it) {
      load_triangle(mesh::TriangleView::of(body.mesh, it->triangle), room);
      mesh::ClipVertex lv;
      lv.kind = mesh::ClipVertex::kLine;
      int a = u, bb = v;
      double A = grid.plane[u][n1], B = grid.plane[v][n2];
      if (bb < a) std::swap(a, bb), std::swap(A, B);
      lv.axis1 = std::int8_t(a), lv.axis2 = std::int8_t(bb), lv.value1 = A, lv.value2 = B;
      exact_point(lv, room, p);
      const Q& tc = p[d];
      length += it->sign * (h - (tc - lo));
    }
    return length;
  }

  Q face_area(int a, std::int64_t p, std::int64_t j, std::int64_t k, const ExactPieces* plus) const {
    const int b = next_axis(a), c = next_axis(b);
    const Q hb = Q(grid.plane[b][j + 1]) - grid.plane[b][j], hc = Q(grid.plane[c][k + 1]) - grid.plane[c][k];
    Q twice = hb * edge_length(c, p, j + 1, k) + hc * edge_length(b, k + 1, p, j);
    Q wall = 0;
    if (plus) twice += plus->green[a], wall = plus->wall[a];
    return twice / 2 - wall;
  }

  // The cells whose pieces the values of cell `id` need: its own, then its upper neighbours' along
  // x, y, z where it has them (the walls they hand down, the sums on their low faces).
  template <class F>
  void for_each_needed(CellId id, F&& f) const {
    const auto idx = grid.cell_index(id);
    f(id);
    for (int a = 0; a < 3; ++a)
      if (idx[a] + 1 < grid.dims[a]) f(id + stride[a]);
  }

  // A cell's values from its own pieces and its upper neighbours' (none where it has no upper
  // neighbour along that axis).
  CellValues combine(CellId id, const ExactPieces& own, const std::array<const ExactPieces*, 3>& uppers) const {
    const auto idx = grid.cell_index(id);
    Q three_v = own.p_dot_s_kept;
    CellValues out;
    for (int a = 0; a < 3; ++a) {
      const int u = next_axis(a), v = next_axis(u);
      const Q h = Q(grid.plane[a][idx[a] + 1]) - grid.plane[a][idx[a]];
      const Q full = (Q(grid.plane[u][idx[u] + 1]) - grid.plane[u][idx[u]]) * (Q(grid.plane[v][idx[v] + 1]) - grid.plane[v][idx[v]]);
      const ExactPieces* upper = uppers[a];
      if (upper) {
        // Walls the upper neighbour hands down: in this cell's frame p shifts by h along a.
        three_v += upper->p_dot_s_moved_down[a] + h * upper->s_moved_down[a];
      }
      const Q lo = face_area(a, idx[a], idx[u], idx[v], &own);
      const Q hi = face_area(a, idx[a] + 1, idx[u], idx[v], upper);
      out.af[2 * a] = Q(lo / full).get_d();
      out.af[2 * a + 1] = Q(hi / full).get_d();
      three_v += h * hi;
    }
    const Q volume = (Q(grid.plane[0][idx[0] + 1]) - grid.plane[0][idx[0]]) * (Q(grid.plane[1][idx[1] + 1]) - grid.plane[1][idx[1]]) *
                     (Q(grid.plane[2][idx[2] + 1]) - grid.plane[2][idx[2]]);
    out.vf = Q(three_v / 3 / volume).get_d();
    return out;
  }

  // Clipping is nearly all of the exact path's time (94% of --verify-exact on the pulley), and a
  // cell's pieces serve up to four cells: itself and its lower neighbours. So each window of cells
  // (whole slabs of constant z, about kWindowPieces pieces; a piece holds 13 rationals) clips each
  // cell it needs once, side by side, and then combines. Only the slab above a window is clipped
  // again by the next one.
  static constexpr std::size_t kWindowPieces = 1 << 14;
  static constexpr std::size_t kPiecesAChunk = 4;  // about 0.2 ms each
  std::vector<CellValues> compute(const std::vector<CellId>& cells, Threads threads) const {
    std::vector<CellValues> out(cells.size());
    const CellId slab = grid.dims[0] * grid.dims[1];
    std::vector<CellId> needed;
    for (std::size_t begin = 0, end = 0; begin < cells.size(); begin = end) {
      needed.clear();
      while (end < cells.size()) {
        std::size_t e = end;
        while (e < cells.size() && cells[e] / slab == cells[end] / slab) ++e;
        if (end > begin && needed.size() + 4 * (e - end) > kWindowPieces) break;
        for (std::size_t k = end; k < e; ++k) for_each_needed(cells[k], [&](CellId n) { needed.push_back(n); });
        end = e;
      }
      std::sort(needed.begin(), needed.end());
      needed.erase(std::unique(needed.begin(), needed.end()), needed.end());
      std::vector<ExactPieces> pieces(needed.size());
      const auto piece_bounds = chunk_bounds(needed.size(), kPiecesAChunk);
      parallel_for(piece_bounds.size() - 1, threads, [&](std::size_t c) {
        for (std::size_t i = piece_bounds[c]; i < piece_bounds[c + 1]; ++i) pieces[i] = clip(needed[i]);
      });
      const auto pieces_of = [&](CellId n) { return &pieces[std::size_t(std::lower_bound(needed.begin(), needed.end(), n) - needed.begin())]; };
      const auto cell_bounds = chunk_bounds(end - begin, kPiecesAChunk);
      parallel_for(cell_bounds.size() - 1, threads, [&](std::size_t c) {
        for (std::size_t k = begin + cell_bounds[c]; k < begin + cell_bounds[c + 1]; ++k) {
          const auto idx = grid.cell_index(cells[k]);
          std::array<const ExactPieces*, 3> uppers{};
          for (int a = 0; a < 3; ++a)
            if (idx[a] + 1 < grid.dims[a]) uppers[a] = pieces_of(cells[k] + stride[a]);
          out[k] = combine(cells[k], *pieces_of(cells[k]), uppers);
        }
      });
    }
    return out;
  }
};

ExactCells::ExactCells(const Grid& grid, const Body& body, const mesh::Crossings& crossings, const Buffer<mesh::CellTriangle>& candidates)
    : impl_(std::make_unique<Impl>(grid, body, crossings, candidates, std::array<std::int64_t, 3>{1, grid.dims[0], grid.dims[0] * grid.dims[1]})) {}
ExactCells::~ExactCells() = default;
std::vector<CellValues> ExactCells::compute(const std::vector<CellId>& cells, Threads threads) const {
  if (!std::is_sorted(cells.begin(), cells.end()) || std::adjacent_find(cells.begin(), cells.end()) != cells.end())
    throw std::logic_error("ExactCells::compute: cells not in increasing order");
  return impl_->compute(cells, threads);
}

std::size_t recompute_flagged(const Grid& grid, const Body& body, const mesh::Crossings& crossings, mesh::BodyCells& cells, Threads threads) {
  std::vector<std::size_t> flagged;
  for (std::size_t i = 0; i < cells.cells.size(); ++i)
    if (cells.cells[i].flagged && cells.cells[i].cut) flagged.push_back(i);
  if (flagged.empty()) return 0;
  std::vector<CellId> ids(flagged.size());
  for (std::size_t k = 0; k < flagged.size(); ++k) ids[k] = cells.cells[flagged[k]].cell;
  const std::vector<CellValues> values = ExactCells(grid, body, crossings, cells.candidates).compute(ids, threads);
  const std::array<std::int64_t, 3> stride{1, grid.dims[0], grid.dims[0] * grid.dims[1]};
  for (std::size_t k = 0; k < flagged.size(); ++k) {
    auto& c = cells.cells[flagged[k]];
    c.vf = values[k].vf;
    c.af = values[k].af;
    const auto idx = grid.cell_index(c.cell);
    for (int d = 0; d < 6; ++d) {
      const int a = d / 2, side = d % 2 ? 1 : -1;
      if (idx[a] + side < 0 || idx[a] + side >= grid.dims[a]) continue;
      const CellId n = c.cell + side * stride[a];
      auto it = std::lower_bound(cells.cells.begin(), cells.cells.end(), n, [](const mesh::CutCell& x, CellId v) { return x.cell < v; });
      if (it != cells.cells.end() && it->cell == n) it->af[d ^ 1] = c.af[d];
    }
  }
  return flagged.size();
}

void verify_exact(const Grid& grid, const Body& body, const mesh::Crossings& crossings, const mesh::BodyCells& cells, double tolerance,
                  Threads threads, VerifyReport& report) {
  const auto t0 = std::chrono::steady_clock::now();
  report.method = "exact";
  const ExactCells ex(grid, body, crossings, cells.candidates);
  std::vector<const mesh::CutCell*> cut;
  std::vector<CellId> ids;
  for (const auto& c : cells.cells)
    if (c.cut) cut.push_back(&c), ids.push_back(c.cell);
  const std::vector<CellValues> values = ex.compute(ids, threads);
  for (std::size_t k = 0; k < cut.size(); ++k) {
    const auto& c = *cut[k];
    ++report.cells;
    auto check = [&](const std::string& q, double fast, double exact, double& max) {
      const double d = std::abs(fast - exact);
      max = std::max(max, d);
      if (d > tolerance) report.over_tolerance.push_back({c.cell, body.id, q, fast, exact});
    };
    check("vf", c.vf, values[k].vf, report.max_vf);
    for (int d = 0; d < 6; ++d) check("af[" + std::to_string(d) + "]", c.af[d], values[k].af[d], report.max_af);
    // A cut cell the exact path finds empty or full, with no partial face, is classified otherwise.
    const bool trivially_full_or_empty = (values[k].vf == 0 || values[k].vf == 1) &&
                                         std::all_of(values[k].af.begin(), values[k].af.end(), [&](double a) { return a == values[k].vf; });
    report.classification_mismatches += trivially_full_or_empty;
  }
  report.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace cutcell::exact
