// Self-intersections of a closed, welded mesh. The pairs to test are those whose boxes meet (found
// in a grid of cubes, see box_grid.hpp; CGAL's box intersection finds the pairs between two
// meshes, in surface_contacts); each pair is decided by the same rules as CGAL's
// self_intersections() (neighbours across an edge intersect only when folded flat onto each
// other; triangles sharing a corner only when one's opposite edge meets the other), but most pairs
// are settled by floating-point filters first. CGAL's version went to exact arithmetic for every
// flat pair of neighbours on a face parallel to an axis (its coplanarity test is then exactly
// zero, and so is one projection of its coplanar orientation): about half of the validation time
// on the casting set. What the filters cannot settle goes to CGAL's exact (Epick) triangle and
// segment tests.
#include "geometry/cgal_mesh.hpp"
#include "geometry/box_grid.hpp"
#include "geometry/predicates.hpp"

#include <cutcell/error.hpp>
#include <cutcell/geometry.hpp>
#include <cutcell/parallel.hpp>

#include <CGAL/Intersections_3/Segment_3_Triangle_3.h>
#include <CGAL/Intersections_3/Triangle_3_Triangle_3.h>
#include <CGAL/box_intersection_d.h>

#include <algorithm>
#include <cmath>
#include <atomic>
#include <bit>
#include <exception>
#include <iterator>
#include <optional>

namespace cutcell::geometry {
namespace {

// A triangle's box whose id is the triangle's index: it survives the copies the algorithm makes of
// its sequences (an address id would not: boxes as values then lose pairs, and boxes behind
// pointers validated the casting set in 0.22 s against 0.16 s) and needs no global counter
// (CGAL's ID_EXPLICIT has one).
class Box : public CGAL::Box_intersection_d::Box_d<float, 3, CGAL::Box_intersection_d::ID_NONE> {
 public:
  using ID = std::size_t;
  Box(float lo[3], float hi[3], std::uint32_t t) : Box_d(lo, hi), t_(t) {}
  ID id() const { return t_; }
  std::uint32_t info() const { return t_; }

