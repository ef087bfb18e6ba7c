#include <cutcell/candidates.hpp>
#include <cutcell/clip.hpp>
#include <cutcell/fractions.hpp>
#include <cutcell/parallel.hpp>

#include "geometry/predicates.hpp"

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <stdexcept>
#include <string>

namespace cutcell::mesh {
namespace {

// One cell's clipping: the sums over its body faces that its record needs, and what its own
// pieces say about its three low faces (the faces it shares with its lower neighbours): Green's
// segment sum and the area of walls moved to the neighbour. Trivial (no member initialisers), so
// that sizing the array of them writes nothing: the clip chunks fill it side by side.
struct CellClip {
  CellId cell;
  std::uint64_t first_face;  // into BodyCells::faces
  std::uint32_t face_count;
  bool has_low;     // its own triangles reach it: the low-face sums are its own
  bool degenerate;  // its clipping needed exact predicates
  bool cut;         // a body face of non-zero area that does not lie in a face of the cell
  std::array<double, 3> green, wall;
  double three_v, magnitude;  // sum of p . S over its body faces, and of their magnitudes
  Vec3 closure;               // sum of S
};

// A candidate whose triangle lies in the low face of its cell on axis `axis`, the solid on the -
// side: by the wall rule its polygon belongs to the lower neighbour, which comes first in cell
// order. It is clipped before the chunks run, so that the lower cell can take it as its own and
// the cell itself still adds it to its low-face sums.
struct Wall {
  std::size_t candidate;
  CellId target;  // the lower neighbour
  int axis;
  bool reached;  // the triangle has a part in its cell
  bool exact;    // clipping it needed exact predicates
  ClippedPolygon polygon;
};

// Axis a for which the whole triangle lies in plane a = value (-1 if none).
int coplanar_axis(const TriangleView& t, const std::array<double, 3>& low) {
  for (int a = 0; a < 3; ++a)
    if ((*t.corner[0])[a] == low[a] && (*t.corner[1])[a] == low[a] && (*t.corner[2])[a] == low[a]) return a;
  return -1;
}

bool lies_in_axis_plane(const TriangleView& t) {
  for (int a = 0; a < 3; ++a)
    if ((*t.corner[0])[a] == (*t.corner[1])[a] && (*t.corner[1])[a] == (*t.corner[2])[a]) return true;
  return false;
}

// One chunk of candidate cells in the clip phase: where its next point, body face and cell record
// go, each in its own stretch of the shared arrays (room for the most it can give), and where the
// stretches begin and end.
struct ClipChunk {
  std::uint64_t next_point = 0, points_end = 0;
  std::uint64_t faces_begin = 0, next_face = 0, faces_end = 0;
  std::size_t cells_begin = 0, next_cell = 0, cells_end = 0;
  std::size_t walls_in_begin = 0, walls_in_end = 0;  // into walls_by_target_: the walls its cells take
};

class CellBuilder {
 public:
  CellBuilder(const Grid& grid, const Body& body, const Crossings& crossings)
      : grid_(grid), body_(body), crossings_(crossings), stride_{1, grid.dims[0], grid.dims[0] * grid.dims[1]} {}

