#pragma once
// Conversion of our meshes to CGAL's Surface_mesh (only for the CGAL translation units).
#include <cutcell/io.hpp>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>

#include <cstdint>
#include <optional>
#include <vector>

namespace cutcell::geometry::detail {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;

// The halfedge mesh of a closed, consistently oriented 2-manifold (each directed edge once and its
// reverse once, one fan of triangles round each vertex), its connectivity set directly; none for any
// other mesh. add_face() looks each edge up round its vertex and relinks the border as the surface
// grows: 26-39 ms of the casting set's union for its 58,000 triangles. Vertices and faces keep their
// input order, edges come in the order add_face() would make them.
// `point_of(v)` gives the point of vertex v < `vertices`.
template <class Mesh, class PointOf>
std::optional<Mesh> closed_halfedge_mesh(std::size_t vertices, const std::vector<Tri>& triangles, const PointOf& point_of) {
  using V = typename Mesh::Vertex_index;
  using H = typename Mesh::Halfedge_index;
  const std::size_t corners = 3 * triangles.size();
  // Corner 3t + k stands for the directed edge from triangle t's vertex k to its next.
  const auto tail = [&](std::size_t c) { return triangles[c / 3][c % 3]; };
  const auto head = [&](std::size_t c) { return triangles[c / 3][(c % 3 + 1) % 3]; };
  std::vector<std::uint32_t> start(vertices + 1, 0), outgoing(corners);
  for (std::size_t c = 0; c < corners; ++c) {
    if (tail(c) >= vertices) return std::nullopt;
    ++start[tail(c) + 1];
  }
  for (std::size_t v = 0; v < vertices; ++v) start[v + 1] += start[v];
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t c = 0; c < corners; ++c) outgoing[fill[tail(c)]++] = std::uint32_t(c);
  }
  // Per corner its halfedge (edge e has halfedges 2e and 2e + 1), paired with the reverse corner's.
  std::vector<std::uint32_t> half(corners, UINT32_MAX);
  std::uint32_t halfedges = 0;
  for (std::size_t c = 0; c < corners; ++c) {
    if (half[c] != UINT32_MAX) continue;
    const std::uint32_t u = tail(c), w = head(c);
    std::size_t reverse = corners;
    for (std::uint32_t i = start[w]; i < start[w + 1]; ++i)
      if (head(outgoing[i]) == u) {
        if (reverse != corners) return std::nullopt;  // an edge of more than two triangles
        reverse = outgoing[i];
      }
    // No reverse: an open edge or one of two triangles facing the same way; a reverse taken: a
    // second u -> w.
    if (u == w || reverse == corners || half[reverse] != UINT32_MAX) return std::nullopt;
    half[c] = halfedges++;
    half[reverse] = halfedges++;
  }
  // Sized at once: add_edge() and add_face() grow every property array element by element.
  Mesh sm;
  sm.reserve(vertices, halfedges / 2, triangles.size());
  for (std::size_t v = 0; v < vertices; ++v) sm.add_vertex(point_of(v));
  sm.resize(vertices, halfedges / 2, triangles.size());
  for (std::size_t c = 0; c < corners; ++c) {
    const H h(half[c]);
    const auto f = typename Mesh::Face_index(std::uint32_t(c / 3));
    sm.set_target(h, V(head(c)));
    sm.set_face(h, f);
    sm.set_next(h, H(half[c / 3 * 3 + (c % 3 + 1) % 3]));
    sm.set_halfedge(V(head(c)), h);
    if (c % 3 == 2) sm.set_halfedge(f, h);
  }
  // A vertex where two fans meet at a point only (a pinched body) would be half reachable.
  for (std::size_t v = 0; v < vertices; ++v) {
    const std::uint32_t degree = start[v + 1] - start[v];
    if (degree == 0) continue;
    const H first = sm.halfedge(V(std::uint32_t(v)));
    H h = first;
    std::uint32_t around = 0;
    do h = sm.opposite(sm.next(h));
    while (++around <= degree && h != first);
    if (around != degree) return std::nullopt;
  }
  return sm;
}

template <class Mesh>
std::optional<Mesh> closed_halfedge_mesh(const TriangleMesh& m) {
  return closed_halfedge_mesh<Mesh>(m.vertices.size(), m.triangles, [&](std::size_t v) {
    return typename Mesh::Point(m.vertices[v][0], m.vertices[v][1], m.vertices[v][2]);
  });
}

// Every triangle whose corners are three vertices makes a face, where a halfedge mesh can hold it
// (add_face() drops the others: a pinched body loses faces).
template <class Mesh>
Mesh halfedge_mesh(const TriangleMesh& m) {
  if (auto closed = closed_halfedge_mesh<Mesh>(m)) return std::move(*closed);
  using Point = typename Mesh::Point;
  using V = typename Mesh::Vertex_index;
  Mesh sm;
  sm.reserve(m.vertices.size(), m.triangles.size() * 3 / 2, m.triangles.size());
  for (const auto& v : m.vertices) sm.add_vertex(Point(v[0], v[1], v[2]));
  for (const auto& t : m.triangles) sm.add_face(V(t[0]), V(t[1]), V(t[2]));
  return sm;
}

inline SurfaceMesh to_surface_mesh(const TriangleMesh& m) { return halfedge_mesh<SurfaceMesh>(m); }

}  // namespace cutcell::geometry::detail