 private:
  std::uint32_t t_;
};
using Point = detail::Kernel::Point_3;

// Below this many boxes CGAL's box intersection compares all pairs: its self_intersections() uses
// the same; the default (10) made validating fandisk_large 25% slower when this test still used it.
constexpr std::ptrdiff_t kCutoff = 2000;

detail::FloatBox float_box_of(const TriangleMesh& m, std::uint32_t t) {
  detail::FloatBox b;
  for (int a = 0; a < 3; ++a) {
    double l = m.vertices[m.triangles[t][0]][a], h = l;
    for (int c = 1; c < 3; ++c) l = std::min(l, m.vertices[m.triangles[t][c]][a]), h = std::max(h, m.vertices[m.triangles[t][c]][a]);
    // Single precision: half the bytes a box. Rounding is monotone, so boxes that overlap still do
    // (the pairs it adds are settled by the pair test like any other).
    b.lo[a] = float(l), b.hi[a] = float(h);
  }
  return b;
}
Box box_of(const TriangleMesh& m, std::uint32_t t) {
  detail::FloatBox b = float_box_of(m, t);
  return Box(b.lo.data(), b.hi.data(), t);
}

Point point(const Vec3& p) { return Point(p[0], p[1], p[2]); }

// A coordinate plane onto which triangle (a, b, c) projects with non-zero area, and the sign of
// that area (the normal's dominant axis first: there the filter decides).
struct Projection {
  int x, y, sign;
};
Projection projection_of(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 n = cross(b - a, c - a);
  int axis = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(n[k]) > std::abs(n[axis])) axis = k;
  for (int k = 0; k < 3; ++k, axis = next_axis(axis)) {
    const int x = next_axis(axis), y = next_axis(x);
    if (const int s = orient2d(a[x], a[y], b[x], b[y], c[x], c[y])) return {x, y, s};
  }
  return {0, 1, 0};  // collinear corners: check_topology drops such facets before
}

int side_in(const Projection& p, const Vec3& a, const Vec3& b, const Vec3& q) {
  return orient2d_filtered(a[p.x], a[p.y], b[p.x], b[p.y], q[p.x], q[p.y]);
}

// Neighbours across edge (u, v) with opposite corners r and s overlap only when all four points
// are coplanar and r, s lie on the same side of the edge. The side is decided first, in a
// projection where (u, v, r) has area `p` (that of its triangle: u, v, r are its corners in
// turn): for coplanar points it is the side in their plane, and "opposite sides" answers no
// whether or not they are coplanar.
bool folded_onto_each_other(const Vec3& u, const Vec3& v, const Vec3& r, const Vec3& s, const Projection& p) {
  if (orient2d(u[p.x], u[p.y], v[p.x], v[p.y], s[p.x], s[p.y]) != p.sign) return false;
  return orient3d(u, v, r, s) == 0;
}

// A triangle's plane: the filter, or for a triangle whose corners share one coordinate (faces
// parallel to an axis are most of a machined part, and a cap's fan is in hundreds of pairs of
// coplanar triangles) that axis and value, whose side is an exact comparison.
struct TrianglePlane {
  PlaneFilter filter;
  int flat_axis;  // -1: none
  double value;
  int side(const Vec3& d) const { return flat_axis < 0 ? filter.side(d) : (d[flat_axis] > value) - (d[flat_axis] < value); }
};
TrianglePlane plane_of(const Vec3& a, const Vec3& b, const Vec3& c) {
  for (int k = 0; k < 3; ++k)
    if (a[k] == b[k] && a[k] == c[k]) return {PlaneFilter(a, b, c), k, a[k]};
  return {PlaneFilter(a, b, c), -1, 0.0};
}

// Whether every corner of `other` not shared with t lies strictly on one side of t's plane, as
// far as the filter can tell: then the triangles meet at most in their shared corners.
bool strictly_on_one_side_of_plane(const TrianglePlane& plane, const std::array<const Vec3*, 3>& other, const std::array<bool, 3>& shared) {
  int side = 0;
  for (int k = 0; k < 3; ++k) {
    if (shared[k]) continue;
    const int o = plane.side(*other[k]);
    if (o == kUndecided || o == 0 || (side && o != side)) return false;
    side = o;
  }
  return true;
}

// Whether, in a projection where t has area, a line through an edge of t has every corner of
// `other` that is not an endpoint of that edge strictly outside t: then the projections, and so
// the triangles, meet at most in shared corners (a triangle projects one to one).
bool separated_by_an_edge_line(const std::array<const Vec3*, 3>& t, const std::array<std::uint32_t, 3>& ti,
                               const std::array<const Vec3*, 3>& other, const std::array<std::uint32_t, 3>& oi,
                               const Projection& p) {
  if (p.sign == 0) return false;
  for (int e = 0; e < 3; ++e) {
    const int e1 = (e + 1) % 3;
    bool separates = true;
    for (int k = 0; k < 3 && separates; ++k) {
      if (oi[k] == ti[e] || oi[k] == ti[e1]) continue;
      separates = side_in(p, *t[e], *t[e1], *other[k]) == -p.sign;
    }
    if (separates) return true;
  }
  return false;
}

// Whether direction d (from v) lies in the turn from a to b, counter-clockwise when s = 1 (a turn
// of less than half a circle), past a and up to b: (a, b]. Exact, in the projection (x, y).
bool in_turn(const Vec3& v, const Vec3& a, const Vec3& b, const Vec3& d, int x, int y, int s) {
  if (s * orient2d(v[x], v[y], a[x], a[y], d[x], d[y]) <= 0) return false;
  if (const int o = s * orient2d(v[x], v[y], d[x], d[y], b[x], b[y]); o != 0) return o > 0;
  // d and b collinear with v: the same direction, by the signs of exact differences
  const int k = d[x] != v[x] ? x : y;
  return (d[k] > v[k]) == (b[k] > v[k]);
}

// For each vertex and axis, whether the vertex's triangles that lie in the plane through it
// across that axis have disjoint angles at it: then two of them that share only the vertex meet
// only there. Such pairs are most of a flat face's: every two triangles of a fan round a centre
// have overlapping boxes (640,000 pairs on the sprue's two caps), and so have those of a
// corefined face round its corners (the casting set's union: 320,000). The angles are disjoint
// when the triangles turn the same way and, linked corner to corner, make one closed cycle round
// the vertex that goes round once, or one open chain that turns less than a full circle: the
// number of turns that pass the direction of the first corner (the chain's start) is then 1 for
// the cycle and 0 for the chain (more cycles or chains: not claimed). Bit a of a vertex: axis a.
// Only fans: a vertex of a few triangles has few pairs, settled fast by the pair test, while its
// turns can need exact arithmetic (a regular triangulation has corners in line through it):
// fandisk_large's stars took 9 ms against 0.8 for the rest of the set-up.
constexpr int kFan = 16;

std::vector<std::uint8_t> disjoint_flat_angles(const TriangleMesh& m, const std::vector<TrianglePlane>& planes,
                                               const std::vector<Projection>& projections) {
  const std::size_t n = m.vertices.size();
  std::vector<std::uint32_t> start(n + 1, 0);
  for (std::uint32_t t = 0; t < m.triangles.size(); ++t)
    if (planes[t].flat_axis >= 0)
      for (const auto v : m.triangles[t]) ++start[v + 1];
  for (std::size_t v = 0; v < n; ++v) start[v + 1] += start[v];
  std::vector<std::uint32_t> star(start.back()), fill(start.begin(), start.end() - 1);
  for (std::uint32_t t = 0; t < m.triangles.size(); ++t)
    if (planes[t].flat_axis >= 0)
      for (const auto v : m.triangles[t]) star[fill[v]++] = t;
  std::vector<std::uint8_t> disjoint(n, 0);
  std::vector<std::uint32_t> firsts, seconds, sorted_firsts, sorted_seconds;
  for (std::uint32_t v = 0; v < n; ++v) {
    int on_axis[3] = {0, 0, 0};
    for (std::uint32_t k = start[v]; k < start[v + 1]; ++k) ++on_axis[planes[star[k]].flat_axis];
    for (int axis = 0; axis < 3; ++axis) {
      if (on_axis[axis] < kFan) continue;
      firsts.clear(), seconds.clear();
      int sign = 0;
      bool same_turn = true;
      for (std::uint32_t k = start[v]; k < start[v + 1]; ++k) {
        const std::uint32_t t = star[k];
        if (planes[t].flat_axis != axis) continue;
        const Tri& c = m.triangles[t];
        const int i = c[0] == v ? 0 : c[1] == v ? 1 : 2;
        firsts.push_back(c[(i + 1) % 3]), seconds.push_back(c[(i + 2) % 3]);
        if (!sign) sign = projections[t].sign;
        same_turn = same_turn && projections[t].sign == sign && sign != 0;
      }
      if (!same_turn) continue;
      sorted_firsts = firsts, sorted_seconds = seconds;
      std::sort(sorted_firsts.begin(), sorted_firsts.end());
      std::sort(sorted_seconds.begin(), sorted_seconds.end());
      if (std::adjacent_find(sorted_firsts.begin(), sorted_firsts.end()) != sorted_firsts.end() ||
          std::adjacent_find(sorted_seconds.begin(), sorted_seconds.end()) != sorted_seconds.end())
        continue;  // a corner starts (or ends) two triangles: more than one cycle or chain meet here
      std::size_t unmatched = 0;
      std::uint32_t chain_start = firsts.front();
      for (const std::uint32_t f : firsts)
        if (!std::binary_search(sorted_seconds.begin(), sorted_seconds.end(), f)) ++unmatched, chain_start = f;
      if (unmatched > 1) continue;
      const int x = next_axis(axis), y = next_axis(x);
      const Vec3& d = m.vertices[chain_start];
      int turns = 0;
      for (std::size_t k = 0; k < firsts.size() && turns < 2; ++k)
        turns += in_turn(m.vertices[v], m.vertices[firsts[k]], m.vertices[seconds[k]], d, x, y, sign);
      if (turns == (unmatched ? 0 : 1)) disjoint[v] |= std::uint8_t(1u << axis);
    }
  }
  return disjoint;
}

// Per triangle, a fan it lies in: 1 + 3 v + a for a corner v whose triangles in the plane across
// axis a (the triangle's own) have disjoint angles there, the corner with the most flat triangles
// round it where there are several; 0 for none. Two triangles of one fan do not intersect: they
// share v, and their angles there are disjoint, so they meet only at v or along an edge from v
// with the other corners on either side of it (not folded). The pair test settles such pairs in
// a few steps, but a fan of n triangles makes n^2 / 2 of them (the sprue's caps, 640,000): the
// broad phase skips them (see BoxGrid::pairs_in_run). All 0 where 3 v + 3 would not fit 31 bits.
std::vector<std::uint32_t> fans_of(const TriangleMesh& m, const std::vector<TrianglePlane>& planes, const std::vector<std::uint8_t>& disjoint) {
  std::vector<std::uint32_t> fan(m.triangles.size(), 0);
  if (3 * std::uint64_t(m.vertices.size()) + 3 >= (std::uint64_t(1) << 31)) return fan;
  std::vector<std::uint32_t> flat_round(m.vertices.size(), 0);
  for (std::uint32_t t = 0; t < m.triangles.size(); ++t)
    if (planes[t].flat_axis >= 0)
      for (const auto v : m.triangles[t]) ++flat_round[v];
  for (std::uint32_t t = 0; t < m.triangles.size(); ++t) {
    const int axis = planes[t].flat_axis;
    if (axis < 0) continue;
    std::uint32_t best = UINT32_MAX;
    for (const auto v : m.triangles[t])
      if ((disjoint[v] >> axis & 1) && (best == UINT32_MAX || flat_round[v] > flat_round[best] || (flat_round[v] == flat_round[best] && v < best)))
        best = v;
    if (best != UINT32_MAX) fan[t] = 1 + 3 * best + std::uint32_t(axis);
  }
  return fan;
}

// Whether two triangles meet (touch or cross), exactly.
bool exact_triangles_meet(const std::array<const Vec3*, 3>& a, const std::array<const Vec3*, 3>& b) {
  using T = detail::Kernel::Triangle_3;
  return CGAL::do_intersect(T(point(*a[0]), point(*a[1]), point(*a[2])), T(point(*b[0]), point(*b[1]), point(*b[2])));
}

// The planes and projections of all triangles are computed once: a triangle of the union's cut
// faces is in hundreds of pairs (3.3 million pairs for 18,000 triangles on the casting set).
class PairTest {
 public:
  explicit PairTest(const TriangleMesh& m) : m_(m) {
    planes_.reserve(m.triangles.size());
    projections_.reserve(m.triangles.size());
    for (const auto& t : m.triangles) {
      planes_.push_back(plane_of(at(t[0]), at(t[1]), at(t[2])));
      projections_.push_back(projection_of(at(t[0]), at(t[1]), at(t[2])));
    }
    disjoint_angles_ = disjoint_flat_angles(m, planes_, projections_);
    fans_ = fans_of(m, planes_, disjoint_angles_);
  }

