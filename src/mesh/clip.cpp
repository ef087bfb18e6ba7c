#include <cutcell/clip.hpp>
#include <cutcell/parallel.hpp>

#include "geometry/predicates.hpp"

#include <algorithm>
#include <cfloat>

namespace cutcell::mesh {
namespace g = cutcell::geometry;
namespace {

// Triangle edge e runs from corner e to corner e+1; its endpoints in canonical (vertex id) order
// make the constructed point independent of which triangle or direction produced it.
std::pair<const Vec3*, const Vec3*> canonical_edge(const TriangleView& t, int e) {
  int s = e, u = (e + 1) % 3;
  if (t.vertex_id[u] < t.vertex_id[s]) std::swap(s, u);
  return {t.corner[s], t.corner[u]};
}

// Written coordinate by coordinate into its place: a point built on the stack with coordinate a
// then stored by index, and copied whole, stalled the copy on store forwarding.
void set_edge_point(const TriangleView& t, int edge, int a, double A, Vec3& p) {
  auto [e0, e1] = canonical_edge(t, edge);
  const Vec3 &v0 = *e0, &v1 = *e1;
  if (v0[a] == A || v1[a] == A) {
    p = v0[a] == A ? v0 : v1;
    return;
  }
  const double s = (A - v0[a]) / (v1[a] - v0[a]);
  for (int k = 0; k < 3; ++k) p[k] = k == a ? A : v0[k] + s * (v1[k] - v0[k]);
}

int compare_planes(double value, double Q) { return value > Q ? 1 : -1; }

int side_of(const TriangleView& t, const ClipVertex& v, int q, double Q) {
  switch (v.kind) {
    case ClipVertex::kCorner:
      return g::corner_side((*t.corner[v.index])[q], Q);
    case ClipVertex::kEdge: {
      if (v.axis1 == q) return compare_planes(v.value1, Q);
      auto [e0, e1] = canonical_edge(t, v.index);
      if (const int side = edge_point_side_by_value(*e0, *e1, v.p[q], q, Q)) return side;
      return g::edge_point_side(*e0, *e1, v.axis1, v.value1, q, Q);
    }
    case ClipVertex::kLine:
      if (v.axis1 == q) return compare_planes(v.value1, Q);
      if (v.axis2 == q) return compare_planes(v.value2, Q);
      return g::line_point_side(*t.corner[0], *t.corner[1], *t.corner[2], t.normal_sign, v.axis1, v.value1, v.axis2, v.value2, Q);
  }
  return 0;
}

// Written in place, field by field: a vertex built on the stack with one coordinate stored by
// index, then copied whole, stalled the copy on store forwarding (a third of the clipping passes'
// time).
void set_intersection(const TriangleView& t, const EdgeSupport& s, int q, double Q, ClipVertex& v) {
  if (s.plane_axis < 0) {
    v.kind = ClipVertex::kEdge;
    v.index = s.index;
    v.axis1 = std::int8_t(q);
    v.axis2 = 0;
    v.value1 = Q;
    v.value2 = 0;
    set_edge_point(t, s.index, q, Q, v.p);
  } else {
    v.kind = ClipVertex::kLine;
    v.index = 0;
    int a = s.plane_axis, b = q;
    double A = s.value, B = Q;
    if (b < a) std::swap(a, b), std::swap(A, B);
    v.axis1 = std::int8_t(a), v.axis2 = std::int8_t(b);
    v.value1 = A, v.value2 = B;
    const double C = line_point_coordinate(t, a, A, b, B);
    const auto coordinate = [&](int k) { return k == a ? A : k == b ? B : C; };
    v.p = {coordinate(0), coordinate(1), coordinate(2)};
  }
}

// Keeps the part of `in` on side `keep` of the perturbed plane q = Q.
void clip_by_plane(const TriangleView& t, const ClippedPolygon& in, int q, double Q, int keep, ClippedPolygon& out) {
  out.vertices.clear();
  out.supports.clear();
  const std::size_t n = in.vertices.size();
  if (n == 0) return;
  int first_side = side_of(t, in.vertices[0], q, Q);
  int cur_side = first_side;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = i + 1 == n ? 0 : i + 1;
    const int next_side = j == 0 ? first_side : side_of(t, in.vertices[j], q, Q);
    const bool cur_in = cur_side == keep, next_in = next_side == keep;
    const EdgeSupport& s = in.supports[i];
    if (cur_in) {
      out.vertices.push_back(in.vertices[i]);
      out.supports.push_back(s);
    }
    if (cur_in != next_in) {
      set_intersection(t, s, q, Q, out.vertices.push_back_slot());
      out.supports.push_back(cur_in ? EdgeSupport{std::int8_t(q), 0, Q} : s);
    }
    cur_side = next_side;
  }
}

}  // namespace