  BodyCells build(Threads threads) {
    BodyCells out;
    out.body = body_.id;
    // (triangles) -> (cell, triangle) candidates
    out.candidates = find_candidates(grid_, body_.mesh, threads);
    const auto& candidates = out.candidates;
    // (candidates) -> (body faces, cell sums), in chunks that end where a cell ends
    std::vector<std::size_t> bounds{0};
    const std::size_t grain = grain_for(candidates.size());
    for (std::size_t i = grain; i < candidates.size(); i += grain) {
      while (i < candidates.size() && candidates[i].cell == candidates[i - 1].cell) ++i;
      if (i < candidates.size()) bounds.push_back(i);
    }
    bounds.push_back(candidates.size());
    std::vector<ClipChunk> chunks(bounds.size() - 1);
    make_room(candidates, bounds, chunks, out, threads);
    faces_ = out.faces.data();
    records_ = cells_.data();
    points_ = out.points.data();
    parallel_fill(chunks, threads, [&](std::size_t c, ClipChunk& chunk) {
      ClippedPolygon poly, scratch;
      std::size_t wall = std::size_t(std::lower_bound(walls_.begin(), walls_.end(), bounds[c], [](const Wall& w, std::size_t i) {
                           return w.candidate < i;
                         }) - walls_.begin());
      std::size_t b = bounds[c], w = chunk.walls_in_begin;
      while (b < bounds[c + 1] || w < chunk.walls_in_end) {
        const CellId own = b < bounds[c + 1] ? candidates[b].cell : INT64_MAX;
        const CellId handed = w < chunk.walls_in_end ? walls_[walls_by_target_[w]].target : INT64_MAX;
        const CellId id = std::min(own, handed);
        std::size_t e = b, we = w;
        while (e < bounds[c + 1] && candidates[e].cell == id) ++e;
        while (we < chunk.walls_in_end && walls_[walls_by_target_[we]].target == id) ++we;
        clip_cell(candidates, id, b, e, w, we, wall, chunk, poly, scratch);
        b = e, w = we;
      }
    });
    // The stretches hold what the chunks gave and some unused room after it: the records and the
    // body faces move down to close the gaps (pages already written; a copy into fresh arrays had
    // the kernel zero 56 bytes a body face more). In chunk order, each moves only downwards.
    std::size_t cell_count = 0;
    std::uint64_t face_count = 0;
    for (const auto& chunk : chunks) {
      const std::uint64_t face_shift = chunk.faces_begin - face_count;
      const std::size_t records = chunk.next_cell - chunk.cells_begin;
      move_down(cells_, chunk.cells_begin, records, cell_count);
      for (std::size_t r = cell_count; r < cell_count + records; ++r) cells_[r].first_face -= face_shift;
      cell_count += records;
      move_down(out.faces, chunk.faces_begin, chunk.next_face - chunk.faces_begin, face_count);
      face_count += chunk.next_face - chunk.faces_begin;
    }
    cells_.resize(cell_count);
    out.faces.resize(face_count);
    walls_ = {};
    // (cell sums, low faces, crossings) -> (fractions). A cell whose pieces all moved away by the
    // wall rule still gets a record: its low node lies in the solid but the cell does not.
    out.cells.resize(cells_.size());
    const auto cell_bounds = chunk_bounds(cells_.size(), grain_for(cells_.size()));
    parallel_for(cell_bounds.size() - 1, threads, [&](std::size_t c) {
      if (cell_bounds[c] == cell_bounds[c + 1]) return;
      LowCursors lows = low_cursors(cells_[cell_bounds[c]].cell);
      for (std::size_t r = cell_bounds[c]; r < cell_bounds[c + 1]; ++r) out.cells[r] = finish_cell(cells_[r], lows);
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

  template <class T>
  static void move_down(Buffer<T>& v, std::size_t from, std::size_t n, std::size_t to) {
    if (from != to) std::copy(v.begin() + std::ptrdiff_t(from), v.begin() + std::ptrdiff_t(from + n), v.begin() + std::ptrdiff_t(to));
  }

  // Each chunk writes its polygons' points, its body faces and its cell records straight into its
  // own stretches of the output arrays, room for the most its candidates can give: the points for
  // most_clipped_corners each, never copied; a body face a candidate, a record a cell, and room
  // for the walls its cells take from their upper neighbours. Fresh memory costs up to 4 ms a MB
  // on the virtual machines this runs on (the hypervisor backs each page on its first touch), and
  // the huge page a stretch's used part ends in is faulted in whole, so the room is kept tight
  // (nine points a candidate left more than half of each stretch unused: the pulley at 129,500
  // cells, peak memory 104 -> 75 MB). Also finds and clips the walls.
  void make_room(const Buffer<CellTriangle>& candidates, const std::vector<std::size_t>& bounds, std::vector<ClipChunk>& chunks,
                 BodyCells& out, Threads threads) {
    const std::size_t triangles = body_.mesh.triangles.size();
    std::vector<std::uint8_t> most_corners(triangles), flat(triangles);
    const auto triangle_bounds = chunk_bounds(triangles, kGrain);
    parallel_for(triangle_bounds.size() - 1, threads, [&](std::size_t c) {
      for (std::size_t t = triangle_bounds[c]; t < triangle_bounds[c + 1]; ++t) {
        const TriangleView view = TriangleView::of(body_.mesh, std::uint32_t(t));
        most_corners[t] = most_clipped_corners(grid_, view);
        flat[t] = lies_in_axis_plane(view);
      }
    });
    std::vector<std::vector<Wall>> walls(chunks.size());
    std::vector<std::size_t> cells(chunks.size());
    parallel_fill(walls, threads, [&](std::size_t c, std::vector<Wall>& found) {
      // Summed here and stored once: the chunks' counts share cache lines.
      std::uint64_t room = 0;
      std::size_t cell_count = 0;
      ClippedPolygon scratch;
      for (std::size_t i = bounds[c]; i < bounds[c + 1]; ++i) {
        room += most_corners[candidates[i].triangle];
        cell_count += i == bounds[c] || candidates[i].cell != candidates[i - 1].cell;
        if (flat[candidates[i].triangle]) find_wall(candidates[i], i, found, scratch);
      }
      chunks[c].points_end = room;
      cells[c] = cell_count;
    });
    for (auto& found : walls)
      for (auto& w : found) walls_.push_back(std::move(w));
    walls_by_target_.resize(walls_.size());
    std::iota(walls_by_target_.begin(), walls_by_target_.end(), std::size_t(0));
    std::stable_sort(walls_by_target_.begin(), walls_by_target_.end(), [&](std::size_t x, std::size_t y) { return walls_[x].target < walls_[y].target; });
    // A wall's target belongs to the chunk whose cells' range holds it: the first chunk takes
    // those before every candidate cell, the last those after.
    std::uint64_t points = 0, faces = 0;
    std::size_t records = 0, w = 0;
    for (std::size_t c = 0; c < chunks.size(); ++c) {
      ClipChunk& chunk = chunks[c];
      chunk.walls_in_begin = w;
      const CellId next = c + 1 < chunks.size() ? candidates[bounds[c + 1]].cell : INT64_MAX;
      std::uint64_t handed_points = 0;
      while (w < walls_by_target_.size() && walls_[walls_by_target_[w]].target < next)
        handed_points += walls_[walls_by_target_[w++]].polygon.vertices.size();
      chunk.walls_in_end = w;
      const std::size_t handed = chunk.walls_in_end - chunk.walls_in_begin;
      chunk.next_point = points, chunk.points_end = points += chunk.points_end + handed_points;
      chunk.faces_begin = chunk.next_face = faces, chunk.faces_end = faces += bounds[c + 1] - bounds[c] + handed;
      chunk.cells_begin = chunk.next_cell = records, chunk.cells_end = records += cells[c] + handed;
    }
    out.points.resize(points);
    out.faces.resize(faces);
    cells_.resize(records);
  }

  void find_wall(const CellTriangle& candidate, std::size_t i, std::vector<Wall>& found, ClippedPolygon& scratch) const {
    const auto idx = grid_.cell_index(candidate.cell);
    const TriangleView t = TriangleView::of(body_.mesh, candidate.triangle);
    const int a = coplanar_axis(t, {grid_.plane[0][idx[0]], grid_.plane[1][idx[1]], grid_.plane[2][idx[2]]});
    if (a < 0 || t.normal_sign[a] <= 0) return;
    Wall w{i, candidate.cell - stride_[a], a, false, false, {}};
    const std::uint64_t exact_before = geometry::thread_exact_count();
    w.reached = clip_triangle_to_cell(grid_, t, idx, w.polygon, scratch);
    w.exact = geometry::thread_exact_count() != exact_before;
    found.push_back(std::move(w));
  }

  // The vector area of a clipped polygon, relative to `low`; adds Green's terms of its edges on
  // the low planes to `green`, and writes its points at `next_point` (each when given).
  Vec3 sum_polygon(const ClippedPolygon& poly, const Vec3& low, std::array<double, 3>* green, std::uint64_t* next_point) const {
    const std::size_t n = poly.vertices.size();
    Vec3 s{0, 0, 0};
    for (std::size_t k = 0; k < n; ++k) {
      const Vec3 q0 = poly.vertices[k].p - low;
      const Vec3 q1 = poly.vertices[k + 1 == n ? 0 : k + 1].p - low;  // not %: a division a vertex showed
      s = s + 0.5 * cross(q0, q1);
      const EdgeSupport& sup = poly.supports[k];
      if (green && sup.plane_axis >= 0 && sup.value == low[sup.plane_axis]) {
        const int a = sup.plane_axis, u = next_axis(a), v = next_axis(u);
        (*green)[a] += q0[u] * q1[v] - q0[v] * q1[u];
      }
      if (next_point) points_[(*next_point)++] = poly.vertices[k].p;
    }
    return s;
  }

  Vec3 low_corner(const std::array<std::int64_t, 3>& idx) const { return {grid_.plane[0][idx[0]], grid_.plane[1][idx[1]], grid_.plane[2][idx[2]]}; }

  // Stores a body face of cell `rec` and adds it to the record's sums. `on_face`: it lies in a
  // face plane of the cell. Written field by field in its place: a face built on the stack a
  // field at a time and copied whole stalled the copy on store forwarding.
  void add_face(CellClip& rec, ClipChunk& chunk, std::uint64_t first_point, const Vec3& vector_area, std::uint32_t triangle,
                std::uint32_t point_count, double p_dot_s, bool on_face, double face_scale) const {
    if (chunk.next_face == chunk.faces_end) throw std::logic_error("more body faces in a clip chunk than its room");
    BodyFace& face = faces_[chunk.next_face++];
    face.first_point = first_point;
    face.vector_area = vector_area;
    face.triangle = triangle;
    face.point_count = point_count;
    ++rec.face_count;
    rec.three_v += p_dot_s;
    rec.magnitude += std::abs(p_dot_s);
    rec.closure = rec.closure + vector_area;
    if (!on_face && norm(vector_area) > 1e-13 * face_scale) rec.cut = true;
  }

  void check_point_room(const ClipChunk& chunk, std::size_t n) const {
    if (chunk.next_point + n > chunk.points_end) throw std::logic_error("a clipped triangle with " + std::to_string(n) + " corners, more than its room");
  }

  // Clips the cell's own candidates [b, e) (the walls among them were clipped already, walls_
  // from `wall` on in candidate order) and takes the walls handed to it, walls_by_target_[w, we).
  void clip_cell(const Buffer<CellTriangle>& cand, CellId id, std::size_t b, std::size_t e, std::size_t w, std::size_t we,
                 std::size_t& wall, ClipChunk& chunk, ClippedPolygon& poly, ClippedPolygon& scratch) const {
    const auto idx = grid_.cell_index(id);
    const Vec3 low = low_corner(idx);
    const double wx = grid_.width(0, idx[0]), wy = grid_.width(1, idx[1]), wz = grid_.width(2, idx[2]);
    const double face_scale = wx * wy + wy * wz + wz * wx;  // for "zero area" of a body face
    CellClip rec;
    rec.cell = id;
    rec.first_face = chunk.next_face;
    rec.face_count = 0;
    rec.has_low = rec.degenerate = rec.cut = false;
    rec.green = rec.wall = {0, 0, 0};
    rec.three_v = rec.magnitude = 0;
    rec.closure = {0, 0, 0};
    const std::uint64_t exact_before = geometry::thread_exact_count();
    for (std::size_t c = b; c < e; ++c) {
      const std::uint32_t tri = cand[c].triangle;
      while (wall < walls_.size() && walls_[wall].candidate < c) ++wall;
      if (wall < walls_.size() && walls_[wall].candidate == c) {
        const Wall& handed = walls_[wall];
        rec.degenerate |= handed.exact;
        if (!handed.reached) continue;
        rec.has_low = true;
        const Vec3 s = sum_polygon(handed.polygon, low, &rec.green, nullptr);
        // Wall rule: the solid is on the - side, so the polygon belongs to the lower cell and the
        // face's area fraction is what is strictly inside the solid.
        rec.wall[handed.axis] += s[handed.axis];
        continue;
      }
      const TriangleView t = TriangleView::of(body_.mesh, tri);
      if (!clip_triangle_to_cell(grid_, t, idx, poly, scratch)) continue;
      rec.has_low = true;
      check_point_room(chunk, poly.vertices.size());
      const std::uint64_t first_point = chunk.next_point;
      const Vec3 s = sum_polygon(poly, low, &rec.green, &chunk.next_point);
      add_face(rec, chunk, first_point, s, tri, std::uint32_t(poly.vertices.size()), dot(poly.vertices[0].p - low, s), coplanar_axis(t, low) >= 0,
               face_scale);
    }
    rec.degenerate |= geometry::thread_exact_count() != exact_before;
    for (std::size_t k = w; k < we; ++k) {
      const Wall& handed = walls_[walls_by_target_[k]];
      if (!handed.reached) continue;
      const CellTriangle& from = cand[handed.candidate];
      const Vec3 from_low = low_corner(grid_.cell_index(from.cell));
      const ClippedPolygon& p = handed.polygon;
      check_point_room(chunk, p.vertices.size());
      const std::uint64_t first_point = chunk.next_point;
      const Vec3 s = sum_polygon(p, from_low, nullptr, &chunk.next_point);
      const double p_dot_s = dot(p.vertices[0].p - from_low, s) + grid_.spacing[handed.axis] * s[handed.axis];
      add_face(rec, chunk, first_point, s, from.triangle, std::uint32_t(p.vertices.size()), p_dot_s, true, face_scale);
    }
    if (rec.has_low || rec.face_count > 0) {
      if (chunk.next_cell == chunk.cells_end) throw std::logic_error("more cells in a clip chunk than its room");
      records_[chunk.next_cell++] = rec;
    }
  }

  // Inside area of the face on plane p of axis a, spanning cell (j, k) on axes (a+1, a+2).
  // `plus`: the low-face sums of the cell above the face (null when there are none).
  double face_area(int a, std::int64_t p, std::int64_t j, std::int64_t k, const CellClip* plus) const {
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

  // Cursors into cells_ for cells taken in increasing order: at[0] for the cell itself, at[1 + a]
  // for its upper neighbour along a. Each target grows with the cell, so a cursor only moves
  // forward (a binary search per face took a tenth of the stage).
  struct LowCursors {
    std::array<std::size_t, 4> at{};
  };

  LowCursors low_cursors(CellId first) const {
    LowCursors c;
    for (int k = 0; k < 4; ++k) {
      const CellId id = first + (k == 0 ? 0 : stride_[k - 1]);
      c.at[k] = std::size_t(std::lower_bound(cells_.begin(), cells_.end(), id, [](const CellClip& l, CellId x) { return l.cell < x; }) - cells_.begin());
    }
    return c;
  }

  const CellClip* low_of(std::size_t& at, CellId id) const {
    while (at < cells_.size() && cells_[at].cell < id) ++at;
    return at < cells_.size() && cells_[at].cell == id && cells_[at].has_low ? &cells_[at] : nullptr;
  }

  CutCell finish_cell(const CellClip& rec, LowCursors& lows) const {
    const CellId id = rec.cell;
    const auto idx = grid_.cell_index(id);
    CutCell cell{};
    cell.cell = id;
    cell.first_face = rec.first_face;
    cell.face_count = rec.face_count;
    double three_v = rec.three_v, magnitude = rec.magnitude;  // magnitude: sum of |terms| of three_v
    Vec3 closure = rec.closure;
    const CellClip* own = low_of(lows.at[0], id);
    for (int a = 0; a < 3; ++a) {
      const int u = next_axis(a), v = next_axis(u);
      const CellClip* above = idx[a] + 1 < grid_.dims[a] ? low_of(lows.at[1 + a], id + stride_[a]) : nullptr;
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
    cell.cut = rec.cut;
    cell.exact_decisions = own && own->degenerate;
    if (!cell.cut) cell.vf = cell.vf > 0.5 ? 1.0 : 0.0;
    // Topology never rests on rounded points here (every decision is an exact predicate), so the
    // only place round-off can hurt is cancellation: a thin remain computed as the difference of
    // terms far larger than itself (a sliver plate). Those cells go to the exact path.
    if (cell.cut && std::abs(three_v) < 1e-3 * magnitude) cell.flagged = true;
    return cell;
  }

  const Grid& grid_;
  const Body& body_;
  const Crossings& crossings_;
  const std::array<std::int64_t, 3> stride_;
  std::vector<Wall> walls_;                     // in candidate order
  std::vector<std::size_t> walls_by_target_;    // into walls_, by target cell, then candidate
  Buffer<CellClip> cells_;                      // sorted by cell once the chunks' parts are packed
  CellClip* records_ = nullptr;                 // cells_, which the clip chunks fill
  BodyFace* faces_ = nullptr;                   // BodyCells::faces, likewise
  Vec3* points_ = nullptr;                      // BodyCells::points, likewise
};

}  // namespace

BodyCells compute_body_cells(const Grid& grid, const Body& body, const Crossings& crossings, Threads threads) {
  return CellBuilder(grid, body, crossings).build(threads);
}

}  // namespace cutcell::mesh