  // Per triangle, its fan (see fans_of): two triangles of one fan do not intersect. None where no
  // triangle is in a fan (the broad phase then has no sets to compare).
  const std::vector<std::uint32_t>* fans() const {
    return std::any_of(fans_.begin(), fans_.end(), [](std::uint32_t f) { return f != 0; }) ? &fans_ : nullptr;
  }

  bool intersect(std::uint32_t f, std::uint32_t g) const {
    const Tri &a = m_.triangles[f], &b = m_.triangles[g];
    std::array<bool, 3> a_shared{}, b_shared{};
    int shared = 0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (a[i] == b[j]) a_shared[i] = b_shared[j] = true, ++shared;
    if (shared == 3) return true;  // the same corners twice (check_topology refuses them first)
    if (shared == 2) {
      const int r = int(std::find(a_shared.begin(), a_shared.end(), false) - a_shared.begin());
      const int s = int(std::find(b_shared.begin(), b_shared.end(), false) - b_shared.begin());
      return folded_onto_each_other(at(a[(r + 1) % 3]), at(a[(r + 2) % 3]), at(a[r]), at(b[s]), projections_[f]);
    }
    if (shared == 1 && planes_[f].flat_axis >= 0 && planes_[f].flat_axis == planes_[g].flat_axis &&
        (disjoint_angles_[a[a_shared[0] ? 0 : a_shared[1] ? 1 : 2]] >> planes_[f].flat_axis & 1))
      return false;
    const std::array<const Vec3*, 3> pa{&at(a[0]), &at(a[1]), &at(a[2])}, pb{&at(b[0]), &at(b[1]), &at(b[2])};
    if (strictly_on_one_side_of_plane(planes_[f], pb, b_shared) || strictly_on_one_side_of_plane(planes_[g], pa, a_shared)) return false;
    if (separated_by_an_edge_line(pa, a, pb, b, projections_[f]) || separated_by_an_edge_line(pb, b, pa, a, projections_[g])) return false;
    return shared == 1 ? exact_beyond_shared_corner(a, b, a_shared, b_shared) : exact_triangles_meet(pa, pb);
  }