void prepare_normal_signs(TriangleMesh& mesh, Threads threads) {
  mesh.normal_sign.resize(mesh.triangles.size());
  const auto bounds = chunk_bounds(mesh.triangles.size(), 1 << 14);
  parallel_for(bounds.size() - 1, threads, [&](std::size_t c) {
    for (std::size_t t = bounds[c]; t < bounds[c + 1]; ++t) {
      const Tri& tri = mesh.triangles[t];
      mesh.normal_sign[t] = g::normal_signs(mesh.vertices[tri[0]], mesh.vertices[tri[1]], mesh.vertices[tri[2]]);
    }
  });
}

Vec3 edge_point(const TriangleView& t, int edge, int a, double A) {
  Vec3 p;
  set_edge_point(t, edge, a, A, p);
  return p;
}

double line_point_coordinate(const TriangleView& t, int a, double A, int b, double B) {
  const int c = 3 - a - b;
  // Start from the corner with the smallest vertex id so the value does not depend on the
  // triangle's rotation in the file.
  int first = 0;
  for (int k = 1; k < 3; ++k)
    if (t.vertex_id[k] < t.vertex_id[first]) first = k;
  const Vec3& p0 = *t.corner[first];
  const Vec3& p1 = *t.corner[(first + 1) % 3];
  const Vec3& p2 = *t.corner[(first + 2) % 3];
  const Vec3 n = cross(p1 - p0, p2 - p0);
  return p0[c] - (n[a] * (A - p0[a]) + n[b] * (B - p0[b])) / n[c];
}

// The coordinate is a difference, a quotient, a product and a sum of doubles away from the exact
// one: off by at most 5 units of round-off of the edge's extent |e0_q| + |e1_q| and one of the
// value; the bound below is twice that, with a floor for subnormal magnitudes, where relative
// bounds fail. Beyond it the exact point is strictly on the same side, so the perturbation has
// nothing to decide. Most edge points are far from the plane: the predicate is left for the rest.
int edge_point_side_by_value(const Vec3& e0, const Vec3& e1, double value, int q, double Q) {
  const double bound = 6 * DBL_EPSILON * (std::abs(e0[q]) + std::abs(e1[q]) + std::abs(value)) + 1e-290;
  const double d = value - Q;  // its sign is exact
  return d > bound ? 1 : d < -bound ? -1 : 0;
}

// Each pass clips a convex polygon by one perturbed plane, whose sides (never zero) change at most
// twice around it: a pass removes the run of vertices outside and adds two, so it adds at most one
// vertex, and none when every vertex is inside. The polygon lies in the triangle, so only a plane
// that cuts the triangle can add one: planes strictly above its least coordinate and at or below
// its most (a corner on a plane lies on the plane's + side), two at most in any one cell.
std::uint8_t most_clipped_corners(const Grid& grid, const TriangleView& t) {
  int n = 3;
  for (int a = 0; a < 3; ++a) {
    const auto [least, most] = std::minmax({(*t.corner[0])[a], (*t.corner[1])[a], (*t.corner[2])[a]});
    const std::int64_t below = grid.cell_of(a, least), top = grid.cell_of(a, most);
    const std::int64_t reached = top - below;
    n += int(std::min<std::int64_t>(2, reached));
  }
  return std::uint8_t(n);
}

bool clip_triangle_to_cell(const Grid& grid, const TriangleView& t, const std::array<std::int64_t, 3>& cell,
                           ClippedPolygon& out, ClippedPolygon& scratch) {
  out.vertices.resize(3);
  out.supports.resize(3);
  for (int c = 0; c < 3; ++c) {
    out.vertices[c] = ClipVertex{*t.corner[c], ClipVertex::kCorner, std::int8_t(c), 0, 0, 0, 0};
    out.supports[c] = EdgeSupport{-1, std::int8_t(c), 0};
  }
  // Each pass reads one polygon and writes the other; the last one written is copied into `out`.
  ClippedPolygon *cur = &out, *next = &scratch;
  for (int a = 0; a < 3; ++a) {
    const double lo = grid.plane[a][cell[a]], hi = grid.plane[a][cell[a] + 1];
    const auto [least, most] = std::minmax({(*t.corner[0])[a], (*t.corner[1])[a], (*t.corner[2])[a]});
    // Every point of the polygon lies in the triangle, so when every corner is on the kept side of
    // a plane (a corner on it is on its + side) the pass by it would keep every vertex as it is,
    // exact predicates included.
    const bool cut_by_lo = least < lo, cut_by_hi = most >= hi;
    if (!cut_by_lo && !cut_by_hi) continue;
    if (cut_by_lo) {
      clip_by_plane(t, *cur, a, lo, +1, *next);
      std::swap(cur, next);
    }
    if (cut_by_hi && cur->vertices.size() >= 3) {
      clip_by_plane(t, *cur, a, hi, -1, *next);
      std::swap(cur, next);
    }
    if (cur->vertices.size() < 3) return false;
  }
  if (cur != &out) out = *cur;
  // Rounded coordinates may stray by an ulp out of the box that the exact predicates put them in.
  for (auto& v : out.vertices)
    for (int a = 0; a < 3; ++a) v.p[a] = std::clamp(v.p[a], grid.plane[a][cell[a]], grid.plane[a][cell[a] + 1]);
  return true;
}

}  // namespace cutcell::mesh
