// Mending the slivers that rounding an exact union to doubles makes (see geometry.hpp). Plain
// doubles: the mends only need to find triangles within a few ulps of degenerate; whether the
// result is valid is decided afterwards by the exact checks every union body goes through.
#include <cutcell/geometry.hpp>

#include "geometry/disjoint_sets.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

namespace cutcell::geometry {
namespace {

double max_norm(const Vec3& d) { return std::max({std::abs(d[0]), std::abs(d[1]), std::abs(d[2])}); }

// Two triangles with the same corners in opposite turns are a fin of no volume (what is left
// where merging two vertices folded a sliver pair onto itself): both go.
void drop_opposite_pairs(std::vector<Tri>& triangles) {
  struct Key {
    Tri corners;  // sorted
    bool turned;  // an odd permutation of the triangle's own order
    std::uint32_t index;
  };
  std::vector<Key> keys;
  keys.reserve(triangles.size());
  for (std::uint32_t i = 0; i < triangles.size(); ++i) {
    Tri s = triangles[i];
    std::rotate(s.begin(), std::min_element(s.begin(), s.end()), s.end());
    const bool turned = s[1] > s[2];
    if (turned) std::swap(s[1], s[2]);
    keys.push_back({s, turned, i});
  }
  std::sort(keys.begin(), keys.end(), [](const Key& a, const Key& b) { return std::tie(a.corners, a.turned, a.index) < std::tie(b.corners, b.turned, b.index); });
  std::vector<std::uint8_t> drop(triangles.size());
  for (std::size_t b = 0; b < keys.size();) {
    std::size_t e = b, turned = b;
    while (e < keys.size() && keys[e].corners == keys[b].corners) ++e;
    while (turned < e && !keys[turned].turned) ++turned;
    for (std::size_t k = 0; k < std::min(turned - b, e - turned); ++k) drop[keys[b + k].index] = drop[keys[turned + k].index] = 1;
    b = e;
  }
  std::size_t kept = 0;
  for (std::size_t i = 0; i < triangles.size(); ++i)
    if (!drop[i]) triangles[kept++] = triangles[i];
  triangles.resize(kept);
}

// Edges no longer than `tolerance` (in each coordinate) are collapsed: their vertices merge into
// the smallest one, triangles that collapse go. Independent of the triangles' order.
std::size_t merge_short_edges(TriangleMesh& m, double tolerance) {
  std::vector<std::uint32_t> parent(m.vertices.size());
  std::iota(parent.begin(), parent.end(), 0u);
  std::size_t merged = 0;
  for (const Tri& t : m.triangles)
    for (int c = 0; c < 3; ++c)
      if (max_norm(m.vertices[t[c]] - m.vertices[t[(c + 1) % 3]]) <= tolerance) {
        const std::uint32_t a = find_root(parent, t[c]), b = find_root(parent, t[(c + 1) % 3]);
        if (a != b) parent[std::max(a, b)] = std::min(a, b), ++merged;
      }
  if (merged == 0) return 0;
  std::size_t kept = 0;
  for (const Tri& t : m.triangles) {
    const Tri r{find_root(parent, t[0]), find_root(parent, t[1]), find_root(parent, t[2])};
    if (r[0] != r[1] && r[1] != r[2] && r[0] != r[2]) m.triangles[kept++] = r;
  }
  m.triangles.resize(kept);
  drop_opposite_pairs(m.triangles);
  return merged;
}

// The corner of t opposite its longest edge, and that corner's distance from the edge's line.
std::pair<int, double> flattest_corner(const TriangleMesh& m, const Tri& t) {
  int far = 0;  // the longest edge runs from corner far+1 to far+2
  double longest = -1;
  for (int c = 0; c < 3; ++c) {
    const double l = norm(m.vertices[t[(c + 2) % 3]] - m.vertices[t[(c + 1) % 3]]);
    if (l > longest) longest = l, far = c;
  }
  const Vec3& a = m.vertices[t[(far + 1) % 3]];
  const double area2 = norm(cross(m.vertices[t[(far + 2) % 3]] - a, m.vertices[t[far]] - a));
  return {far, longest > 0 ? area2 / longest : 0.0};
}

std::uint64_t edge_key(std::uint32_t from, std::uint32_t to) { return std::uint64_t(from) << 32 | to; }

// A triangle whose corner c lies within `tolerance` of its longest edge ab is flat: ab is flipped
// with the triangle across it, abd, into adc and dbc (c is almost on ab, so these cover what the
// two did). Not where the edge cd exists already (the flip would make it non-manifold).
std::size_t flip_flat_triangles(TriangleMesh& m, double tolerance) {
  std::vector<std::uint32_t> work;
  for (std::uint32_t i = 0; i < m.triangles.size(); ++i)
    if (flattest_corner(m, m.triangles[i]).second <= tolerance) work.push_back(i);
  if (work.empty()) return 0;
  std::unordered_map<std::uint64_t, std::uint32_t> edge;  // directed edge -> its triangle
  edge.reserve(3 * m.triangles.size());
  const auto enter = [&](std::uint32_t i) {
    for (int c = 0; c < 3; ++c) edge[edge_key(m.triangles[i][c], m.triangles[i][(c + 1) % 3])] = i;
  };
  const auto leave = [&](std::uint32_t i) {
    for (int c = 0; c < 3; ++c) edge.erase(edge_key(m.triangles[i][c], m.triangles[i][(c + 1) % 3]));
  };
  for (std::uint32_t i = 0; i < m.triangles.size(); ++i) enter(i);
  std::size_t flipped = 0;
  // A flip can leave a flat triangle behind (four corners on one line); the cap ends such chains.
  const std::size_t cap = 4 * work.size() + 16;
  for (std::size_t w = 0; w < work.size() && w < cap; ++w) {
    const std::uint32_t i = work[w];
    const auto [far, height] = flattest_corner(m, m.triangles[i]);
    if (height > tolerance) continue;  // an earlier flip mended it
    const std::uint32_t c = m.triangles[i][far], a = m.triangles[i][(far + 1) % 3], b = m.triangles[i][(far + 2) % 3];
    const auto across = edge.find(edge_key(b, a));
    if (across == edge.end()) continue;
    const std::uint32_t n = across->second;
    const Tri& nt = m.triangles[n];
    const std::uint32_t d = nt[0] != a && nt[0] != b ? nt[0] : nt[1] != a && nt[1] != b ? nt[1] : nt[2];
    if (d == c || edge.count(edge_key(c, d)) || edge.count(edge_key(d, c))) continue;
    leave(i), leave(n);
    m.triangles[i] = {a, d, c};
    m.triangles[n] = {d, b, c};
    enter(i), enter(n);
    ++flipped;
    work.push_back(i), work.push_back(n);
  }
  return flipped;
}

void drop_unused_vertices(TriangleMesh& m) {
  std::vector<std::uint32_t> index(m.vertices.size(), 0);
  for (const Tri& t : m.triangles)
    for (const auto v : t) index[v] = 1;
  std::uint32_t next = 0;
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    if (index[v]) m.vertices[next] = m.vertices[v], index[v] = next++;
  m.vertices.resize(next);
  for (Tri& t : m.triangles)
    for (auto& v : t) v = index[v];
}

}  // namespace

SliverMends mend_rounding_slivers(TriangleMesh& mesh, double tolerance) {
  SliverMends mends;
  mends.merged = merge_short_edges(mesh, tolerance);
  mends.flipped = flip_flat_triangles(mesh, tolerance);
  if (mends.merged) drop_unused_vertices(mesh);
  return mends;
}

}  // namespace cutcell::geometry