 private:
  const Vec3& at(std::uint32_t v) const { return m_.vertices[v]; }

  // CGAL's rule for a shared corner: an intersection iff the edge opposite it in one triangle
  // meets the other triangle.
  bool exact_beyond_shared_corner(const Tri& a, const Tri& b, const std::array<bool, 3>& as, const std::array<bool, 3>& bs) const {
    using T = detail::Kernel::Triangle_3;
    using S = detail::Kernel::Segment_3;
    const int i = int(std::find(as.begin(), as.end(), true) - as.begin());
    const int j = int(std::find(bs.begin(), bs.end(), true) - bs.begin());
    const T ta(point(at(a[0])), point(at(a[1])), point(at(a[2]))), tb(point(at(b[0])), point(at(b[1])), point(at(b[2])));
    return CGAL::do_intersect(ta, S(point(at(b[(j + 1) % 3])), point(at(b[(j + 2) % 3])))) ||
           CGAL::do_intersect(tb, S(point(at(a[(i + 1) % 3])), point(at(a[(i + 2) % 3]))));
  }

  const TriangleMesh& m_;
  std::vector<TrianglePlane> planes_;
  std::vector<Projection> projections_;
  std::vector<std::uint8_t> disjoint_angles_;  // per vertex: disjoint_flat_angles()
  std::vector<std::uint32_t> fans_;            // per triangle: fans_of()
};

}  // namespace

using Pairs = std::vector<std::pair<std::uint32_t, std::uint32_t>>;

// A copy of a mesh whose triangles are scattered through its file, in spatial order: its triangles
// along a Z-order curve through their centres (1,024 steps an axis; a radix sort by 10 bits three
// times), its vertices in the order of first use, and per triangle its index in the input. The
// pairs a cube of the grid finds then lie near each other in memory, with their planes and
// corners: a pulley with its facets shuffled validated in 0.13-0.19 s on one thread, 0.10-0.11 in
// this order (with CGAL's box intersection); with the grid, 48 against 38 ms on two threads (9 of
// 11 rounds). A file in a local order keeps it: the pulley's own order (ring by ring) beat every
// reordering (`BM_SelfIntersections` 52-55 ms against 60-72 in Z-order or along any axis, with
// CGAL's), and fandisk_large, scattered by this test, validates as fast in its own order as in
// this one with the grid (21 rounds, within 0.1 ms).
// The mesh a test works on: the input itself, or a copy of some of its triangles (in spatial
// order, or those near the changed ones, or both) with per triangle its index in the input.
struct TestedMesh {
  std::optional<TriangleMesh> copy;     // none: the input itself
  std::vector<std::uint32_t> original;  // with a copy
  std::uint32_t input_index(std::uint32_t t) const { return copy ? original[t] : t; }
};
// The triangles `which` of m in that order, their vertices in the order of first use.
TestedMesh copy_of(const TriangleMesh& m, std::vector<std::uint32_t> which) {
  TestedMesh out;
  TriangleMesh& copy = out.copy.emplace();
  copy.triangles.resize(which.size());
  std::vector<std::uint32_t> vertex(m.vertices.size(), UINT32_MAX);
  for (std::size_t k = 0; k < which.size(); ++k)
    for (int c = 0; c < 3; ++c) {
      std::uint32_t& v = vertex[m.triangles[which[k]][c]];
      if (v == UINT32_MAX) v = std::uint32_t(copy.vertices.size()), copy.vertices.push_back(m.vertices[m.triangles[which[k]][c]]);
      copy.triangles[k][c] = v;
    }
  out.original = std::move(which);
  return out;
}
// Whether fewer than 40% of the triangles share a corner with the triangle after them: meshers and
// CAD exporters write strips, fans and rings (the pulley 50%, the sprue 53%, turbine 90%);
// fandisk_large has 29% (validated 4.5 ms faster on two threads in spatial order, 15 of 20
// rounds), a shuffled file none.
bool scattered(const TriangleMesh& m) {
  std::size_t touching = 0;
  for (std::size_t t = 1; t < m.triangles.size(); ++t) {
    const Tri &a = m.triangles[t - 1], &b = m.triangles[t];
    touching += std::any_of(a.begin(), a.end(), [&](std::uint32_t v) { return v == b[0] || v == b[1] || v == b[2]; });
  }
  return 5 * touching < 2 * (m.triangles.size() - 1);
}
std::uint32_t spread_bits(std::uint32_t x) {  // 10 bits to every third of 30
  x &= 0x3ff;
  x = (x | x << 16) & 0x30000ff;
  x = (x | x << 8) & 0x300f00f;
  x = (x | x << 4) & 0x30c30c3;
  x = (x | x << 2) & 0x9249249;
  return x;
}
TestedMesh in_spatial_order(const TriangleMesh& m) {
  if (m.triangles.size() < 2 || !scattered(m)) return {};
  const auto [lo, hi] = vertex_bounds(m);
  std::vector<std::uint32_t> key(m.triangles.size()), order(m.triangles.size()), next(m.triangles.size());
  for (std::uint32_t t = 0; t < m.triangles.size(); ++t) {
    std::uint32_t k = 0;
    for (int a = 0; a < 3; ++a) {
      const double c = (m.vertices[m.triangles[t][0]][a] + m.vertices[m.triangles[t][1]][a] + m.vertices[m.triangles[t][2]][a]) / 3;
      const double u = hi[a] > lo[a] ? (c - lo[a]) / (hi[a] - lo[a]) : 0;
      k |= spread_bits(std::uint32_t(std::clamp(u, 0.0, 1.0) * 1023.0)) << a;
    }
    key[t] = k;
    order[t] = t;
  }
  for (int shift = 0; shift < 30; shift += 10) {
    std::array<std::uint32_t, 1025> start{};
    for (const auto t : order) ++start[(key[t] >> shift & 0x3ff) + 1];
    for (std::size_t b = 1; b < start.size(); ++b) start[b] += start[b - 1];
    for (const auto t : order) next[start[key[t] >> shift & 0x3ff]++] = t;
    order.swap(next);
  }
  return copy_of(m, std::move(order));
}

// The triangles a test of the changed ones needs, in the input's order: the changed ones and each
// other whose box meets a changed one's (no other pair holds a changed triangle). Found
// conservatively in a coarse grid of cubes over the changed boxes: a cube is marked where a
// changed box overlaps it, and a triangle kept whose box overlaps a marked cube (a point of two
// boxes' common part lies in a cube both overlap, the cube of a coordinate being monotone in it).
// A box's ranges of cubes are marked through a difference table, and whether a box's cubes hold
// a marked one is read off a table of sums, in eight lookups each whatever the box's size.
// The casting set's union: its 11,949 changed triangles and 4,761 others of its 46,150, found in
// 1.5 ms; the union -9.8 ms (A/B, 11 rounds at 129,500 cells, 8 better), the files the same.
std::vector<std::uint32_t> near_changed(const TriangleMesh& m, const std::vector<std::uint8_t>& changed) {
  std::vector<detail::FloatBox> boxes(m.triangles.size());
  std::array<double, 3> lo{}, hi{};
  std::vector<float> largest;
  for (std::uint32_t t = 0; t < m.triangles.size(); ++t) {
    const detail::FloatBox& b = boxes[t] = float_box_of(m, t);
    if (!changed[t]) continue;
    float side = 0;
    for (int a = 0; a < 3; ++a) {
      lo[a] = largest.empty() ? b.lo[a] : std::min(lo[a], double(b.lo[a]));
      hi[a] = largest.empty() ? b.hi[a] : std::max(hi[a], double(b.hi[a]));
      side = std::max(side, b.hi[a] - b.lo[a]);
    }
    largest.push_back(side);
  }
  if (largest.empty()) return {};
  const auto median = largest.begin() + std::ptrdiff_t(largest.size() / 2);
  std::nth_element(largest.begin(), median, largest.end());
  // Cubes of about a changed triangle's size, at most kMaxCubes of them (two tables of 4 bytes a cube).
  constexpr double kMaxCubes = 1 << 16;
  std::array<std::size_t, 3> n{};
  double side = std::max({double(*median), (hi[0] - lo[0]) / kMaxCubes, (hi[1] - lo[1]) / kMaxCubes, (hi[2] - lo[2]) / kMaxCubes,
                          std::numeric_limits<double>::min()});
  for (;; side *= 2) {
    for (int a = 0; a < 3; ++a) n[a] = std::size_t(std::min(std::floor((hi[a] - lo[a]) / side), kMaxCubes)) + 1;
    if (double(n[0]) * double(n[1]) * double(n[2]) <= kMaxCubes) break;
  }
  const auto cube = [&](int a, float x) {
    const double u = (double(x) - lo[a]) / side;  // other boxes reach beyond the changed ones'
    return u <= 0 ? std::size_t(0) : std::size_t(std::min(u, double(n[a] - 1)));
  };
  // Tables of (n + 1) entries an axis, the marks' sums one further along each than the cubes.
  const auto at = [&](std::size_t x, std::size_t y, std::size_t z) { return x + (n[0] + 1) * (y + (n[1] + 1) * z); };
  const auto sum_along_axes = [&](std::vector<std::int32_t>& table) {
    for (std::size_t z = 0; z <= n[2]; ++z)
      for (std::size_t y = 0; y <= n[1]; ++y)
        for (std::size_t x = 1; x <= n[0]; ++x) table[at(x, y, z)] += table[at(x - 1, y, z)];
    for (std::size_t z = 0; z <= n[2]; ++z)
      for (std::size_t y = 1; y <= n[1]; ++y)
        for (std::size_t x = 0; x <= n[0]; ++x) table[at(x, y, z)] += table[at(x, y - 1, z)];
    for (std::size_t z = 1; z <= n[2]; ++z)
      for (std::size_t y = 0; y <= n[1]; ++y)
        for (std::size_t x = 0; x <= n[0]; ++x) table[at(x, y, z)] += table[at(x, y, z - 1)];
  };
  // The eight corners of a box's cubes [l, h] in a table one further along each axis, and how
  // many of them are upper ones (h + 1).
  const auto corners = [&](const detail::FloatBox& b, auto&& f) {
    std::array<std::size_t, 3> l{}, h{};
    for (int a = 0; a < 3; ++a) l[a] = cube(a, b.lo[a]), h[a] = cube(a, b.hi[a]) + 1;
    for (int k = 0; k < 8; ++k) f(at(k & 1 ? h[0] : l[0], k & 2 ? h[1] : l[1], k & 4 ? h[2] : l[2]), std::popcount(unsigned(k)));
  };
  std::vector<std::int32_t> cover(at(n[0], n[1], n[2]) + 1, 0), marks(cover.size(), 0);
  for (std::uint32_t t = 0; t < m.triangles.size(); ++t)
    if (changed[t]) corners(boxes[t], [&](std::size_t i, int uppers) { cover[i] += uppers % 2 ? -1 : 1; });
  sum_along_axes(cover);  // how many changed boxes overlap each cube
  for (std::size_t z = 0; z < n[2]; ++z)
    for (std::size_t y = 0; y < n[1]; ++y)
      for (std::size_t x = 0; x < n[0]; ++x) marks[at(x + 1, y + 1, z + 1)] = cover[at(x, y, z)] > 0;
  sum_along_axes(marks);  // the marked cubes below and before each
  std::vector<std::uint32_t> near;
  for (std::uint32_t t = 0; t < m.triangles.size(); ++t) {
    const detail::FloatBox& b = boxes[t];
    bool apart = false;
    for (int a = 0; a < 3; ++a) apart = apart || b.hi[a] < lo[a] || b.lo[a] > hi[a];
    if (apart) continue;
    std::int32_t marked = 0;
    if (!changed[t]) corners(b, [&](std::size_t i, int uppers) { marked += uppers % 2 ? marks[i] : -marks[i]; });
    if (changed[t] || marked > 0) near.push_back(t);
  }
  return near;
}

// The input as the test takes it: with `changed`, only the triangles near the changed ones (where
// those are fewer than three quarters of all: copying more costs more than the tests it saves),
// and in spatial order where the triangles are scattered.
TestedMesh tested_mesh(const TriangleMesh& input, const std::vector<std::uint8_t>* changed) {
  TestedMesh near;
  if (changed) {
    std::vector<std::uint32_t> which = near_changed(input, *changed);
    if (4 * which.size() < 3 * input.triangles.size()) near = copy_of(input, std::move(which));
  }
  TestedMesh ordered = in_spatial_order(near.copy ? *near.copy : input);
  if (!ordered.copy) return near;
  if (near.copy)
    for (auto& t : ordered.original) t = near.original[t];
  return ordered;
}

struct SelfIntersectionTest::State {
  State(const TriangleMesh& input, const std::vector<std::uint8_t>* changed, std::size_t max_pairs, std::size_t part_count)
      : order(tested_mesh(input, changed)), mesh(order.copy ? *order.copy : input), test(mesh), boxes(boxes_of(mesh)),
        grid(boxes), max_pairs(max_pairs) {
    // With `changed`, pairs of unchanged triangles cannot intersect: only pairs with a changed
    // triangle are tested.
    if (changed) {
      wanted.resize(mesh.triangles.size());
      for (std::uint32_t t = 0; t < mesh.triangles.size(); ++t) wanted[t] = (*changed)[order.input_index(t)];
      if (std::none_of(wanted.begin(), wanted.end(), [](std::uint8_t w) { return w != 0; })) part_count = 0;
    }
    // Where the grid does not hold the boxes apart, CGAL's box intersection finds the pairs, on one
    // thread (its running time does not depend on how the boxes crowd).
    by_cgal = !grid.worth_it();
    if (part_count > 0) bounds = by_cgal ? std::vector<std::size_t>{0, 0} : grid.part_bounds(part_count);
    found.resize(bounds.empty() ? 0 : bounds.size() - 1);
    errors.resize(found.size());
  }
  static std::vector<detail::FloatBox> boxes_of(const TriangleMesh& m) {
    std::vector<detail::FloatBox> out;
    out.reserve(m.triangles.size());
    for (std::uint32_t t = 0; t < m.triangles.size(); ++t) out.push_back(float_box_of(m, t));
    return out;
  }
  // Each part keeps its smallest pairs, so the answer is the smallest max_pairs for any parts.
  void keep_smallest(Pairs& p) const {
    std::sort(p.begin(), p.end());
    if (p.size() > max_pairs) p.resize(max_pairs);
  }
  void test_part(std::size_t k) {
    Pairs out;
    const auto check = [&](std::uint32_t f, std::uint32_t g) {
      if (!test.intersect(f, g)) return;
      out.push_back(std::minmax(order.input_index(f), order.input_index(g)));
      if (out.size() >= 2 * max_pairs) keep_smallest(out);
    };
    const std::vector<std::uint8_t>* w = wanted.empty() ? nullptr : &wanted;
    if (by_cgal) {
      pairs_by_cgal(w, check);
    } else {
      detail::BoxGrid::Room room;
      const std::vector<std::uint32_t>* fans = test.fans();
      for (std::size_t r = bounds[k]; r < bounds[k + 1]; ++r) grid.pairs_in_run(r, w, room, check, fans);
    }
    keep_smallest(out);
    found[k] = std::move(out);
  }
  // The pairs of boxes that meet by CGAL's box intersection: with `wanted`, the wanted boxes among
  // themselves and against the rest, so that no pair comes up twice.
  template <class F>
  void pairs_by_cgal(const std::vector<std::uint8_t>* wanted, F& check) const {
    std::vector<Box> query, rest;
    for (std::uint32_t t = 0; t < boxes.size(); ++t) {
      detail::FloatBox b = boxes[t];  // CGAL's box takes its corners by non-const pointers
      (!wanted || (*wanted)[t] ? query : rest).emplace_back(b.lo.data(), b.hi.data(), t);
    }
    const auto meet = [&](const Box& a, const Box& b) { check(std::min(a.info(), b.info()), std::max(a.info(), b.info())); };
    CGAL::box_self_intersection_d(query.begin(), query.end(), meet, kCutoff);
    if (wanted) CGAL::box_intersection_d(query.begin(), query.end(), rest.begin(), rest.end(), meet, kCutoff);
  }

  const TestedMesh order;
  const TriangleMesh& mesh;  // the input or its copy (near the changed triangles, in spatial order)
  const PairTest test;
  const std::vector<detail::FloatBox> boxes;  // per triangle of `mesh`
  const detail::BoxGrid grid;
  const std::size_t max_pairs;
  std::vector<std::uint8_t> wanted;  // per triangle of `mesh`, with `changed`: whether it changed
  bool by_cgal = false;              // one part: CGAL's box intersection instead of the grid
  std::vector<std::size_t> bounds;   // of the parts, in the grid's runs
  std::vector<Pairs> found;
  std::vector<std::exception_ptr> errors;  // per part
  std::atomic<std::size_t> next{0};
};

SelfIntersectionTest::SelfIntersectionTest(const TriangleMesh& mesh, const std::vector<std::uint8_t>* changed, std::size_t max_pairs,
                                           std::size_t parts)
    : state_(max_pairs == 0 || mesh.triangles.empty()
                 ? nullptr
                 : std::make_unique<State>(mesh, changed, max_pairs, std::max<std::size_t>(parts, 1))) {}

SelfIntersectionTest::~SelfIntersectionTest() = default;

void SelfIntersectionTest::work(const std::function<void()>& before_each_part) {
  if (!state_) return;
  State& s = *state_;
  for (std::size_t k; (before_each_part ? before_each_part() : void()), (k = s.next.fetch_add(1)) < s.found.size();) {
    try {
      s.test_part(k);
    } catch (...) {
      s.errors[k] = std::current_exception();
    }
  }
}

void SelfIntersectionTest::cancel() {
  if (state_) state_->next = state_->found.size();
}

Pairs SelfIntersectionTest::pairs() {
  if (!state_) return {};
  for (const auto& e : state_->errors)
    if (e) std::rethrow_exception(e);
  Pairs all;
  for (const auto& p : state_->found) all.insert(all.end(), p.begin(), p.end());
  state_->keep_smallest(all);
  return all;
}

Pairs self_intersections(const TriangleMesh& mesh, const std::vector<std::uint8_t>* changed, std::size_t max_pairs, Threads threads) {
  SelfIntersectionTest test(mesh, changed, max_pairs, kSelfIntersectionPartsPerThread * std::size_t(threads.count()));
  parallel_for(std::size_t(threads.count()), threads, [&](std::size_t) { test.work(); });
  return test.pairs();
}

namespace {
struct BoxBounds {
  std::array<float, 3> lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
  template <class B>
  void add(const B& b) {
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], b.min_coord(a)), hi[a] = std::max(hi[a], b.max_coord(a));
  }
  template <class B>
  bool meets(const B& b) const {
    for (int a = 0; a < 3; ++a)
      if (b.max_coord(a) < lo[a] || hi[a] < b.min_coord(a)) return false;
    return true;
  }
  bool meets(const BoxBounds& o) const {
    for (int a = 0; a < 3; ++a)
      if (o.hi[a] < lo[a] || hi[a] < o.lo[a]) return false;
    return true;
  }
};

// A triangle's box with an id unique among all the meshes' boxes: CGAL's box intersection skips a
// pair whose ids are equal (it takes them for the same box) even between two sequences.
class TaggedBox : public CGAL::Box_intersection_d::Box_d<float, 3, CGAL::Box_intersection_d::ID_NONE> {
 public:
  using ID = std::size_t;
  TaggedBox(const Box& b, std::size_t id) : Box_d(b), id_(id), t_(b.info()) {}
  ID id() const { return id_; }
  std::uint32_t info() const { return t_; }

 private:
  std::size_t id_;
  std::uint32_t t_;
};

}  // namespace

SurfaceContacts surface_contacts(const std::vector<const TriangleMesh*>& meshes, const std::vector<std::pair<std::uint32_t, std::uint32_t>>& pairs) {
  std::vector<std::vector<TaggedBox>> boxes(meshes.size());
  std::vector<BoxBounds> bounds(meshes.size());
  std::size_t next_id = 0;
  SurfaceContacts out;
  out.meet.assign(pairs.size(), 0);
  out.near.resize(meshes.size());
  for (std::size_t i = 0; i < meshes.size(); ++i) out.near[i].assign(meshes[i]->triangles.size(), 0);
  for (const auto& [i, j] : pairs)
    for (const auto m : {i, j})
      if (boxes[m].empty() && !meshes[m]->triangles.empty()) {
        boxes[m].reserve(meshes[m]->triangles.size());
        for (std::uint32_t t = 0; t < meshes[m]->triangles.size(); ++t) {
          const Box b = box_of(*meshes[m], t);
          bounds[m].add(b);
          boxes[m].emplace_back(b, next_id++);
        }
      }
  // Boxes of triangles outside the other mesh's box are not swept.
  const auto within = [&](std::size_t i, const BoxBounds& b) {
    std::vector<TaggedBox> in;
    std::copy_if(boxes[i].begin(), boxes[i].end(), std::back_inserter(in), [&](const TaggedBox& x) { return b.meets(x); });
    return in;
  };
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const auto [i, j] = pairs[k];
    if (!bounds[i].meets(bounds[j])) continue;
    std::vector<TaggedBox> a = within(i, bounds[j]), b = within(j, bounds[i]);
    const TriangleMesh &mi = *meshes[i], &mj = *meshes[j];
    CGAL::box_intersection_d(a.begin(), a.end(), b.begin(), b.end(), [&](const TaggedBox& x, const TaggedBox& y) {
      out.near[i][x.info()] = out.near[j][y.info()] = 1;
      if (out.meet[k]) return;
      const Tri &s = mi.triangles[x.info()], &t = mj.triangles[y.info()];
      out.meet[k] = exact_triangles_meet({&mi.vertices[s[0]], &mi.vertices[s[1]], &mi.vertices[s[2]]},
                                         {&mj.vertices[t[0]], &mj.vertices[t[1]], &mj.vertices[t[2]]});
    }, kCutoff);
  }
  return out;
}

bool free_of_crossings_among(const TriangleMesh& mesh, const std::vector<std::uint8_t>& flagged) {
  // The flagged triangles alone, with their own vertices only (the set-up goes through every
  // vertex's star: the sprue has 1,606 near triangles of 27,200): the pairs tested are those
  // among them.
  std::vector<std::uint32_t> which;
  for (std::uint32_t t = 0; t < flagged.size(); ++t)
    if (flagged[t]) which.push_back(t);
  return self_intersections(*copy_of(mesh, std::move(which)).copy, nullptr, 1).empty();
}

namespace {
void fail_on_first_crossing(const Body& body, const Pairs& pairs) {
  if (pairs.empty()) return;
  const auto& pair = pairs.front();
  fail(ErrorKind::Geometry, body.source + ": the surface intersects itself: facets " + std::to_string(body.mesh.facet[pair.first]) + " and " +
                                std::to_string(body.mesh.facet[pair.second]) +
                                " cross" + repair_advice(body, "repair the model (or split it into bodies for the union step)"));
}
}  // namespace

void check_self_intersections(const Body& body, const std::vector<std::uint8_t>* changed, Threads threads) {
  fail_on_first_crossing(body, self_intersections(body.mesh, changed, 1, threads));
}

void check_self_intersections(const Body& body, SelfIntersectionTest& test) { fail_on_first_crossing(body, test.pairs()); }

}  // namespace cutcell::geometry
